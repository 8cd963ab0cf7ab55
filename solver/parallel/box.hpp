// An axis-aligned box [lo, hi) of the plane; a bound may be infinite (a subdomain at the edge of a
// non-periodic direction extends to infinity, so that a particle that moves out still has an owner).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/types.hpp"

namespace fvpm::parallel {

struct Box {
  Vec2 lo = Vec2::Constant(-std::numeric_limits<double>::infinity());
  Vec2 hi = Vec2::Constant(std::numeric_limits<double>::infinity());

  bool contains(const Vec2& p) const {
    return p.x() >= lo.x() && p.x() < hi.x() && p.y() >= lo.y() && p.y() < hi.y();
  }
  // Euclidean distance from p to the box (0 inside).
  double distance(const Vec2& p) const {
    double d2 = 0.0;
    for (int c = 0; c < kDim; ++c) {
      const double d = std::max({lo[c] - p[c], 0.0, p[c] - hi[c]});
      d2 += d * d;
    }
    return std::sqrt(d2);
  }
};

}  // namespace fvpm::parallel
