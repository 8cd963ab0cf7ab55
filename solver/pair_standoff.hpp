// The pair standoff (numerics.pair_standoff; docs/numerics.md §8a, "Pair standoff"): the pair
// analogue of the wall standoff. For every pair closer than r_s whose transport velocities close,
// (xdot_j - xdot_i) . e_ij < 0 with e_ij = x_ij / |x_ij|, the closing component is removed, half
// from each: xdot_i += 1/2 ((xdot_j - xdot_i) . e_ij) e_ij and the opposite for j, so the pair's
// mean transport velocity is kept. Like the wall standoff it only chooses the transport velocity,
// which ALE FVPM leaves free (mass and momentum flow through the moving faces), so the scheme stays
// conservative; it acts with every correction, `none` included.
//
// Order: applied to xdot = u + delta after the correction (cap, surface rules, wall filter) and
// after the wall standoff; every pass is followed by the wall standoff again on the particles it
// changed, so a centre at the wall standoff is never moved towards the wall by its pair.
// Several close pairs: a Jacobi pass sums the removals of all of a particle's close pairs, each
// computed from the velocities before the pass (an isolated pair is done in one pass; a particle
// in several, or a pair at a wall, keeps a residual that the next pass reduces); kPasses passes.
// Deterministic and independent of the thread count: each particle accumulates over its own
// neighbour list in its order, from the previous pass's values. A particle with no close pair,
// and every particle when no pair is closer than r_s, is not touched (bit for bit).
#pragma once

#include <vector>

#include "solver/domain.hpp"
#include "solver/geometry.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct PairStandoffResult {
  int pairs = 0;            // closing pairs closer than r_s at the first pass (counted particles, once each)
  double max_change = 0.0;  // max |xdot_after - xdot_before| over the counted particles
};

class PairStandoff {
 public:
  static constexpr int kPasses = 4;
  // distance: r_s (length units; <= 0: nothing). wall_standoff (length units) and wall_velocity
  // (per wall id, the wall's motion) for the wall standoff after each pass. counted: particles whose
  // pairs and change are reported (nullptr: all; a distributed run's owned ones).
  PairStandoffResult apply(const Geometry& g, const Domain& domain, double distance, double wall_standoff,
                           const std::vector<Vec2>& wall_velocity, Points& xdot,
                           const std::vector<char>* counted = nullptr);

 private:
  std::vector<char> flag_;
  std::vector<int> close_;  // particles with a pair closer than r_s, ascending
  Points old_, start_;
};

}  // namespace fvpm
