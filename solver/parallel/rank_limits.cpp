#include "solver/parallel/rank_limits.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "solver/parallel/bisection.hpp"

namespace fvpm::parallel {

namespace {
// Why `ranks` subdomains fail, or nothing. Only an empty subdomain does: its thickness does not
// matter (rank_limits.hpp).
std::optional<std::string> failure(const Points& x, const Domain& domain, int ranks) {
  SerialCommunicator serial;
  const Decomposition dec = bisect(x, {}, domain, ranks, serial);
  std::vector<long long> count(static_cast<std::size_t>(ranks), 0);
  for (int i = 0; i < static_cast<int>(x.cols()); ++i) ++count[dec.owner(x.col(i))];
  for (int r = 0; r < ranks; ++r)
    if (count[r] == 0) return fmt::format("subdomain {} holds no particle", r);
  return std::nullopt;
}
}  // namespace

RankCheck check_ranks(const Points& x, const Domain& domain, double w, int ranks) {
  RankCheck out;
  const int n = static_cast<int>(x.cols());
  if (ranks < 1) {
    out = {false, 1, fmt::format("{} ranks: the rank count must be at least 1", ranks)};
    return out;
  }
  if (!(w > 0.0) || !std::isfinite(w)) {
    out = {false, 0, fmt::format("the halo width {} is not a positive number", w)};
    return out;
  }
  const char* axis = "xy";
  for (int c = 0; c < kDim; ++c)
    if (domain.periodic[c] && domain.period(c) < w) {
      out = {false, 0, fmt::format("the halo width {:.4g} exceeds the periodic length {:.4g} in {}: it cannot be distributed (run it serially)",
                                   w, domain.period(c), axis[c])};
      return out;
    }
  if (n == 0) {
    out = {false, 0, "no particles to distribute"};
    return out;
  }
  const std::optional<std::string> why = failure(x, domain, ranks);
  if (!why) {
    out.largest = ranks;
    return out;
  }
  // Whether a count leaves a subdomain empty depends on ties in the coordinates (a lattice's
  // columns), not monotonically on R, and a try bisects all particles (~0.15 s at 640k), so no
  // full scan: the kLinearTries counts below min(R - 1, N), then the powers of two and three times
  // powers of two below them (the regular RCB trees), the first that passes.
  constexpr int kLinearTries = 16;
  const int top = std::max(1, std::min(ranks - 1, n));
  std::vector<int> tries;
  for (int r = top; r >= 1 && r > top - kLinearTries; --r) tries.push_back(r);
  std::vector<int> regular;
  for (long long p = 1; p <= top; p *= 2) {
    regular.push_back(static_cast<int>(p));
    if (3 * p <= top) regular.push_back(static_cast<int>(3 * p));
  }
  std::sort(regular.rbegin(), regular.rend());
  for (int r : regular)
    if (r <= top - kLinearTries) tries.push_back(r);
  out.ok = false;
  out.largest = 0;
  for (int r : tries)
    if (!failure(x, domain, r)) {
      out.largest = r;
      break;
    }
  out.reason = fmt::format("{} ranks for {} particles: {}; {} ranks fit", ranks, n, *why, out.largest);
  return out;
}

}  // namespace fvpm::parallel
