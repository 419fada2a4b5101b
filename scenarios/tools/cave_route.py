#!/usr/bin/env python3
"""Plans a route from a generated cave's entrance to its exit through its ground-truth free grid
(the .free file `cavern cavegen` writes) and prints it as waypoints for a scenario.

  python3 scenarios/tools/cave_route.py CAVE.ply [--clearance 0.75] [--every 0] [--z 1.5]

The route keeps at least --clearance metres from the walls (free voxels are at least 0.25 m from
the walls; each extra voxel of erosion adds one voxel size). --every N keeps one waypoint in N
of the line-of-sight-simplified route (N > 1 cuts corners on purpose: the tour then needs a
safety filter). Used to make scenarios/small_cave_waypoints.json and small_cave_tour.json.
"""
import argparse
import heapq
import json
import struct
import sys

import numpy as np


def load_free(path):
    with open(path, "rb") as f:
        data = f.read()
    assert data[:11] == b"CAVERNFREE1", path
    origin = struct.unpack_from("<3d", data, 12)
    voxel = struct.unpack_from("<d", data, 36)[0]
    nx, ny, nz = struct.unpack_from("<3I", data, 44)
    bits = np.frombuffer(data, dtype=np.uint8, offset=64)
    mask = np.unpackbits(bits, bitorder="little")[: nx * ny * nz].astype(bool)
    return np.array(origin), voxel, mask.reshape((nz, ny, nx)).transpose(2, 1, 0)


def erode(mask, steps):
    m = mask.copy()
    for _ in range(steps):
        e = m.copy()
        e[1:, :, :] &= m[:-1, :, :]
        e[:-1, :, :] &= m[1:, :, :]
        e[:, 1:, :] &= m[:, :-1, :]
        e[:, :-1, :] &= m[:, 1:, :]
        e[:, :, 1:] &= m[:, :, :-1]
        e[:, :, :-1] &= m[:, :, 1:]
        m = e
    return m


def nearest_free(mask, ijk):
    idx = np.argwhere(mask)
    d = ((idx - np.array(ijk)) ** 2).sum(axis=1)
    return tuple(idx[int(np.argmin(d))])


def astar(mask, a, b):
    nbrs = [(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)]
    h = lambda p: float(np.linalg.norm(np.subtract(p, b)))
    openq = [(h(a), 0.0, a)]
    g = {a: 0.0}
    came = {}
    while openq:
        _, gc, p = heapq.heappop(openq)
        if p == b:
            path = [p]
            while p in came:
                p = came[p]
                path.append(p)
            return path[::-1]
        if gc > g[p]:
            continue
        for d in nbrs:
            q = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
            if min(q) < 0 or q[0] >= mask.shape[0] or q[1] >= mask.shape[1] or q[2] >= mask.shape[2]:
                continue
            if not mask[q]:
                continue
            ng = gc + float(np.linalg.norm(d))
            if ng < g.get(q, 1e18):
                g[q] = ng
                came[q] = p
                heapq.heappush(openq, (ng + h(q), ng, q))
    return None


def visible(mask, a, b):
    n = int(np.ceil(np.linalg.norm(np.subtract(b, a)) * 2)) + 1
    for t in np.linspace(0, 1, n):
        p = tuple(np.round(np.array(a) + t * (np.array(b) - np.array(a))).astype(int))
        if not mask[p]:
            return False
    return True


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ply")
    ap.add_argument("--clearance", type=float, default=0.75)
    ap.add_argument("--every", type=int, default=1)
    args = ap.parse_args()
    side = json.load(open(args.ply[:-4] + ".json"))
    origin, voxel, mask = load_free(args.ply[:-4] + ".free")
    steps = max(0, int(np.ceil((args.clearance - 0.25) / voxel)))
    m = erode(mask, steps)
    to_ijk = lambda p: tuple(np.floor((np.array(p) - origin) / voxel).astype(int))
    to_xyz = lambda q: (origin + voxel * (np.array(q) + 0.5)).round(2).tolist()
    a = nearest_free(m, to_ijk(side["start"]))
    b = nearest_free(m, to_ijk(side["exit"]))
    path = astar(m, a, b)
    if path is None:
        sys.exit("no route with that clearance")
    simp = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not visible(m, path[i], path[j]):
            j -= 1
        simp.append(path[j])
        i = j
    if args.every > 1:
        simp = simp[:: args.every] + ([simp[-1]] if (len(simp) - 1) % args.every else [])
    print(json.dumps([to_xyz(q) for q in simp[1:]]))


if __name__ == "__main__":
    main()
