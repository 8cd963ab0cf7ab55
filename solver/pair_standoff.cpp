#include "solver/pair_standoff.hpp"

#include <algorithm>
#include <cmath>

#include "solver/wallward_cut.hpp"

namespace fvpm {

PairStandoffResult PairStandoff::apply(const Geometry& g, const Domain& domain, double distance, double wall_standoff,
                                       const std::vector<Vec2>& wall_velocity, Points& xdot,
                                       const std::vector<char>* counted) {
  PairStandoffResult res;
  if (distance <= 0.0) return res;
  const NeighbourList& nl = g.neighbours();
  const int N = static_cast<int>(xdot.cols());
  const double d2 = distance * distance;
  flag_.assign(N, 0);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i)
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k)
      if (nl.xij[k].squaredNorm() < d2) {
        flag_[i] = 1;
        break;
      }
  close_.clear();
  for (int i = 0; i < N; ++i)
    if (flag_[i]) close_.push_back(i);
  if (close_.empty()) return res;

  const int M = static_cast<int>(close_.size());
  start_.resize(kDim, M);
  for (int m = 0; m < M; ++m) start_.col(m) = xdot.col(close_[m]);
  const auto wall_of = [&](const WallSegment& s) { return wall_velocity[s.wall]; };
  for (int pass = 0; pass < kPasses; ++pass) {
    old_ = xdot;  // Jacobi: every removal of this pass from the values before it
    int pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs)
    for (int m = 0; m < M; ++m) {
      const int i = close_[m];
      Vec2 acc = Vec2::Zero();
      bool acted = false;
      for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
        const double r2 = nl.xij[k].squaredNorm();
        if (!(r2 < d2) || r2 == 0.0) continue;
        const int j = nl.j[k];
        const Vec2 e = nl.xij[k] / std::sqrt(r2);
        const double closing = (Vec2(old_.col(j)) - Vec2(old_.col(i))).dot(e);  // < 0: approaching
        if (!(closing < 0.0)) continue;
        acc += (0.5 * closing) * e;  // i moves away from j by half the closing speed
        acted = true;
        if (pass == 0 && j > i && (!counted || (*counted)[i])) ++pairs;
      }
      if (!acted) continue;
      xdot.col(i) = Vec2(old_.col(i)) + acc;
      cut_wallward_at(g, domain, wall_standoff, i, xdot, wall_of);
    }
    if (pass == 0) res.pairs = pairs;
  }
  double m2 = 0.0;
  for (int m = 0; m < M; ++m)
    if (!counted || (*counted)[close_[m]]) m2 = std::max(m2, (Vec2(xdot.col(close_[m])) - Vec2(start_.col(m))).squaredNorm());
  res.max_change = std::sqrt(m2);
  return res;
}

}  // namespace fvpm
