#include "methods/correction_params.hpp"

namespace fvpm {

PipelineParams read_pipeline_params(const Config& cfg) {
  PipelineParams p;
  p.cap = cfg.get_double_in("correction.cap", 0.0, 10.0, p.cap, true);
  p.surface.near_surface = cfg.get_double_in("correction.near_surface", 0.0, 4.0, p.surface.near_surface);
  p.surface.void_max_area = cfg.get_double_in("correction.void_max_area", 0.0, 1e6, p.surface.void_max_area);
  p.surface.ghosts = cfg.get_bool("correction.surface_ghosts", p.surface.ghosts);
  p.wall_filter = cfg.get_double_in("correction.wall_filter", 0.0, 2.0, p.wall_filter);
  return p;
}

KernelParams read_kernel_params(const CorrectionSetup& setup) {
  const Config& cfg = setup.config;
  KernelParams p;
  p.kernel_h = cfg.get_double_in("correction.kernel_h", 0.25, 4.0, p.kernel_h);
  p.pair_floor = cfg.get_double_in("correction.pair_floor", 0.0, 2.0, p.pair_floor);
  p.pair_unprojected = cfg.get_double_in("correction.pair_unprojected", 0.0, 2.0, p.pair_unprojected);
  p.wall.enabled = cfg.get_bool("correction.wall_term", p.wall.enabled);
  if (!p.wall.enabled && !setup.domain.segments.empty())
    cfg.fail("correction.wall_term",
             "the correction needs its wall term in a domain with walls (without it the particle sum pushes the "
             "first row into the wall)");
  p.wall.offset = cfg.get_double_in("correction.wall_offset", 0.0, 2.0, p.wall.offset);
  p.wall.reach_radius = cfg.get_double_in("correction.wall_radius", 0.5, 4.0, p.wall.reach_radius);
  return p;
}

void apply_cap(Points& delta, double cap) {
  const int N = static_cast<int>(delta.cols());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const double m = delta.col(i).norm();
    if (m > cap) delta.col(i) *= cap / m;
  }
}

}  // namespace fvpm
