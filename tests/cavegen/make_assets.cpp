// Regenerates the committed primitive assets, or one preset for measuring:
//   cavegen_make_assets OUTDIR                 wall, corridor, box_room (.ply/.json/.free) and
//   box_room.obj cavegen_make_assets OUTDIR PRESET SEED     one preset into OUTDIR/PRESET.ply,
//   figures on stdout
#include <cstdio>
#include <string>

#include "cavegen/cavegen.hpp"

namespace {
void report(const cavern::cavegen::Result& r) {
  std::printf(
      "%s seed %llu: %zu triangles, %zu vertices, %.2f MB, %.2f s; tunnels %.0f m; slot width %.3f "
      "m (max clearance %.3f); widest chamber %.2f m; narrowest tunnel %.2f m; height "
      "%.2f/%.2f/%.2f m; free %zu voxels of %.2f m; entrance-exit %d, with margin %d; slots %zu "
      "pockets %zu chambers %zu dead ends %zu loops %zu rocks %zu\n",
      r.preset.c_str(), static_cast<unsigned long long>(r.seed), r.triangles, r.vertices,
      double(r.ply_bytes) / 1e6, r.seconds, r.tunnel_length_m, r.min_width_m,
      r.slot_max_clearance_m, r.max_width_m, r.min_tunnel_width_m, r.height_min_m,
      r.height_median_m, r.height_max_m, r.free_voxels, r.free_voxel_m, r.entrance_to_exit,
      r.passable_with_margin, r.slots, r.pockets, r.chambers, r.dead_ends, r.loops, r.rocks);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    std::fprintf(stderr, "usage: %s OUTDIR [PRESET SEED]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  if (argc == 4) {
    report(cavern::cavegen::generate(argv[2], std::stoull(argv[3]), dir + "/" + argv[2] + ".ply"));
    return 0;
  }
  for (const char* p : {"wall", "corridor", "box_room"})
    report(cavern::cavegen::generate(p, 1, dir + "/" + p + ".ply"));
  const auto m = cavern::cavegen::read_ply(dir + "/box_room.ply");
  cavern::cavegen::write_obj(m, dir + "/box_room.obj",
                             "cavern cavegen box_room seed=1 (copy of box_room.ply)");
  return 0;
}
