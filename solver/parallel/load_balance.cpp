#include "solver/parallel/load_balance.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace fvpm::parallel {

LoadBalance load_balance(std::vector<double> loads) {
  if (loads.empty()) throw std::invalid_argument("load_balance: no ranks");
  LoadBalance lb;
  lb.loads = std::move(loads);
  lb.max = *std::max_element(lb.loads.begin(), lb.loads.end());
  lb.mean = std::accumulate(lb.loads.begin(), lb.loads.end(), 0.0) / static_cast<double>(lb.loads.size());
  lb.imbalance = lb.mean > 0.0 ? lb.max / lb.mean - 1.0 : 0.0;
  return lb;
}

LoadBalance measure_load(double local_load, Communicator& comm) {
  std::vector<double> loads(static_cast<std::size_t>(comm.size()), 0.0);
  loads[comm.rank()] = local_load;
  comm.sum(loads);
  return load_balance(std::move(loads));
}

}  // namespace fvpm::parallel
