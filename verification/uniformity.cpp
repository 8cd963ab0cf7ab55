#include "verification/uniformity.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/cubic_spline.hpp"
#include "solver/segment_grid.hpp"

namespace fvpm {

std::vector<double> nearest_neighbour_distances(const Geometry& g, double dx, double R) {
  const NeighbourList& nl = g.neighbours();
  const int N = static_cast<int>(nl.start.size()) - 1;
  std::vector<double> nn(std::max(N, 0));
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) best = std::min(best, nl.xij[k].squaredNorm());
    nn[i] = std::isfinite(best) ? std::sqrt(best) / dx : 2.0 * R / dx;
  }
  return nn;
}

RegionMetrics region_metrics(const Points& x, const Scalars& V, const std::vector<double>& nn, const Points& delta,
                             double U, const Vec2& lo, const Vec2& hi) {
  RegionMetrics m;
  double s = 0, s2 = 0, v = 0, v2 = 0, d = 0, dmax = 0, nmin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < x.cols(); ++i) {
    if (x(0, i) < lo.x() || x(0, i) > hi.x() || x(1, i) < lo.y() || x(1, i) > hi.y()) continue;
    ++m.particles;
    s += nn[i];
    s2 += nn[i] * nn[i];
    nmin = std::min(nmin, nn[i]);
    v += V[i];
    v2 += V[i] * V[i];
    const double di = delta.col(i).norm() / U;
    d += di;
    dmax = std::max(dmax, di);
  }
  if (m.particles == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.nn_min = m.nn_cv = m.volume_cv = m.mean_correction = m.max_correction = nan;
    return m;
  }
  const double n = m.particles, mean = s / n, vmean = v / n;
  m.nn_min = nmin;
  m.nn_cv = std::sqrt(std::max(s2 / n - mean * mean, 0.0)) / mean;
  m.volume_cv = std::sqrt(std::max(v2 / n - vmean * vmean, 0.0)) / vmean;
  m.mean_correction = d / n;
  m.max_correction = dmax;
  return m;
}

UniformityMetrics uniformity_metrics(const Points& x, const Scalars& V, const Geometry& g, const Domain& domain,
                                     double dx, double R, bool free_surface_case, const std::vector<char>& surface) {
  const NeighbourList& nl = g.neighbours();
  UniformityMetrics m;
  const int N = static_cast<int>(x.cols());
  if (N == 0) return m;
  m.volume_cv = std::sqrt((V.array() - V.mean()).square().mean()) / V.mean();

  const CubicSpline W(dx);
  const double rs2 = W.support() * W.support();
  const std::vector<double> nn = nearest_neighbour_distances(g, dx, R);
  // Per particle in parallel (|kernel sum - 1| and the anisotropy ratio of the interior ones), then
  // the sums in particle order, so that the result does not depend on the thread count.
  std::vector<double> dev(N), ratio(N);
  std::vector<char> counted(N);
  // Interior: no wall segment (the segments themselves, shift 0) within 2 dx.
  SegmentGrid near;
  near.build(domain, {Vec2::Zero()}, x, 2.0 * dx);
#pragma omp parallel for schedule(dynamic, 64)
  for (int i = 0; i < N; ++i) {
    counted[i] = 0;
    bool interior = !(surface.size() == static_cast<std::size_t>(N) && surface[i]);
    for (const WallImage& w : near.near(x.col(i))) {
      if (!interior) break;
      interior = distance_to_segment(x.col(i), domain.segments[w.segment]) >= 2.0 * dx;
    }
    if (!interior) continue;
    double ks = W.W(0.0) * V[i];
    Mat2 T = Mat2::Zero();
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const Vec2 d = nl.xij[k];
      const double r2 = d.squaredNorm();
      if (r2 < rs2 && r2 > 0) {
        const double r = std::sqrt(r2);
        const double w = W.W(r);
        ks += w * V[nl.j[k]];
        T += w * (d / r) * (d / r).transpose();
      }
    }
    counted[i] = 1;
    dev[i] = std::abs(ks - 1.0);
    Eigen::SelfAdjointEigenSolver<Mat2> es(T);
    const double lmax = es.eigenvalues()[1];
    ratio[i] = lmax > 0 ? es.eigenvalues()[0] / lmax : 0.0;
  }
  double ks_max = 0, ks_sq = 0, an_min = 1, an_sum = 0;
  int n_int = 0;
  for (int i = 0; i < N; ++i) {
    if (!counted[i]) continue;
    ++n_int;
    ks_max = std::max(ks_max, dev[i]);
    ks_sq += dev[i] * dev[i];
    an_min = std::min(an_min, ratio[i]);
    an_sum += ratio[i];
  }
  double s = 0, s2 = 0;
  for (double v : nn) {
    s += v;
    s2 += v * v;
  }
  m.nn_min = *std::min_element(nn.begin(), nn.end());
  m.nn_mean = s / N;
  m.nn_cv = std::sqrt(std::max(s2 / N - m.nn_mean * m.nn_mean, 0.0)) / m.nn_mean;
  m.kernel_sum_dev = ks_max;
  m.kernel_sum_rms = n_int ? std::sqrt(ks_sq / n_int) : 0.0;
  m.anisotropy_min = an_min;
  m.anisotropy_mean = n_int ? an_sum / n_int : 1.0;

  // Largest empty circle on a dx/4 grid: distance to the nearest particle, via a bucket grid.
  Vec2 lo, hi;
  if (domain.periodic[0] && domain.periodic[1]) {
    lo = domain.lo;
    hi = domain.hi;
  } else {
    lo = x.rowwise().minCoeff();
    hi = x.rowwise().maxCoeff();
    for (const auto& sg : domain.segments) {
      lo = lo.cwiseMin(sg.a).cwiseMin(sg.b);
      hi = hi.cwiseMax(sg.a).cwiseMax(sg.b);
    }
    for (int c = 0; c < kDim; ++c)
      if (domain.periodic[c]) {
        lo[c] = domain.lo[c];
        hi[c] = domain.hi[c];
      }
  }
  const double cs = R;  // bucket size
  const int bx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / cs)));
  const int by = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / cs)));
  std::vector<std::vector<int>> bucket(static_cast<std::size_t>(bx) * by);
  auto bucket_of = [&](const Vec2& p, int& ix, int& iy) {
    ix = std::clamp(static_cast<int>(std::floor((p.x() - lo.x()) / cs)), 0, bx - 1);
    iy = std::clamp(static_cast<int>(std::floor((p.y() - lo.y()) / cs)), 0, by - 1);
  };
  for (int i = 0; i < N; ++i) {
    int ix, iy;
    bucket_of(domain.wrap(x.col(i)), ix, iy);
    bucket[static_cast<std::size_t>(iy) * bx + ix].push_back(i);
  }
  const double gstep = 0.25 * dx;
  const int gx = static_cast<int>(std::floor((hi.x() - lo.x()) / gstep)) + 1,
            gy = static_cast<int>(std::floor((hi.y() - lo.y()) / gstep)) + 1;
  // Search radius 2R (beyond it report 2R); with a free surface only points within R of a particle
  // count, and those have their nearest particle in the 3 x 3 buckets around them.
  const int reach = free_surface_case ? 1 : 2;
  const bool closed = domain.closed && !free_surface_case;
  const auto around = [&](int ix, int iy, auto&& visit) {  // the buckets within `reach` of (ix, iy)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dxb = -reach; dxb <= reach; ++dxb) {
        int xx = ix + dxb, yy = iy + dy;
        if (domain.periodic[0]) xx = ((xx % bx) + bx) % bx;
        if (domain.periodic[1]) yy = ((yy % by) + by) % by;
        if (xx < 0 || xx >= bx || yy < 0 || yy >= by) continue;
        visit(bucket[static_cast<std::size_t>(yy) * bx + xx]);
      }
  };
  // With a free surface only the buckets with a particle around them hold points that count (most
  // of a dam-break tank is air): the others are skipped before their candidates are gathered. The
  // bucket of a grid point is that of its column and of its row.
  std::vector<char> occupied(bucket.size(), 1);
  if (free_surface_case)
    for (int iy = 0; iy < by; ++iy)
      for (int ix = 0; ix < bx; ++ix) {
        bool any = false;
        around(ix, iy, [&](const std::vector<int>& bk) { any = any || !bk.empty(); });
        occupied[static_cast<std::size_t>(iy) * bx + ix] = any;
      }
  std::vector<int> row_bucket(static_cast<std::size_t>(gy));
  for (int b = 0; b < gy; ++b) {
    int ix;
    bucket_of(Vec2(lo.x(), lo.y() + b * gstep), ix, row_bucket[static_cast<std::size_t>(b)]);
  }
  double vmax = 0.0;
#pragma omp parallel reduction(max : vmax)
  {
    std::vector<int> cand;  // the particles of the buckets around the current bucket
    int cand_ix = -1, cand_iy = -1;
#pragma omp for schedule(static)
    for (int a = 0; a < gx; ++a) {
      cand_ix = -1;
      int ix, iy_unused;
      bucket_of(Vec2(lo.x() + a * gstep, lo.y()), ix, iy_unused);
      for (int b = 0; b < gy; ++b) {
        const int iy = row_bucket[static_cast<std::size_t>(b)];
        if (!occupied[static_cast<std::size_t>(iy) * bx + ix]) continue;  // nothing within R
        const Vec2 p(lo.x() + a * gstep, lo.y() + b * gstep);  // includes the lattice's empty corners
        if (closed && !inside_closed_walls(p, domain.segments)) continue;
        if (ix != cand_ix || iy != cand_iy) {  // consecutive points mostly share a bucket
          cand_ix = ix;
          cand_iy = iy;
          cand.clear();
          around(ix, iy, [&](const std::vector<int>& bk) { cand.insert(cand.end(), bk.begin(), bk.end()); });
        }
        if (free_surface_case && cand.empty()) continue;  // nothing within R
        double best = 4.0 * R * R;
        for (int j : cand) best = std::min(best, domain.min_image(Vec2(x.col(j)) - p).squaredNorm());
        const double d = std::sqrt(best);
        if (free_surface_case && d > R) continue;
        vmax = std::max(vmax, d);
      }
    }
  }
  m.void_radius = vmax / dx;
  return m;
}

}  // namespace fvpm
