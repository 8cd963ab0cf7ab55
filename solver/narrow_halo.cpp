#include "solver/narrow_halo.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <stdexcept>

namespace fvpm {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
constexpr int kRecord = 4;     // id_j, id_k (bit-cast), A_jk (2)
constexpr int kTransport = 8;  // xdot (2), grad rho (2), grad u (4, column major)
}  // namespace

void NarrowHalo::layout(const std::vector<int>& source, const std::vector<std::int64_t>& own_ids,
                        const parallel::Halo& halo, int me) {
  me_ = me;
  source_ = source;
  const int N = static_cast<int>(source.size());
  active_.assign(N, 0);
  rank_.resize(N);
  id_.resize(N);
  owned_slot_.assign(own_ids.size(), -1);
  for (int k = 0; k < N; ++k) {
    const int s = source[k];
    if (s >= 0) {
      active_[k] = 1;
      rank_[k] = me;
      id_[k] = own_ids[s];
      owned_slot_[s] = k;
    } else {
      rank_[k] = halo.ghost_ranks()[-s - 1];
      id_[k] = halo.ghost_ids()[-s - 1];
    }
  }
  // Every rank this one sends ghosts to, or receives ghosts from (the halo's lists are symmetric:
  // a send list exists exactly where the receiver has that source).
  partners_.clear();
  for (const parallel::SendList& s : halo.sends())
    if (s.rank != me) partners_.push_back(s.rank);
  for (int r : halo.ghost_ranks())
    if (r != me) partners_.push_back(r);
  std::sort(partners_.begin(), partners_.end());
  partners_.erase(std::unique(partners_.begin(), partners_.end()), partners_.end());
  send_.assign(partners_.size(), {});
  recv_.assign(partners_.size(), {});
}

// Both ranks of a pair (j owned by s, k owned by r) enumerate it in the same order: j ascending
// by slot (= id), then j's entries k ascending (= id). Sender s walks its owned j and their
// entries to ghosts from r; receiver r walks its ghosts from s and their entries to owned k.
// Each message starts with its record count.
void NarrowHalo::exchange_one_sided(Geometry& g, const parallel::Halo& halo, parallel::Communicator& comm) {
  (void)halo;
  const auto t0 = Clock::now();
  const NeighbourList& nl = g.neighbours();
  const int N = static_cast<int>(source_.size());
  const std::size_t P = partners_.size();
  auto partner = [&](int rank) {
    return static_cast<std::size_t>(std::lower_bound(partners_.begin(), partners_.end(), rank) - partners_.begin());
  };
  std::vector<long long> expected(P, 0);
  for (std::size_t p = 0; p < P; ++p) send_[p].assign(1, 0.0);
  for (int j = 0; j < N; ++j) {
    if (active_[j]) {
      for (int k = nl.start[j]; k < nl.start[j + 1]; ++k) {
        const int o = nl.j[k];
        if (active_[o]) continue;
        std::vector<double>& b = send_[partner(rank_[o])];
        const Vec2& a = g.one_sided(k);
        b.insert(b.end(), {std::bit_cast<double>(id_[j]), std::bit_cast<double>(id_[o]), a.x(), a.y()});
      }
    } else {
      const std::size_t p = partner(rank_[j]);
      for (int k = nl.start[j]; k < nl.start[j + 1]; ++k) expected[p] += active_[nl.j[k]];
    }
  }
  std::vector<parallel::Outgoing> out(P);
  std::vector<parallel::Incoming> in(P);
  for (std::size_t p = 0; p < P; ++p) {
    send_[p][0] = double((send_[p].size() - 1) / kRecord);
    out[p] = {partners_[p], send_[p].data(), send_[p].size() * sizeof(double)};
    recv_[p].assign(1 + static_cast<std::size_t>(expected[p]) * kRecord, 0.0);
    in[p] = {partners_[p], recv_[p].data(), recv_[p].size() * sizeof(double)};
  }
  comm.exchange(out, in);
  std::vector<std::size_t> next(P, 1);
  for (std::size_t p = 0; p < P; ++p)
    if (recv_[p][0] != double(expected[p]))
      throw std::logic_error(fmt::format("narrow halo: rank {} sent {} A_ji records, rank {} expected {}", partners_[p],
                                         recv_[p][0], me_, expected[p]));
  for (int j = 0; j < N; ++j) {
    if (active_[j]) continue;
    const std::size_t p = partner(rank_[j]);
    for (int k = nl.start[j]; k < nl.start[j + 1]; ++k) {
      const int o = nl.j[k];
      if (!active_[o]) continue;
      const double* r = recv_[p].data() + next[p];
      next[p] += kRecord;
      if (std::bit_cast<std::int64_t>(r[0]) != id_[j] || std::bit_cast<std::int64_t>(r[1]) != id_[o])
        throw std::logic_error(fmt::format("narrow halo: rank {} got the A_ji record of the pair ({}, {}) for ({}, {})",
                                           me_, std::bit_cast<std::int64_t>(r[0]), std::bit_cast<std::int64_t>(r[1]),
                                           id_[j], id_[o]));
      g.set_one_sided(k, Vec2(r[2], r[3]));
    }
  }
  times_.one_sided += seconds_since(t0);
  for (std::size_t p = 0; p < P; ++p) times_.records += expected[p];
}

void NarrowHalo::exchange_transport(Points& xdot, FluxEvaluator& flux, parallel::Halo& halo,
                                    parallel::Communicator& comm) {
  const auto t0 = Clock::now();
  std::vector<Vec2>& grho = flux.density_gradients();
  std::vector<Mat2>& gu = flux.velocity_gradients();
  const int n = static_cast<int>(owned_slot_.size());
  own_buf_.resize(static_cast<std::size_t>(n) * kTransport);
  for (int o = 0; o < n; ++o) {
    const int k = owned_slot_[o];
    double* v = own_buf_.data() + static_cast<std::ptrdiff_t>(o) * kTransport;
    v[0] = xdot(0, k);
    v[1] = xdot(1, k);
    v[2] = grho[k].x();
    v[3] = grho[k].y();
    for (int c = 0; c < 4; ++c) v[4 + c] = gu[k].data()[c];
  }
  ghost_buf_.resize(static_cast<std::size_t>(halo.ghosts()) * kTransport);
  const parallel::HaloField f{own_buf_.data(), ghost_buf_.data(), kTransport, false};
  halo.exchange(std::span<const parallel::HaloField>(&f, 1), comm);
  const int N = static_cast<int>(source_.size());
  for (int k = 0; k < N; ++k) {
    if (source_[k] >= 0) continue;
    const double* v = ghost_buf_.data() + static_cast<std::ptrdiff_t>(-source_[k] - 1) * kTransport;
    xdot(0, k) = v[0];
    xdot(1, k) = v[1];
    grho[k] = Vec2(v[2], v[3]);
    for (int c = 0; c < 4; ++c) gu[k].data()[c] = v[4 + c];
  }
  times_.transport += seconds_since(t0);
}

}  // namespace fvpm
