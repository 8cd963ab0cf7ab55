// solver/segment_grid.hpp: the wall images near a point. A loop over a cell's candidates with an
// exact distance test keeps the same images in the same order as the loop over every segment and
// every periodic image, so the geometry and the wall terms that use it do not change by a bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "solver/domain.hpp"
#include "solver/segment_grid.hpp"

namespace {

using fvpm::Vec2;

double distance2(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 e = b - a;
  const double t = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * e)).squaredNorm();
}

using Kept = std::vector<std::pair<int, int>>;  // (segment, shift)

void expect_same_images(const fvpm::Domain& d, const fvpm::Points& x, double reach) {
  const std::vector<Vec2> shifts = d.image_shifts();
  fvpm::SegmentGrid grid;
  grid.build(d, shifts, x, reach);
  int kept_total = 0;
  for (int i = 0; i < x.cols(); ++i) {
    const Vec2 p = x.col(i);
    Kept full, fast;
    for (int s = 0; s < static_cast<int>(d.segments.size()); ++s)
      for (int k = 0; k < static_cast<int>(shifts.size()); ++k)
        if (distance2(p, d.segments[s].a + shifts[k], d.segments[s].b + shifts[k]) < reach * reach)
          full.push_back({s, k});
    for (const fvpm::WallImage& w : grid.near(p))
      if (distance2(p, d.segments[w.segment].a + shifts[w.shift], d.segments[w.segment].b + shifts[w.shift]) <
          reach * reach)
        fast.push_back({w.segment, w.shift});
    ASSERT_EQ(fast, full) << "point " << i << " at " << p.transpose();
    kept_total += static_cast<int>(full.size());
  }
  EXPECT_GT(kept_total, 0);  // the test saw walls at all
}

}  // namespace

TEST(SegmentGrid, KeepsTheImagesOfTheFullLoopInItsOrder) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  fvpm::Domain d;
  // A sawtooth floor, a slanted baffle and a box, as in the complex cavity.
  for (int k = 0; k < 40; ++k)
    d.segments.push_back({Vec2(k / 40.0, 0.02 * (k % 2)), Vec2((k + 1) / 40.0, 0.02 * ((k + 1) % 2)), 0});
  d.segments.push_back({Vec2(0.6, 0.3), Vec2(0.45, 0.7), 1});
  d.segments.push_back({Vec2(1, 0), Vec2(1, 1), 2});
  d.segments.push_back({Vec2(1, 1), Vec2(0, 1), 2});
  d.segments.push_back({Vec2(0, 1), Vec2(0, 0), 2});
  fvpm::Points x(2, 3000);
  for (int i = 0; i < x.cols(); ++i) x.col(i) = Vec2(u(rng), u(rng));
  x.col(0) = Vec2(0.0, 0.0);  // on the box's corners and edges
  x.col(1) = Vec2(1.0, 1.0);
  x.col(2) = Vec2(0.5, 1.0);
  for (double reach : {0.032, 0.07, 0.3}) expect_same_images(d, x, reach);
}

TEST(SegmentGrid, FindsImagesAcrossThePeriodicSeam) {
  // Couette-like: periodic in x, walls along the bottom and the top crossing the seam.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  fvpm::Domain d;
  d.periodic[0] = true;
  d.lo = Vec2(0, 0);
  d.hi = Vec2(1, 1);
  d.segments.push_back({Vec2(-0.2, 0.0), Vec2(0.7, 0.0), 0});
  d.segments.push_back({Vec2(0.7, 0.0), Vec2(0.8, 0.05), 0});
  d.segments.push_back({Vec2(1.1, 0.5), Vec2(-0.1, 0.5), 1});
  fvpm::Points x(2, 2000);
  for (int i = 0; i < x.cols(); ++i) x.col(i) = Vec2(u(rng), u(rng));
  for (double reach : {0.05, 0.2}) expect_same_images(d, x, reach);
}

TEST(SegmentGrid, PointsOutsideTheBoxGetEveryImage) {
  fvpm::Domain d;
  d.segments.push_back({Vec2(0, 0), Vec2(1, 0), 0});
  d.segments.push_back({Vec2(1, 0), Vec2(1, 1), 0});
  fvpm::Points x(2, 2);
  x.col(0) = Vec2(0.2, 0.2);
  x.col(1) = Vec2(0.4, 0.3);
  fvpm::SegmentGrid grid;
  grid.build(d, d.image_shifts(), x, 0.05);
  EXPECT_EQ(grid.near(Vec2(5.0, 5.0)).size(), 2u);
  EXPECT_EQ(grid.near(Vec2(0.3, 0.25)).size(), 0u);  // far from both walls
}
