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
// Why `ranks` subdomains fail, or nothing.
std::optional<std::string> failure(const Points& x, const Domain& domain, double w, int ranks, const Box& extent) {
  SerialCommunicator serial;
  const Decomposition dec = bisect(x, {}, domain, ranks, serial);
  std::vector<long long> count(static_cast<std::size_t>(ranks), 0);
  for (int i = 0; i < static_cast<int>(x.cols()); ++i) ++count[dec.owner(x.col(i))];
  for (int r = 0; r < ranks; ++r)
    if (count[r] == 0) return fmt::format("subdomain {} holds no particle", r);
  if (ranks == 1) return std::nullopt;  // one subdomain: its only ghosts are its own periodic images
  const char* axis = "xy";
  for (int r = 0; r < ranks; ++r)
    for (int c = 0; c < kDim; ++c) {
      const double lo = std::max(dec.box(r).lo[c], extent.lo[c]), hi = std::min(dec.box(r).hi[c], extent.hi[c]);
      if (hi - lo < w) return fmt::format("subdomain {} is {:.4g} thick in {}, thinner than the halo width {:.4g}", r,
                                          std::max(hi - lo, 0.0), axis[c], w);
    }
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
      out = {false, 0, fmt::format("the halo width {:.4g} exceeds the periodic length {:.4g} in {}: no rank count fits",
                                   w, domain.period(c), axis[c])};
      return out;
    }
  if (n == 0) {
    out = {false, 0, "no particles to distribute"};
    return out;
  }
  Box extent;  // where thickness is measured
  for (int c = 0; c < kDim; ++c) {
    if (domain.periodic[c]) {
      extent.lo[c] = domain.lo[c];
      extent.hi[c] = domain.hi[c];
    } else {
      extent.lo[c] = x.row(c).minCoeff();
      extent.hi[c] = x.row(c).maxCoeff();
    }
  }
  const std::optional<std::string> why = failure(x, domain, w, ranks, extent);
  if (!why) {
    out.largest = ranks;
    return out;
  }
  // Every subdomain holds a particle and covers at least w x w of the extent: an upper bound. The
  // thinnest subdomain does not shrink monotonically with R (50^2, w = 0.1: 33 and 64 ranks pass,
  // 34 fails), so no binary search; and a try bisects all particles (~0.15 s at 640k particles),
  // so no full scan either: the kLinearTries counts below the bound, then the powers of two and
  // three times powers of two below it (the regular RCB trees), the first that passes.
  constexpr int kLinearTries = 16;
  const double area = (extent.hi - extent.lo).prod() / (w * w);
  const int top = std::max(1, std::min({ranks - 1, n, static_cast<int>(std::min(area, 1e9))}));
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
    if (!failure(x, domain, w, r, extent)) {
      out.largest = r;
      break;
    }
  out.reason = fmt::format("{} ranks for {} particles with a halo width of {:.4g}: {}; {} ranks fit", ranks, n, w, *why,
                           out.largest);
  return out;
}

}  // namespace fvpm::parallel
