// Refusal of a rank count the particles cannot carry, before anything runs: every subdomain must
// hold a particle and be at least one halo width thick in each direction (so that its ghosts come
// from its neighbouring subdomains and from at most one periodic image), and no periodic length may
// be shorter than the halo width. The CLI (a later increment) turns a refusal into exit 2.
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

// x: every particle (each rank holds the case's whole initial state before the first partition).
// A subdomain's thickness is measured inside the periodic box in periodic directions and inside
// the particles' bounding box in the others.
RankCheck check_ranks(const Points& x, const Domain& domain, double halo_width, int ranks);

}  // namespace fvpm::parallel
