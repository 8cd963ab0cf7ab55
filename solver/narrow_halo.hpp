// The narrow halo of the distributed step (docs/parallel.md, "Halo: narrow, exchanged
// dependencies"): the local set holds the owned particles and the ghosts within 2R + skin of the
// subdomain; geometry sweeps, gradients and fluxes are computed for the owned particles only
// (they have every neighbour within 2R), and what an owned particle's rates read of a ghost j
// that only j's owner can compute is exchanged each stage:
//  1. after the geometry: A_jk of every pair of a ghost j and an owned particle k (j's arc sweep;
//     it enters Gamma_kj = A_kj - A_jk, the surface test, the gradients and the GCL), sent by j's
//     owner as 2 doubles per pair in the order both ranks enumerate the pairs (with a count and a
//     checksum of the pairs' ids);
//  2. after the correction and the gradient phase: j's transport velocity xdot_j (after the
//     wall-ward cut), grad rho_j and grad u_j (MUSCL reconstruction and the viscous face gradient),
//     8 doubles per ghost through the halo's send lists.
// The ghosts' primitives are computed locally from the exchanged state (a pure function of it, so
// bit for bit their owner's). Free-surface cases need the surface classification (a flood fill
// over a wider region) and are not run with this halo (Solver::distribute refuses them).
#pragma once

#include <cstdint>
#include <vector>

#include "solver/fluxes.hpp"
#include "solver/geometry.hpp"
#include "solver/parallel/communicator.hpp"
#include "solver/parallel/halo.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct NarrowHaloTimes {
  double one_sided = 0.0, transport = 0.0;  // seconds in exchanges 1 and 2 (packing included)
  long long records = 0;                    // A_jk records received so far
};

class NarrowHalo {
 public:
  // At every layout of the local set: slot k holds owned particle source[k] (>= 0) or ghost
  // -(source[k] + 1) of `halo` (the ids of the owned particles ascending in `own_ids`).
  void layout(const std::vector<int>& source, const std::vector<std::int64_t>& own_ids, const parallel::Halo& halo,
              int me);
  // 1 for the owned slots (the active particles of Geometry::compute_active and FluxInput).
  const std::vector<char>& active() const { return active_; }

  // Collective: the ghosts' A_jk towards this rank's owned particles, into g (computed with
  // compute_active(active())). Throws std::logic_error if the pairs the ranks enumerate differ.
  void exchange_one_sided(Geometry& g, parallel::Communicator& comm);
  // Collective: xdot, grad rho and grad u of the ghosts from their owners (after the gradient
  // phase of `flux`), into the slots of xdot and of the flux evaluator's gradients.
  void exchange_transport(Points& xdot, FluxEvaluator& flux, parallel::Halo& halo, parallel::Communicator& comm);

  const NarrowHaloTimes& times() const { return times_; }

 private:
  std::vector<int> source_;
  std::vector<char> active_;
  std::vector<int> rank_;              // owner rank of every slot
  std::vector<std::int64_t> id_;       // id of every slot
  std::vector<int> owned_slot_;        // slot of owned index o
  std::vector<int> partners_;          // ranks (not this one) exchanged with, ascending
  std::vector<std::vector<int>> ghost_slots_;  // per partner: the slots of its ghosts, ascending
  std::vector<std::vector<int>> pending_;      // per partner: the entries k -> j to receive, in order
  int me_ = 0;
  std::vector<std::vector<double>> send_, recv_;
  std::vector<double> own_buf_, ghost_buf_;  // kTransport doubles per owned particle / ghost
  NarrowHaloTimes times_;
};

}  // namespace fvpm
