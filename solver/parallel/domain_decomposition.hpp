// The distributed layer as the run driver will use it (next increment): one object per run that
// holds the decomposition and the halo of this rank and performs, at the right moments, the
// partition at the start, the migration (and, when due, the rebalancing) at a Verlet rebuild and
// the ghost exchanges at every stage. The solver's loops then run over owned + ghost particles.
#pragma once

#include <cstdint>
#include <vector>

#include "solver/domain.hpp"
#include "solver/parallel/bisection.hpp"
#include "solver/parallel/communicator.hpp"
#include "solver/parallel/halo.hpp"
#include "solver/parallel/load_balance.hpp"
#include "solver/parallel/migration.hpp"
#include "solver/particles.hpp"

namespace fvpm::parallel {

struct RebuildReport {
  bool rebalanced = false;
  double imbalance = 0.0;  // before any rebalancing
  MigrationStats migration;
  int ghosts = 0;
};

class DomainDecomposition {
 public:
  // comm outlives this object. halo_width: see docs/parallel.md (wide or narrow halo).
  DomainDecomposition(Communicator& comm, const Domain& domain, double halo_width, RebalanceRule rule = {});

  // Collective, at the start: state and ids hold every particle on every rank (the case's initial
  // state, or a resumed file); each rank keeps the particles of its subdomain. The bisection runs on
  // each rank over all particles with identical results, so no message is needed but the halo's.
  void partition_replicated(ParticleState& state, std::vector<std::int64_t>& ids);
  // Collective, at a Verlet rebuild: rebalance if the rule says so, migrate, rebuild the halo.
  RebuildReport rebuild(ParticleState& state, std::vector<std::int64_t>& ids);

  const Decomposition& decomposition() const { return decomposition_; }
  Halo& halo() { return halo_; }
  const Halo& halo() const { return halo_; }
  Communicator& comm() { return *comm_; }
  const RebalanceRule& rule() const { return rule_; }

 private:
  Communicator* comm_;
  Domain domain_;
  double width_;
  RebalanceRule rule_;
  Decomposition decomposition_;
  Halo halo_;
};

}  // namespace fvpm::parallel
