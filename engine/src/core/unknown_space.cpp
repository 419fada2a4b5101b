#include "core/unknown_space.hpp"

#include <cavern/plugin_abi.h>

#include <cmath>

namespace cavern {

std::vector<double> unknown_faces(const UnknownFaces& p, const double* centre, const double* start,
                                  const CellsFn& cells, const CoveredFn& covered) {
  std::vector<double> out;
  if (!(p.within_m > 0) || !(p.cell_m > 0)) return out;
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(centre[a])) return out;  // no estimate, no ball
  const double c = p.cell_m, r2 = p.within_m * p.within_m;
  long lo[3], dim[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<long>(std::floor((centre[a] - p.within_m) / c));
    dim[a] = static_cast<long>(std::floor((centre[a] + p.within_m) / c)) - lo[a] + 1;
  }
  auto centre_of = [&](long i, int a) { return (static_cast<double>(lo[a] + i) + 0.5) * c; };
  // The ball's cells, queried in one call; state: -1 outside the ball, else CAVERN_CELL_*.
  const size_t total = static_cast<size_t>(dim[0] * dim[1] * dim[2]);
  std::vector<int8_t> state(total, -1);
  std::vector<double> pts;
  std::vector<size_t> where;
  for (long i = 0; i < dim[0]; ++i)
    for (long j = 0; j < dim[1]; ++j)
      for (long k = 0; k < dim[2]; ++k) {
        const double q[3] = {centre_of(i, 0), centre_of(j, 1), centre_of(k, 2)};
        double d2 = 0;
        for (int a = 0; a < 3; ++a) d2 += (q[a] - centre[a]) * (q[a] - centre[a]);
        if (d2 > r2) continue;
        pts.insert(pts.end(), q, q + 3);
        where.push_back(static_cast<size_t>((i * dim[1] + j) * dim[2] + k));
      }
  std::vector<uint8_t> flags(where.size(), 0);
  if (!where.empty()) cells(pts.data(), where.size(), flags.data());
  for (size_t w = 0; w < where.size(); ++w) {
    const uint8_t f = flags[w];  // without p.occupied, an occupied cell counts as known
    int8_t& s = state[where[w]];
    if (f == CAVERN_CELL_UNKNOWN)
      s = CAVERN_CELL_UNKNOWN;
    else if (f == CAVERN_CELL_OCCUPIED && p.occupied)
      s = CAVERN_CELL_OCCUPIED;
    else
      s = CAVERN_CELL_FREE;
  }

  const double free2 = p.start_free_m * p.start_free_m;
  static constexpr int kFace[6][3] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                      {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
  for (size_t w = 0; w < where.size(); ++w) {
    // an unknown cell's faces towards known cells; an occupied cell's centre if it borders a
    // free cell
    const int8_t me = state[where[w]];
    if (me == CAVERN_CELL_FREE) continue;
    bool borders_free = false;
    const long idx = static_cast<long>(where[w]);
    const long cell[3] = {idx / (dim[1] * dim[2]), (idx / dim[2]) % dim[1], idx % dim[2]};
    for (const auto& f : kFace) {
      long nb[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        nb[a] = cell[a] + f[a];
        inside = inside && nb[a] >= 0 && nb[a] < dim[a];
      }
      if (!inside) continue;
      const int8_t other = state[static_cast<size_t>((nb[0] * dim[1] + nb[1]) * dim[2] + nb[2])];
      if (me == CAVERN_CELL_OCCUPIED) {
        borders_free = borders_free || other == CAVERN_CELL_FREE;
        continue;
      }
      if (other <= CAVERN_CELL_UNKNOWN) continue;
      double q[3], d2 = 0;
      for (int a = 0; a < 3; ++a) {
        q[a] = pts[3 * w + static_cast<size_t>(a)] + 0.5 * c * f[a];
        d2 += (q[a] - start[a]) * (q[a] - start[a]);
      }
      if (d2 < free2) continue;
      out.insert(out.end(), q, q + 3);
    }
    if (borders_free) {
      const double* q = &pts[3 * w];
      const double box_lo[3] = {q[0] - 0.5 * c, q[1] - 0.5 * c, q[2] - 0.5 * c};
      const double box_hi[3] = {q[0] + 0.5 * c, q[1] + 0.5 * c, q[2] + 0.5 * c};
      if (!covered || !covered(box_lo, box_hi)) out.insert(out.end(), q, q + 3);
    }
  }
  return out;
}

}  // namespace cavern
