#include "methods/correction_params.hpp"

#include <cmath>

namespace fvpm {

CommonParams read_common_params(const Config& cfg, const CorrectionScales& scales, bool uses_wall_term) {
  CommonParams p;
  p.cap = cfg.get_double_in("correction.cap", 0.0, 10.0, 0.25, true);
  p.kernel_h = cfg.get_double_in("correction.kernel_h", 0.25, 4.0, 1.0);
  if (uses_wall_term) {
    p.wall.enabled = cfg.get_bool("correction.wall_term", true);
    if (!p.wall.enabled && scales.has_walls)
      cfg.fail("correction.wall_term",
               "the correction needs its wall term in a domain with walls (without it the particle sum pushes the "
               "first row into the wall)");
    p.wall.offset = cfg.get_double_in("correction.wall_offset", 0.0, 2.0, 0.5);
    p.wall.reach_radius = cfg.get_double_in("correction.wall_radius", 0.5, 4.0, 2.0);
  }
  p.surface.near_distance = cfg.get_double_in("correction.near_surface", 0.0, 4.0, 2.0);
  p.surface.void_max_area = cfg.get_double_in("correction.void_max_area", 0.0, 1e6, 4.0);
  p.wall_filter = cfg.get_double_in("correction.wall_filter", 0.0, 2.0, 0.25);
  p.pair_floor = cfg.get_double_in("correction.pair_floor", 0.0, 2.0, 2.0 / 3.0);
  p.pair_unprojected = cfg.get_double_in("correction.pair_unprojected", 0.0, 2.0, 0.5);
  return p;
}

void apply_cap(Points& delta, double cap) {
  const int N = static_cast<int>(delta.cols());
  for (int i = 0; i < N; ++i) {
    const double m = delta.col(i).norm();
    if (m > cap) delta.col(i) *= cap / m;
  }
}

void apply_wall_filter(const CorrectionInput& in, double distance, Points& delta) {
  const Geometry& g = in.geometry;
  const int N = g.size();
  const double dmax = distance * in.dx;
  if (dmax <= 0.0) return;
  for (int i = 0; i < N; ++i) {
    for (int w = g.wall_start[i]; w < g.wall_start[i + 1]; ++w) {
      const WallEntry& we = g.walls[w];
      if (we.distance >= dmax) continue;
      const Vec2 n = in.domain.segments[we.segment].normal();
      const double dn = delta.col(i).dot(n);
      if (dn > 0.0) delta.col(i) -= dn * n;
    }
  }
}

}  // namespace fvpm
