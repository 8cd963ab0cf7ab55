#include "solver/segment_grid.hpp"

#include <algorithm>
#include <cmath>

namespace fvpm {

namespace {
// Cells per direction at most (a point cloud far larger than the walls' reach would not gain
// from more): beyond it the cells grow.
constexpr int kMaxCells = 4096;
}  // namespace

void SegmentGrid::build(const Domain& domain, const std::vector<Vec2>& shifts, const Points& x, double reach) {
  all_.clear();
  list_.clear();
  for (int s = 0; s < static_cast<int>(domain.segments.size()); ++s)
    for (int k = 0; k < static_cast<int>(shifts.size()); ++k) all_.push_back({s, k});
  n_[0] = n_[1] = 0;
  start_.assign(1, 0);
  if (all_.empty() || x.cols() == 0 || !(reach > 0.0)) return;

  const Vec2 lo = x.rowwise().minCoeff(), hi = x.rowwise().maxCoeff();
  double cell = reach;
  for (int c = 0; c < kDim; ++c) cell = std::max(cell, (hi[c] - lo[c]) / kMaxCells);
  origin_ = lo;
  inv_cell_ = 1.0 / cell;
  for (int c = 0; c < kDim; ++c) n_[c] = std::max(1, static_cast<int>(std::floor((hi[c] - lo[c]) * inv_cell_)) + 1);

  // Cell range of an image's widened bounding box (a little wider still, against round-off at
  // the cell edges; a wider range only lists more candidates).
  const double pad = reach * (1.0 + 1e-9) + 1e-12 * cell;
  auto range = [&](const WallImage& w, int lo_c[kDim], int hi_c[kDim]) {
    const WallSegment& seg = domain.segments[w.segment];
    const Vec2 a = seg.a + shifts[w.shift], b = seg.b + shifts[w.shift];
    for (int c = 0; c < kDim; ++c) {
      const double l = (std::min(a[c], b[c]) - pad - origin_[c]) * inv_cell_;
      const double h = (std::max(a[c], b[c]) + pad - origin_[c]) * inv_cell_;
      lo_c[c] = std::max(0, static_cast<int>(std::floor(l)));
      hi_c[c] = std::min(n_[c] - 1, static_cast<int>(std::floor(h)));
    }
  };
  const int ncell = n_[0] * n_[1];
  start_.assign(ncell + 1, 0);
  for (const WallImage& w : all_) {
    int a[kDim], b[kDim];
    range(w, a, b);
    for (int cy = a[1]; cy <= b[1]; ++cy)
      for (int cx = a[0]; cx <= b[0]; ++cx) ++start_[cx + n_[0] * cy + 1];
  }
  for (int c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  list_.resize(start_[ncell]);
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (const WallImage& w : all_) {  // in (s, k) order, so every cell's list is too
    int a[kDim], b[kDim];
    range(w, a, b);
    for (int cy = a[1]; cy <= b[1]; ++cy)
      for (int cx = a[0]; cx <= b[0]; ++cx) list_[fill[cx + n_[0] * cy]++] = w;
  }
}

std::span<const WallImage> SegmentGrid::near(const Vec2& p) const {
  if (n_[0] == 0) return all_;
  const double fx = (p.x() - origin_.x()) * inv_cell_, fy = (p.y() - origin_.y()) * inv_cell_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < n_[0] && fy < n_[1])) return all_;
  const int c = static_cast<int>(fx) + n_[0] * static_cast<int>(fy);
  return {list_.data() + start_[c], list_.data() + start_[c + 1]};
}

}  // namespace fvpm
