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
  int largest = 1;     // the largest rank count <= the requested one that passes (0: none does)
  std::string reason;  // empty when ok; else what fails, and `largest`
};

// x: every particle (each rank holds the case's whole initial state before the first partition).
// A subdomain's thickness is measured inside the periodic box in periodic directions and inside
// the particles' bounding box in the others.
RankCheck check_ranks(const Points& x, const Domain& domain, double halo_width, int ranks);

}  // namespace fvpm::parallel
