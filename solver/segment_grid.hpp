// The wall segments near a point, without a loop over every segment per particle.
//
// A uniform grid of square cells of side `reach` over the box of the given points. Each cell lists
// every wall image (segment s shifted by the periodic image shift k of Domain::image_shifts()) whose
// bounding box, widened by `reach`, overlaps the cell: a superset of the images within `reach` of
// any point of the cell. The list is in the order (s, k) of the double loop over segments and
// shifts, so a loop over near(x) that applies the same exact distance test keeps the same images in
// the same order as the full loop (results identical to the bit). Points outside the box get every
// image.
#pragma once

#include <span>
#include <vector>

#include "solver/domain.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct WallImage {
  int segment;  // index into Domain::segments
  int shift;    // index into the shifts given to build()
};

class SegmentGrid {
 public:
  void build(const Domain& domain, const std::vector<Vec2>& shifts, const Points& x, double reach);
  std::span<const WallImage> near(const Vec2& p) const;
  bool empty() const { return all_.empty(); }

 private:
  Vec2 origin_ = Vec2::Zero();
  double inv_cell_ = 0.0;
  int n_[kDim] = {0, 0};
  std::vector<int> start_;  // CSR over cells, size n0 * n1 + 1
  std::vector<WallImage> list_;
  std::vector<WallImage> all_;  // every image, in (s, k) order
};

}  // namespace fvpm
