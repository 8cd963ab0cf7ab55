#include "methods/kernel_sums.hpp"

#include "methods/correction_params.hpp"
#include "solver/segment_grid.hpp"

#include <algorithm>
#include <cmath>

namespace fvpm {

void particle_kernel_sums(const CorrectionContext& in, const CubicSpline& W, bool nominal_volume, double pair_floor,
                          double close_radius, Points& grad, Scalars& sum, Points& close) {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const int N = g.size();
  const double V0 = in.dx * in.dx;
  const double rs2 = W.support() * W.support();
  grad = Points::Zero(kDim, N);
  sum = Scalars::Zero(N);
  close = Points::Zero(kDim, N);
  const double rc = close_radius, rc0 = 0.5 * close_radius;
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    Vec2 gi = Vec2::Zero(), ci = Vec2::Zero();
    double si = W.W(0.0) * (nominal_volume ? V0 : in.volume[i]);
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const Vec2 d = nl.xij[k];  // x_j - x_i
      const double r2 = d.squaredNorm();
      if (r2 >= rs2 || r2 == 0.0) continue;
      const double r = std::sqrt(r2);
      const double w = nominal_volume ? V0 : in.volume[nl.j[k]];
      // grad_i W(|x_i - x_j|) = W'(r) (x_i - x_j)/r
      const Vec2 term = -W.dW(std::max(r, pair_floor)) * w / r * d;
      if (r < rc) {
        const double s = r <= rc0 ? 1.0 : (rc - r) / (rc - rc0);
        ci += s * term;
        gi += (1.0 - s) * term;
      } else {
        gi += term;
      }
      si += W.W(r) * w;
    }
    grad.col(i) = gi;
    sum[i] = si;
    close.col(i) = ci;
  }
}

double clipped_length(const Vec2& a, const Vec2& b, const Vec2& c, double r) {
  const Vec2 e = b - a, f = a - c;
  const double A = e.squaredNorm();
  if (A == 0.0) return 0.0;
  const double B = 2.0 * f.dot(e), C = f.squaredNorm() - r * r;
  const double disc = B * B - 4.0 * A * C;
  if (disc <= 0.0) return 0.0;
  const double sq = std::sqrt(disc);
  const double t1 = std::max(0.0, (-B - sq) / (2.0 * A)), t2 = std::min(1.0, (-B + sq) / (2.0 * A));
  return t2 > t1 ? (t2 - t1) * std::sqrt(A) : 0.0;
}

void wall_kernel_sums(const CorrectionContext& in, const CubicSpline& W, const WallTermParams& p, Points& grad,
                      Scalars& sum) {
  const int N = static_cast<int>(in.x.cols());
  grad = Points::Zero(kDim, N);
  sum = Scalars::Zero(N);
  if (!p.enabled || in.domain.segments.empty()) return;
  const double dx = in.dx, V0 = dx * dx;
  const double rL = p.reach_radius * dx, off = p.offset * dx;
  const std::vector<Vec2> shifts = in.domain.image_shifts();
  // A segment adds only where the circle of radius rL cuts it: the images within rL, in the order
  // of the segments and their images (solver/segment_grid.hpp).
  SegmentGrid near;
  near.build(in.domain, shifts, in.x, rL);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const Vec2 xi = in.x.col(i);
    Vec2 gi = Vec2::Zero();
    double si = 0.0;
    for (const WallImage& w : near.near(xi)) {
      const WallSegment& seg = in.domain.segments[w.segment];
      const Vec2 n = seg.normal();
      const Vec2 a = seg.a + shifts[w.shift], b = seg.b + shifts[w.shift];
      const double d = (a - xi).dot(n);
      if (d <= 0.0 || d >= W.support()) continue;
      const double L = clipped_length(a, b, xi, rL);
      if (L == 0.0) continue;
      const double r = d + off;
      const double wgt = L / dx * V0;
      gi -= W.dW(r) * wgt * n;
      si += W.W(r) * wgt;
    }
    grad.col(i) = gi;
    sum[i] = si;
  }
}

namespace {

// grad_i += sum_g grad W~(|x_i - g|) dx^2 and sum_i += W~ dx^2 over the ghosts in the support.
void ghost_kernel_sums(const CorrectionContext& in, const CubicSpline& W, double pair_floor,
                       const SurfaceGhosts& ghosts, Points& grad, Scalars& sum) {
  if (ghosts.empty()) return;
  const int N = static_cast<int>(in.x.cols());
  const double V0 = in.dx * in.dx, rs = W.support();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    Vec2 gi = Vec2::Zero();
    double si = 0.0;
    ghosts.for_each_near(in.x.col(i), rs, [&](const Vec2& d) {
      const double r = d.norm();
      gi -= W.dW(std::max(r, pair_floor)) * V0 / r * d;
      si += W.W(r) * V0;
    });
    grad.col(i) += gi;
    sum[i] += si;
  }
}

}  // namespace

void KernelSums::compute(const CorrectionContext& in, const KernelParams& params, bool nominal_volume,
                         const SurfaceGhosts* ghosts) {
  const CubicSpline W(params.kernel_h * in.dx);
  particle_kernel_sums(in, W, nominal_volume, params.pair_floor * in.dx, params.pair_unprojected * in.dx, particle_grad,
                       particle_sum, close);
  if (ghosts) ghost_kernel_sums(in, W, params.pair_floor * in.dx, *ghosts, particle_grad, particle_sum);
  wall_kernel_sums(in, W, params.wall, wall_grad, wall_sum);
}

}  // namespace fvpm
