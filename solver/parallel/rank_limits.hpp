// Refusal of a rank count the particles cannot carry, before anything runs: every subdomain must
// hold a particle (a rank with nothing to own; a count above the particle count, or ties of a
// lattice's columns), and no periodic length may be shorter than the halo width (the halo takes
// the images k in {-1, 0, 1} only: with w <= L an image two periods away is never within w).
// A subdomain thinner than the halo width is accepted: the halo is not a one-hop exchange with the
// adjacent subdomains; Decomposition::ranks_near finds every subdomain within w of a particle
// (the tree, exactly), and Communicator::exchange sends to any rank, so such a subdomain simply
// receives ghosts from beyond its neighbours (more ghosts and messages, the same results; the
// send lists are tested against the brute-force ghost set with subdomains thinner than w).
#pragma once

#include <string>

#include "solver/domain.hpp"
#include "solver/types.hpp"

namespace fvpm::parallel {

struct RankCheck {
  bool ok = true;
  // When refused: the largest rank count below the request found to pass (rank_limits.cpp: the 16
  // counts below an area bound, then powers of two and 3 x powers of two); 0: none.
  int largest = 1;
  std::string reason;  // empty when ok; else what fails, and `largest`
};

// x: every particle (each rank holds the case's whole initial state, or the restored one, before
// the first partition).
RankCheck check_ranks(const Points& x, const Domain& domain, double halo_width, int ranks);

}  // namespace fvpm::parallel
