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
  ghost_slots_.assign(partners_.size(), {});
  for (int k = 0; k < N; ++k)
    if (!active_[k]) {
      const auto p = std::lower_bound(partners_.begin(), partners_.end(), rank_[k]) - partners_.begin();
      ghost_slots_[static_cast<std::size_t>(p)].push_back(k);
    }
  send_.assign(partners_.size(), {});
  recv_.assign(partners_.size(), {});
}

// Both ranks of a pair (j owned by rank s, k owned by rank r, within 2R) enumerate it in one order:
// k ascending by id, then j ascending, i.e. the order of the entries k -> j in the neighbour list's
// CSR. Sender s walks its ghosts k from r (ascending) and their entries to owned j: the value is
// other_side(e) = A_jk from its sweep of j. Receiver r walks its ghosts j from s, collects the
// reverse entries (k -> j, in its owned k's lists) of their entries to owned k, and sorts them: the
// CSR order again. Both loops visit only ghosts' entries. A message is the record count, a checksum
// of the pairs' ids (a mismatch of the ranks' pair sets throws) and A_jk per record.
namespace {
std::uint64_t pair_hash(std::int64_t a, std::int64_t b) {
  std::uint64_t h = static_cast<std::uint64_t>(a) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(b);
  return h * 0xBF58476D1CE4E5B9ull;
}
}  // namespace

void NarrowHalo::exchange_one_sided(Geometry& g, parallel::Communicator& comm) {
  const auto t0 = Clock::now();
  const NeighbourList& nl = g.neighbours();
  const std::size_t P = partners_.size();
  std::vector<parallel::Outgoing> out(P);
  std::vector<parallel::Incoming> in(P);
  if (pending_.size() < P) pending_.resize(P);
  for (std::size_t p = 0; p < P; ++p) {
    std::vector<double>& b = send_[p];
    b.assign(2, 0.0);
    std::uint64_t hash = 0;
    for (int k : ghost_slots_[p])
      for (int e = nl.start[k]; e < nl.start[k + 1]; ++e) {
        const int j = nl.j[e];
        if (!active_[j]) continue;
        const Vec2& a = g.other_side(e);
        b.push_back(a.x());
        b.push_back(a.y());
        hash += pair_hash(id_[j], id_[k]);
      }
    b[0] = double((b.size() - 2) / 2);
    b[1] = std::bit_cast<double>(hash);
    out[p] = {partners_[p], b.data(), b.size() * sizeof(double)};
    // The receiving side: the entries k -> j (k owned here, j a ghost from this partner).
    std::vector<int>& r = pending_[p];
    r.clear();
    for (int j : ghost_slots_[p])
      for (int e = nl.start[j]; e < nl.start[j + 1]; ++e)
        if (active_[nl.j[e]]) r.push_back(nl.rev[e]);
    std::sort(r.begin(), r.end());
    recv_[p].assign(2 + 2 * r.size(), 0.0);
    in[p] = {partners_[p], recv_[p].data(), recv_[p].size() * sizeof(double)};
  }
  comm.exchange(out, in);
  for (std::size_t p = 0; p < P; ++p) {
    const std::vector<int>& r = pending_[p];
    const double* v = recv_[p].data();
    if (v[0] != double(r.size()))
      throw std::logic_error(fmt::format("narrow halo: rank {} sent {} A_ji records, rank {} expected {}", partners_[p],
                                         v[0], me_, r.size()));
    std::uint64_t hash = 0;
    for (std::size_t m = 0; m < r.size(); ++m) {
      const int e = nl.rev[r[m]];  // the ghost j's entry j -> k
      g.set_one_sided(e, Vec2(v[2 + 2 * m], v[3 + 2 * m]));
      hash += pair_hash(id_[nl.j[r[m]]], id_[nl.j[e]]);
    }
    if (std::bit_cast<std::uint64_t>(v[1]) != hash)
      throw std::logic_error(fmt::format("narrow halo: the A_ji pairs of rank {} and rank {} differ", partners_[p], me_));
    times_.records += static_cast<long long>(r.size());
  }
  times_.one_sided += seconds_since(t0);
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
