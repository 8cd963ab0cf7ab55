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
  // Every subdomain holds a particle and covers at least w x w of the extent: an upper bound to
  // start the downward search from.
  const double area = (extent.hi - extent.lo).prod() / (w * w);
  int r = std::min({ranks - 1, n, static_cast<int>(std::min(area, 1e9))});
  r = std::max(r, 1);
  while (r > 1 && failure(x, domain, w, r, extent)) --r;
  out.ok = false;
  out.largest = failure(x, domain, w, r, extent) ? 0 : r;
  out.reason = fmt::format("{} ranks for {} particles with a halo width of {:.4g}: {}; at most {} ranks fit", ranks, n,
                           w, *why, out.largest);
  return out;
}

}  // namespace fvpm::parallel
