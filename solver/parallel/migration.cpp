#include "solver/parallel/migration.hpp"

#include <algorithm>
#include <bit>
#include <numeric>
#include <stdexcept>
#include <string>

#include "solver/parallel/particle_fields.hpp"

namespace fvpm::parallel {

namespace {
// One particle on the wire: its id (bit-cast into a double slot), then every field's components.
constexpr int kRecord = 1 + state_doubles();

void pack(const ParticleState& s, const std::vector<std::int64_t>& ids, int i, double* out) {
  *out++ = std::bit_cast<double>(ids[i]);
  for (const StateField& f : kStateFields) {
    const double* d = f.data(s) + static_cast<std::ptrdiff_t>(i) * f.rows();
    for (int c = 0; c < f.rows(); ++c) *out++ = d[c];
  }
}

// The state of the records (kRecord doubles each), in ascending id order.
void unpack_sorted(const std::vector<double>& records, ParticleState& s, std::vector<std::int64_t>& ids) {
  const int n = static_cast<int>(records.size() / kRecord);
  std::vector<std::int64_t> id(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) id[k] = std::bit_cast<std::int64_t>(records[static_cast<std::size_t>(k) * kRecord]);
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return id[a] < id[b]; });
  for (int k = 1; k < n; ++k)
    if (id[order[k]] == id[order[k - 1]])
      throw std::logic_error("migrate: particle id " + std::to_string(id[order[k]]) + " is held twice");
  for (const StateField& f : kStateFields) f.resize(s, n);
  ids.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double* in = &records[static_cast<std::size_t>(order[k]) * kRecord];
    ids[k] = std::bit_cast<std::int64_t>(*in++);
    for (const StateField& f : kStateFields) {
      double* d = f.data(s) + static_cast<std::ptrdiff_t>(k) * f.rows();
      for (int c = 0; c < f.rows(); ++c) d[c] = *in++;
    }
  }
}

void check_sizes(const ParticleState& s, const std::vector<std::int64_t>& ids, const char* who) {
  const std::size_t n = static_cast<std::size_t>(s.size());
  if (ids.size() != n || static_cast<std::size_t>(s.mass.size()) != n || static_cast<std::size_t>(s.momentum.cols()) != n ||
      static_cast<std::size_t>(s.volume.size()) != n)
    throw std::invalid_argument(std::string(who) + ": the particle arrays and ids differ in length");
}
}  // namespace

MigrationStats migrate(const Decomposition& dec, ParticleState& s, std::vector<std::int64_t>& ids, Communicator& comm) {
  const int R = comm.size(), me = comm.rank();
  if (dec.ranks() != R)
    throw std::invalid_argument("migrate: a decomposition into " + std::to_string(dec.ranks()) + " subdomains for " +
                                std::to_string(R) + " ranks");
  check_sizes(s, ids, "migrate");
  const int n = s.size();
  std::vector<int> dest(static_cast<std::size_t>(n));
  std::vector<long long> count(static_cast<std::size_t>(R), 0);
  for (int i = 0; i < n; ++i) ++count[dest[i] = dec.owner(s.x.col(i))];
  std::vector<std::vector<double>> out(static_cast<std::size_t>(R));
  for (int r = 0; r < R; ++r) out[r].reserve(static_cast<std::size_t>(count[r]) * kRecord);
  for (int i = 0; i < n; ++i) {
    auto& buf = out[dest[i]];
    buf.resize(buf.size() + kRecord);
    pack(s, ids, i, buf.data() + buf.size() - kRecord);
  }
  const std::vector<long long> incoming = comm.exchange_counts(count);
  long long total = 0;
  for (long long c : incoming) total += c;
  std::vector<double> records(static_cast<std::size_t>(total) * kRecord);
  std::vector<Outgoing> sends;
  std::vector<Incoming> receives;
  std::size_t offset = 0;
  for (int r = 0; r < R; ++r) {
    if (count[r]) sends.push_back({r, out[r].data(), out[r].size() * sizeof(double)});
    if (incoming[r]) {
      receives.push_back({r, records.data() + offset, static_cast<std::size_t>(incoming[r]) * kRecord * sizeof(double)});
      offset += static_cast<std::size_t>(incoming[r]) * kRecord;
    }
  }
  comm.exchange(sends, receives);
  MigrationStats stats;
  stats.sent = n - count[me];
  stats.received = total - incoming[me];
  unpack_sorted(records, s, ids);
  return stats;
}

void keep_owned(const Decomposition& dec, int rank, ParticleState& s, std::vector<std::int64_t>& ids) {
  check_sizes(s, ids, "keep_owned");
  std::vector<double> records;
  for (int i = 0; i < s.size(); ++i)
    if (dec.owner(s.x.col(i)) == rank) {
      records.resize(records.size() + kRecord);
      pack(s, ids, i, records.data() + records.size() - kRecord);
    }
  unpack_sorted(records, s, ids);
}

}  // namespace fvpm::parallel
