// cavern_bench_astar MAP.bt --from X Y Z [--targets N] [--per-replan K] [--radius R]
//                   [--margin M] [--tight M] [--goal-tol D] [--max-exp N] [--gain-range R]
// A* of frontier_explorer on a run's saved map (RUN_DIR/map.bt): from the cell at --from (e.g.
// the run's last position) to N frontier cells (free cells next to unknown space, every k-th in
// key order, at least 5 m away), K targets per AStar object as in one replan. Run twice in one
// process: reading the map at every cell lookup (the baseline) and with the per-object memo of
// cell states; prints calls, outcomes, expansions and CPU seconds of each, and whether every
// path is the same. Defaults are the paper-cave runs' planner settings (quadrotor16's 0.25 m
// radius, clearance margin 0.5 m, tight passages 0.25 m, goal tolerance 1.2 m, 400k
// expansions). Then times view_gain (the information gain of gain_weight, explorer.hpp) at
// every target, with --gain-range R (default 5 m).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <string>
#include <vector>

#include "planners/frontier_explorer/astar.hpp"
#include "planners/frontier_explorer/explorer.hpp"
#include "planners/frontier_explorer/octo_map.hpp"

namespace {
using namespace cavern::explore;

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Outcome {
  size_t found = 0, no_path = 0, exhausted = 0, infeasible = 0, expansions = 0;
  double cpu_s = 0;
  std::vector<std::vector<GridKey>> paths;
};

Outcome run(const OctoMapper& map, const AStarParams& ap, const Vec3& from,
            const std::vector<Vec3>& targets, size_t per_replan) {
  Outcome o;
  const double c0 = cpu_now();
  for (size_t i = 0; i < targets.size(); i += per_replan) {
    AStar astar(map, ap);
    for (size_t j = i; j < std::min(targets.size(), i + per_replan); ++j) {
      const AStarResult r = astar.plan(from, targets[j]);
      o.expansions += r.expansions;
      if (r.found)
        ++o.found;
      else if (r.goal_infeasible)
        ++o.infeasible;
      else if (r.exhausted)
        ++o.exhausted;
      else
        ++o.no_path;
      o.paths.push_back(r.cells);
    }
  }
  o.cpu_s = cpu_now() - c0;
  return o;
}
}  // namespace

int main(int argc, char** argv) {
  std::string path;
  Vec3 from{0, 0, 0};
  bool have_from = false;
  size_t n_targets = 60, per_replan = 6;
  double radius = 0.25, margin = 0.5, tight = 0.25, goal_tol = 1.2, gain_range = 5.0;
  size_t max_exp = 400000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need = [&](int k) {
      if (i + k >= argc) {
        std::cerr << "cavern_bench_astar: " << a << ": missing value\n";
        std::exit(2);
      }
    };
    if (a == "--from") {
      need(3);
      from = {std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3])};
      have_from = true;
      i += 3;
    } else if (a == "--targets") {
      need(1), n_targets = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--per-replan") {
      need(1), per_replan = std::max<size_t>(1, std::strtoull(argv[++i], nullptr, 10));
    } else if (a == "--radius") {
      need(1), radius = std::atof(argv[++i]);
    } else if (a == "--margin") {
      need(1), margin = std::atof(argv[++i]);
    } else if (a == "--tight") {
      need(1), tight = std::atof(argv[++i]);
    } else if (a == "--goal-tol") {
      need(1), goal_tol = std::atof(argv[++i]);
    } else if (a == "--gain-range") {
      need(1), gain_range = std::atof(argv[++i]);
    } else if (a == "--max-exp") {
      need(1), max_exp = std::strtoull(argv[++i], nullptr, 10);
    } else if (path.empty() && a[0] != '-') {
      path = a;
    } else {
      std::cerr << "usage: cavern_bench_astar MAP.bt --from X Y Z [--targets N] [--per-replan K] "
                   "[--radius R] [--margin M] [--tight M] [--goal-tol D] [--max-exp N] "
                   "[--gain-range R]\n";
      return 2;
    }
  }
  if (path.empty() || !have_from) {
    std::cerr << "cavern_bench_astar: a map (.bt) and --from X Y Z are required\n";
    return 2;
  }
  OctoMapper map(MapParams{});
  try {
    map.load(path);
  } catch (const std::exception& e) {
    std::cerr << "cavern_bench_astar: " << e.what() << "\n";
    return 2;
  }
  // Frontier cells in key order (known_cells() is in octree order; sort for a stable order).
  auto cells = map.known_cells();
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) {
    return pack(a.first) < pack(b.first);
  });
  std::vector<Vec3> frontier;
  for (const auto& [k, s] : cells) {
    if (s != CellState::Free) continue;
    bool next_to_unknown = false;
    for (const GridKey& d : {GridKey{1, 0, 0}, GridKey{-1, 0, 0}, GridKey{0, 1, 0},
                             GridKey{0, -1, 0}, GridKey{0, 0, 1}, GridKey{0, 0, -1}})
      if (map.state(k + d) == CellState::Unknown) next_to_unknown = true;
    const Vec3 c = map.center(k);
    if (next_to_unknown && dist(c, from) >= 5.0) frontier.push_back(c);
  }
  std::vector<Vec3> targets;
  const size_t stride = std::max<size_t>(1, frontier.size() / std::max<size_t>(1, n_targets));
  for (size_t i = 0; i < frontier.size() && targets.size() < n_targets; i += stride)
    targets.push_back(frontier[i]);

  AStarParams ap;
  ap.clearance_m = radius + margin;
  if (tight > 0) ap.tight_clearance_m = radius + tight;
  ap.start_clearance_m = radius + 0.25 * margin;
  ap.goal_tolerance_m = goal_tol;
  ap.goal_relax_m = goal_tol + 0.2;
  ap.max_expansions = max_exp;
  std::cout << path << ": " << cells.size() << " known cells, " << frontier.size()
            << " frontier cells; " << targets.size() << " targets, " << per_replan
            << " per AStar object\n";
  Outcome res[2];
  for (int memo = 0; memo < 2; ++memo) {
    ap.memo_states = memo == 1;
    res[memo] = run(map, ap, from, targets, per_replan);
    const Outcome& o = res[memo];
    std::cout << (memo ? "  memo of cell states: " : "  map read per lookup: ") << o.found
              << " found, " << o.no_path << " no path, " << o.exhausted << " exhausted, "
              << o.infeasible << " goal infeasible; " << o.expansions << " expansions in "
              << o.cpu_s << " s CPU (" << 1e6 * o.cpu_s / double(std::max<size_t>(1, o.expansions))
              << " us each)\n";
  }
  {
    size_t total = 0;
    const double c0 = cpu_now();
    for (const Vec3& t : targets) total += view_gain(map, t, gain_range);
    const double cpu = cpu_now() - c0;
    std::cout << "  view_gain (range " << gain_range << " m): mean "
              << double(total) / double(std::max<size_t>(1, targets.size())) << " unknown cells, "
              << 1e6 * cpu / double(std::max<size_t>(1, targets.size())) << " us CPU each\n";
  }
  const bool same = res[0].paths == res[1].paths && res[0].expansions == res[1].expansions;
  std::cout << "  ratio " << res[1].cpu_s / res[0].cpu_s << "; paths "
            << (same ? "identical" : "DIFFER") << "\n";
  return same ? 0 : 1;
}
