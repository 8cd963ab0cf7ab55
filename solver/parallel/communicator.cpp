#include "solver/parallel/communicator.hpp"

#include <cstring>
#include <stdexcept>

namespace fvpm::parallel {

std::vector<long long> SerialCommunicator::exchange_counts(std::span<const long long> send) {
  if (send.size() != 1) throw std::invalid_argument("SerialCommunicator::exchange_counts: one count expected");
  return {send[0]};
}

void SerialCommunicator::exchange(std::span<const Outgoing> sends, std::span<const Incoming> receives) {
  if (sends.size() != receives.size()) throw std::logic_error("SerialCommunicator::exchange: unmatched messages");
  for (std::size_t m = 0; m < sends.size(); ++m) {
    if (sends[m].rank != 0 || receives[m].rank != 0 || sends[m].bytes != receives[m].bytes)
      throw std::logic_error("SerialCommunicator::exchange: a message to a rank other than 0 or of a wrong size");
    if (sends[m].bytes) std::memcpy(receives[m].data, sends[m].data, sends[m].bytes);
  }
}

std::vector<double> SerialCommunicator::gather_all(std::span<const double> values) {
  return {values.begin(), values.end()};
}

}  // namespace fvpm::parallel
