// Recursive coordinate bisection (RCB) of the particles over R ranks, any R >= 1.
//
// A node holding r ranks is cut across the longer side of its particles' bounding box into
// floor(r/2) ranks below the cut and ceil(r/2) above, the cut placed where the weight below it is
// floor(r/2)/r of the node's (weights: one per particle by default). The root is the periodic box
// in periodic directions and the whole line in the others. The cuts are found from global
// reductions only (weighted histograms refined four times, so 256^4 ~ 4e9 positions along the
// extent, then the cut moved to the middle of the gap between the particles either side), so the
// result does not depend on which ranks hold which particles: with counts (exact sums) the
// distributed call and a one-process call over all particles give the same tree bit for bit (the
// MPI tests check it); with weights, up to the rounding of the sums. With tied coordinates (an
// unperturbed lattice) a node cannot be cut more finely than its columns; the cut then falls
// between the columns nearer the target.
#pragma once

#include <span>
#include <vector>

#include "solver/domain.hpp"
#include "solver/parallel/box.hpp"
#include "solver/parallel/communicator.hpp"
#include "solver/types.hpp"

namespace fvpm::parallel {

class Decomposition {
 public:
  struct Node {
    int first_rank = 0, ranks = 1;  // the ranks first_rank .. first_rank + ranks - 1
    Box box;
    int axis = -1;                  // -1: a leaf (rank first_rank)
    double cut = 0.0;               // below: x[axis] < cut
    int below = -1, above = -1;     // children
  };

  Decomposition() = default;  // one rank owning everything
  Decomposition(std::vector<Node> nodes, const Domain& domain);

  int ranks() const { return static_cast<int>(boxes_.size()); }
  const Box& box(int rank) const { return boxes_[rank]; }
  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  // The rank whose subdomain holds x (wrapped into the periodic box first).
  int owner(const Vec2& x) const;
  // Every rank (ascending) whose subdomain is closer than w to the point p (p not wrapped: the
  // caller passes each periodic image itself).
  void ranks_near(const Vec2& p, double w, std::vector<int>& out) const;
  bool operator==(const Decomposition& o) const;

 private:
  void near(int node, const Vec2& p, double w, std::vector<int>& out) const;
  std::vector<Node> nodes_{Node{}};
  std::vector<Box> boxes_{Box{}};
  Domain domain_;  // periodicity and box only (wrap)
};

// RCB of the particles at x (this rank's; together with the other ranks' the whole set) into
// `parts` subdomains (parts need not equal comm.size(): the tests cut one process's particles
// into 3). weights: empty for one per particle, else one non-negative weight per particle.
Decomposition bisect(const Points& x, std::span<const double> weights, const Domain& domain, int parts,
                     Communicator& comm);

}  // namespace fvpm::parallel
