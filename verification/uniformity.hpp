// Particle-distribution quality metrics (written to /series/ at every output).
//
//   volume_cv        std(V_i)/mean(V_i) over all particles
//   nn_min, nn_mean  smallest and mean nearest-neighbour distance, units of dx; nn_cv = std/mean
//   kernel_sum_dev   max_i | sum_j W~_ij V_j + W~(0) V_i - 1 |, cubic spline h~ = dx, over particles
//                    farther than 2 dx from every wall and not on a free surface (the sum is a
//                    partition-of-unity check; 1.0009 on a perfect lattice)
//   kernel_sum_rms   the RMS of the same deviation
//   anisotropy_min/_mean  eigenvalue ratio lambda_min/lambda_max of T_i = sum_j W~(r_ij) e_ij e_ij^T
//                    (1 = isotropic neighbourhood; 1 on a lattice), same particles as above
//   void_radius      radius of the largest empty circle (no particle centre inside), units of dx,
//                    sampled on a dx/4 grid inside the domain: 0.707 on a perfect lattice; a void
//                    opens in the top-hat cover when it exceeds R = 2h. In free-surface cases only
//                    grid points within R of a particle count (the rest is air), so it saturates at R/dx.
#pragma once

#include "solver/domain.hpp"
#include "solver/geometry.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct UniformityMetrics {
  double volume_cv = 0, nn_min = 0, nn_mean = 0, nn_cv = 0;
  double kernel_sum_dev = 0, kernel_sum_rms = 0;
  double anisotropy_min = 1, anisotropy_mean = 1;
  double void_radius = 0;
};

UniformityMetrics uniformity_metrics(const Points& x, const Scalars& volume, const Geometry& g, const Domain& domain,
                                     double dx, double R, bool free_surface_case,
                                     const std::vector<char>& surface);

// Nearest-neighbour distance of every particle, units of dx (2R/dx for a particle without neighbours).
std::vector<double> nearest_neighbour_distances(const Geometry& g, double dx, double R);

// The same measures restricted to a monitor region (case file [[regions]]): the particles whose
// centre lies in the box lo <= x <= hi. nn_min, nn_cv and volume_cv as above, over those particles
// only (their nearest neighbour may lie outside the box); mean and max |delta|/U. With no particle
// in the box every measure but `particles` is NaN.
struct RegionMetrics {
  int particles = 0;
  double nn_min = 0, nn_cv = 0, volume_cv = 0, mean_correction = 0, max_correction = 0;
};
RegionMetrics region_metrics(const Points& x, const Scalars& volume, const std::vector<double>& nn,
                             const Points& delta, double U, const Vec2& lo, const Vec2& hi);

}  // namespace fvpm
