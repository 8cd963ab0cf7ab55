#include "solver/parallel/domain_decomposition.hpp"

#include <stdexcept>
#include <string>

namespace fvpm::parallel {

DomainDecomposition::DomainDecomposition(Communicator& comm, const Domain& domain, double halo_width, RebalanceRule rule)
    : comm_(&comm), domain_(domain), width_(halo_width), rule_(rule) {
  domain_.segments.clear();  // walls: every rank keeps them all, in the solver
  if (!(halo_width > 0.0)) throw std::invalid_argument("DomainDecomposition: the halo width must be positive");
}

void DomainDecomposition::partition_replicated(ParticleState& state, std::vector<std::int64_t>& ids) {
  SerialCommunicator serial;
  decomposition_ = bisect(state.x, {}, domain_, comm_->size(), serial);
  keep_owned(decomposition_, comm_->rank(), state, ids);
  halo_.build(decomposition_, state.x, ids, domain_, width_, *comm_);
}

RebuildReport DomainDecomposition::rebuild(ParticleState& state, std::vector<std::int64_t>& ids) {
  RebuildReport report;
  // The load is counted where the particles are now, i.e. after the migration the current
  // decomposition would make: the owner counts of this rank's particles, summed over ranks.
  std::vector<double> loads(static_cast<std::size_t>(comm_->size()), 0.0);
  for (int i = 0; i < state.size(); ++i) loads[decomposition_.owner(state.x.col(i))] += 1.0;
  comm_->sum(loads);
  const LoadBalance load = load_balance(std::move(loads));
  report.imbalance = load.imbalance;
  if (rule_.due(load)) {
    decomposition_ = bisect(state.x, {}, domain_, comm_->size(), *comm_);
    report.rebalanced = true;
  }
  report.migration = migrate(decomposition_, state, ids, *comm_);
  halo_.build(decomposition_, state.x, ids, domain_, width_, *comm_);
  report.ghosts = halo_.ghosts();
  return report;
}

}  // namespace fvpm::parallel
