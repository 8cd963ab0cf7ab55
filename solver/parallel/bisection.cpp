#include "solver/parallel/bisection.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace fvpm::parallel {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Histogram refinement of a cut: kBins bins, kRefinements times (256^4 ~ 4e9 positions).
constexpr int kBins = 256;
constexpr int kRefinements = 4;

// Edge k of kBins equal bins over [a, b]; monotone in k, edge(0) = a and edge(kBins) = b exactly.
double edge(double a, double b, int k) { return k == kBins ? b : a + (b - a) * (static_cast<double>(k) / kBins); }

// The bin of c in [a, b) consistent with edge(): edge(k) <= c < edge(k + 1).
int bin_of(double c, double a, double b) {
  int k = static_cast<int>(std::floor((c - a) / (b - a) * kBins));
  k = std::clamp(k, 0, kBins - 1);
  while (k > 0 && c < edge(a, b, k)) --k;
  while (k < kBins - 1 && c >= edge(a, b, k + 1)) ++k;
  return k;
}
}  // namespace

Decomposition::Decomposition(std::vector<Node> nodes, const Domain& domain) : nodes_(std::move(nodes)), domain_(domain) {
  domain_.segments.clear();
  if (nodes_.empty()) throw std::invalid_argument("Decomposition: no nodes");
  boxes_.assign(static_cast<std::size_t>(nodes_[0].ranks), Box{});
  for (const Node& n : nodes_)
    if (n.axis < 0) boxes_[n.first_rank] = n.box;
}

int Decomposition::owner(const Vec2& x) const {
  const Vec2 p = domain_.wrap(x);
  int n = 0;
  while (nodes_[n].axis >= 0) n = p[nodes_[n].axis] < nodes_[n].cut ? nodes_[n].below : nodes_[n].above;
  return nodes_[n].first_rank;
}

void Decomposition::ranks_near(const Vec2& p, double w, std::vector<int>& out) const {
  out.clear();
  near(0, p, w, out);
}

// The per-axis distance below prunes with the same arithmetic as Box::distance, which it never
// exceeds, so no subdomain closer than w is skipped.
void Decomposition::near(int n, const Vec2& p, double w, std::vector<int>& out) const {
  const Node& node = nodes_[n];
  if (node.axis < 0) {
    if (node.box.distance(p) < w) out.push_back(node.first_rank);
    return;
  }
  const double c = p[node.axis];
  if (std::max(c - node.cut, 0.0) < w) near(node.below, p, w, out);
  if (std::max(node.cut - c, 0.0) < w) near(node.above, p, w, out);
}

bool Decomposition::operator==(const Decomposition& o) const {
  if (nodes_.size() != o.nodes_.size()) return false;
  for (std::size_t k = 0; k < nodes_.size(); ++k) {
    const Node &a = nodes_[k], &b = o.nodes_[k];
    if (a.first_rank != b.first_rank || a.ranks != b.ranks || a.axis != b.axis || a.below != b.below ||
        a.above != b.above || (a.axis >= 0 && a.cut != b.cut) || a.box.lo != b.box.lo || a.box.hi != b.box.hi)
      return false;
  }
  return true;
}

Decomposition bisect(const Points& x, std::span<const double> weights, const Domain& domain, int parts,
                     Communicator& comm) {
  if (parts < 1) throw std::invalid_argument("bisect: the rank count must be at least 1, not " + std::to_string(parts));
  const int n = static_cast<int>(x.cols());
  if (!weights.empty() && weights.size() != static_cast<std::size_t>(n))
    throw std::invalid_argument("bisect: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) +
                                " particles");
  auto weight = [&](int i) { return weights.empty() ? 1.0 : weights[i]; };

  std::vector<Decomposition::Node> nodes(1);
  nodes[0].ranks = parts;
  for (int c = 0; c < kDim; ++c)
    if (domain.periodic[c]) {
      nodes[0].box.lo[c] = domain.lo[c];
      nodes[0].box.hi[c] = domain.hi[c];
    }
  std::vector<Vec2> xs(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) xs[i] = domain.wrap(x.col(i));
  std::vector<int> where(static_cast<std::size_t>(n), 0);  // the node of every particle

  std::vector<int> active;
  if (parts > 1) active.push_back(0);
  while (!active.empty()) {
    const int A = static_cast<int>(active.size());
    std::vector<int> slot(nodes.size(), -1);
    for (int s = 0; s < A; ++s) slot[active[s]] = s;

    // Bounding box and weight of every active node's particles.
    std::vector<double> lo(2 * A, kInf), hi(2 * A, -kInf), total(A, 0.0);
    for (int i = 0; i < n; ++i) {
      const int s = slot[where[i]];
      if (s < 0) continue;
      for (int c = 0; c < kDim; ++c) {
        lo[2 * s + c] = std::min(lo[2 * s + c], xs[i][c]);
        hi[2 * s + c] = std::max(hi[2 * s + c], xs[i][c]);
      }
      total[s] += weight(i);
    }
    comm.min(lo);
    comm.max(hi);
    comm.sum(total);

    std::vector<int> axis(A);
    std::vector<double> a(A), b(A), below(A, 0.0), in_bin(A), target(A);
    for (int s = 0; s < A; ++s) {
      const Decomposition::Node& node = nodes[active[s]];
      for (int c = 0; c < kDim; ++c)
        if (lo[2 * s + c] > hi[2 * s + c]) {  // no particles: the middle of the box (or its finite edge)
          const double l = node.box.lo[c], h = node.box.hi[c];
          const double m = std::isfinite(l) && std::isfinite(h) ? 0.5 * (l + h) : std::isfinite(l) ? l
                           : std::isfinite(h) ? h : 0.0;
          lo[2 * s + c] = hi[2 * s + c] = m;
        }
      axis[s] = hi[2 * s] - lo[2 * s] >= hi[2 * s + 1] - lo[2 * s + 1] ? 0 : 1;
      a[s] = lo[2 * s + axis[s]];
      b[s] = hi[2 * s + axis[s]];
      in_bin[s] = total[s];  // weight in [a, b] (the whole node)
      target[s] = total[s] * static_cast<double>(node.ranks / 2) / node.ranks;
    }

    // Refine [a, b] so that W(x < a) = below <= target < W(x < b) = below + in_bin.
    std::vector<double> hist(static_cast<std::size_t>(A) * kBins);
    for (int pass = 0; pass < kRefinements; ++pass) {
      std::fill(hist.begin(), hist.end(), 0.0);
      for (int i = 0; i < n; ++i) {
        const int s = slot[where[i]];
        if (s < 0 || !(b[s] > a[s])) continue;
        const double c = xs[i][axis[s]];
        if (c < a[s] || c >= b[s]) continue;
        hist[static_cast<std::size_t>(s) * kBins + bin_of(c, a[s], b[s])] += weight(i);
      }
      comm.sum(hist);
      for (int s = 0; s < A; ++s) {
        if (!(b[s] > a[s])) continue;
        const double* h = &hist[static_cast<std::size_t>(s) * kBins];
        double cum = below[s];
        int k = 0;
        while (k < kBins && cum + h[k] <= target[s]) cum += h[k++];
        if (k == kBins) {  // target reached only at b (weight at x = b itself): stop there
          below[s] = cum;
          in_bin[s] = 0.0;
          a[s] = b[s];
          continue;
        }
        const double na = edge(a[s], b[s], k), nb = edge(a[s], b[s], k + 1);
        below[s] = cum;
        in_bin[s] = h[k];
        a[s] = na;
        b[s] = nb;
      }
    }

    // The cut at the nearer end of the final interval, then moved to the middle of the gap between
    // the particles on either side (same counts; no particle sits on a subdomain's edge, and an
    // edge subdomain is not 0 thick when the target falls on the last particle).
    std::vector<double> cut(A), gap_lo(A, -kInf), gap_hi(A, kInf);
    for (int s = 0; s < A; ++s) cut[s] = target[s] - below[s] <= below[s] + in_bin[s] - target[s] ? a[s] : b[s];
    for (int i = 0; i < n; ++i) {
      const int s = slot[where[i]];
      if (s < 0) continue;
      const double c = xs[i][axis[s]];
      if (c < cut[s]) gap_lo[s] = std::max(gap_lo[s], c);
      else gap_hi[s] = std::min(gap_hi[s], c);
    }
    comm.max(gap_lo);
    comm.min(gap_hi);
    for (int s = 0; s < A; ++s) {
      if (!std::isfinite(gap_lo[s]) || !std::isfinite(gap_hi[s])) continue;
      const double mid = 0.5 * (gap_lo[s] + gap_hi[s]);
      if (gap_lo[s] < mid && mid <= gap_hi[s]) cut[s] = mid;
    }

    std::vector<int> next;
    for (int s = 0; s < A; ++s) {
      const int id = active[s];
      Decomposition::Node lower, upper;
      lower.first_rank = nodes[id].first_rank;
      lower.ranks = nodes[id].ranks / 2;
      upper.first_rank = lower.first_rank + lower.ranks;
      upper.ranks = nodes[id].ranks - lower.ranks;
      lower.box = upper.box = nodes[id].box;
      lower.box.hi[axis[s]] = cut[s];
      upper.box.lo[axis[s]] = cut[s];
      nodes[id].axis = axis[s];
      nodes[id].cut = cut[s];
      nodes[id].below = static_cast<int>(nodes.size());
      nodes[id].above = nodes[id].below + 1;
      nodes.push_back(lower);
      nodes.push_back(upper);
      if (lower.ranks > 1) next.push_back(nodes[id].below);
      if (upper.ranks > 1) next.push_back(nodes[id].above);
    }
    for (int i = 0; i < n; ++i) {
      const Decomposition::Node& node = nodes[where[i]];
      if (node.axis >= 0) where[i] = xs[i][node.axis] < node.cut ? node.below : node.above;
    }
    active = std::move(next);
  }
  return Decomposition(std::move(nodes), domain);
}

}  // namespace fvpm::parallel
