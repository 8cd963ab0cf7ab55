// The load imbalance of a decomposition and the rule for when to rebalance.
//
// imbalance = max_r W_r / mean_r W_r - 1 (0: perfect; the step time of R ranks in lock step is set
// by the heaviest, so 1 / (1 + imbalance) is the efficiency lost to it). W_r: the rank's owned
// weight (its particle count by default). Rebalancing (a new bisection and a migration) is
// considered only at a Verlet rebuild, when the particles migrate and the halo is rebuilt anyway,
// and done when the imbalance exceeds the threshold.
#pragma once

#include <vector>

#include "solver/parallel/communicator.hpp"

namespace fvpm::parallel {

struct LoadBalance {
  std::vector<double> loads;  // W_r of every rank
  double max = 0.0, mean = 0.0;
  double imbalance = 0.0;     // max / mean - 1 (0 when there is no load)
};

// From every rank's load (one entry per rank).
LoadBalance load_balance(std::vector<double> loads);
// Collective: this rank's load, every rank's from a reduction.
LoadBalance measure_load(double local_load, Communicator& comm);

struct RebalanceRule {
  // Provisional: the threshold is to be measured in the solver increment (rebisection + migration
  // cost against the step-time loss of the imbalance).
  double threshold = 0.1;
  bool due(const LoadBalance& load) const { return load.imbalance > threshold; }
};

}  // namespace fvpm::parallel
