#!/usr/bin/env python3
"""Writes assets/worlds/slot_wall.ply: a closed room x in [-10, 20], y in [-10, 10], z in [0, 4]
split by a 0.5 m thick wall at x in [10, 10.5] with one full-height vertical slot 0.75 m wide
(y in [-0.375, 0.375]). The 0.5 m vehicle (collision radius 0.25 m) with a 0.2 m hard margin
needs 0.9 m: the slot is too narrow for it with its margins (scenarios/narrow_gap.json).
Triangles face the free space (counter-clockwise seen from where the vehicle flies), like the
cave generator's meshes. Deterministic; run it from anywhere.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def box(lo, hi, inward):
    """12 triangles of an axis-aligned box; inward=True faces the inside (a room)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    # outward-facing quads (counter-clockwise seen from outside)
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 4, 7, 3)]
    tris = []
    for a, b, c, d in quads:
        for t in ((a, b, c), (a, c, d)):
            tris.append(t[::-1] if inward else t)
    return v, tris


def main():
    parts = [box((-10, -10, 0), (20, 10, 4), True),
             box((10, -10, 0), (10.5, -0.375, 4), False),
             box((10, 0.375, 0), (10.5, 10, 4), False)]
    verts, faces = [], []
    for v, t in parts:
        base = len(verts)
        verts += v
        faces += [(a + base, b + base, c + base) for a, b, c in t]
    out = os.path.join(HERE, "slot_wall.ply")
    with open(out, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\ncomment slot_wall: make_slot_wall.py\n"
                 "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
                 % (len(verts), len(faces))).encode())
        for p in verts:
            f.write(struct.pack("<3f", *p))
        for t in faces:
            f.write(struct.pack("<B3i", 3, *t))
    print("wrote", out, len(faces), "triangles")


if __name__ == "__main__":
    main()
