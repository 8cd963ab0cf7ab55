#include "solver/neighbour_search.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fvpm {

namespace {

struct Grid {
  Vec2 origin;
  double cell;
  int n[kDim];
  bool periodic[kDim];
};

Grid make_grid(const Points& x, const Domain& domain, double cutoff) {
  Grid g{};
  g.cell = cutoff;
  for (int c = 0; c < kDim; ++c) {
    g.periodic[c] = domain.periodic[c];
    if (domain.periodic[c]) {
      const double L = domain.period(c);
      if (L < 3.0 * cutoff)
        throw std::invalid_argument("neighbour search: periodic length " + std::to_string(L) +
                                    " is shorter than 3 cutoffs (" + std::to_string(3 * cutoff) + ")");
      g.origin[c] = domain.lo[c];
      g.n[c] = static_cast<int>(std::floor(L / cutoff));  // cells at least `cutoff` wide
    } else {
      double lo = 0.0, hi = 0.0;
      if (x.cols() > 0) {
        lo = x.row(c).minCoeff();
        hi = x.row(c).maxCoeff();
      }
      g.origin[c] = lo;
      g.n[c] = std::max(1, static_cast<int>(std::floor((hi - lo) / cutoff)) + 1);
    }
  }
  return g;
}

inline int cell_coord(const Grid& g, const Domain& domain, double v, int c) {
  if (g.periodic[c]) {
    const double L = domain.period(c);
    double t = (v - domain.lo[c]) / L;
    t -= std::floor(t);
    if (t >= 1.0) t = 0.0;  // v just below lo by less than half an ulp: wrap() maps it to lo
    int k = static_cast<int>(t * g.n[c]);
    return std::min(k, g.n[c] - 1);
  }
  int k = static_cast<int>(std::floor((v - g.origin[c]) / g.cell));
  return std::clamp(k, 0, g.n[c] - 1);
}

// out.start[i + 1] holds the count of particle i: turn the counts into CSR offsets and size the
// entry arrays.
void counts_to_offsets(NeighbourList& out) {
  const int N = static_cast<int>(out.start.size()) - 1;
  for (int i = 0; i < N; ++i) out.start[i + 1] += out.start[i];
  out.j.resize(out.start[N]);
  out.xij.resize(out.start[N]);
  out.rev.resize(out.start[N]);
}

// rev[k] by binary search in j's sorted list (the lists built from scratch).
void reverse_by_search(NeighbourList& nl) {
  const int N = static_cast<int>(nl.start.size()) - 1;
  nl.rev.resize(nl.j.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const int j = nl.j[k];
      const auto first = nl.j.begin() + nl.start[j], last = nl.j.begin() + nl.start[j + 1];
      nl.rev[k] = static_cast<int>(std::lower_bound(first, last, i) - nl.j.begin());
    }
  }
}

}  // namespace

void find_neighbours(const Points& x, const Domain& domain, double cutoff, NeighbourList& out) {
  const int N = static_cast<int>(x.cols());
  const Grid g = make_grid(x, domain, cutoff);
  const int ncell = g.n[0] * g.n[1];

  // Counting sort of particles into cells; coordinates wrapped into the periodic box and
  // stored in cell order, so that the inner loop reads contiguous memory.
  std::vector<int> cell_of(N), cell_start(ncell + 1, 0), sorted(N);
  for (int i = 0; i < N; ++i) {
    const int cx = cell_coord(g, domain, x(0, i), 0), cy = cell_coord(g, domain, x(1, i), 1);
    cell_of[i] = cx + g.n[0] * cy;
    ++cell_start[cell_of[i] + 1];
  }
  for (int c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<Vec2> xs(N);
  {
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    for (int i = 0; i < N; ++i) {
      const int s = fill[cell_of[i]]++;
      sorted[s] = i;
      xs[s] = domain.wrap(x.col(i));
    }
  }
  std::vector<int> slot(N);
  for (int s = 0; s < N; ++s) slot[sorted[s]] = s;

  const double cut2 = cutoff * cutoff;
  const Vec2 period(domain.period(0), domain.period(1));
  // Visits the candidates of particle i. With at least 3 cells per periodic direction, each
  // neighbouring cell is a single image, whose shift is known from the cell offset.
  auto visit = [&](int i, auto&& emit) {
    const int cx = cell_of[i] % g.n[0], cy = cell_of[i] / g.n[0];
    const Vec2 xi = xs[slot[i]];
    for (int dy = -1; dy <= 1; ++dy) {
      int yy = cy + dy;
      double sy = 0.0;
      if (yy < 0 || yy >= g.n[1]) {
        if (!g.periodic[1]) continue;
        sy = yy < 0 ? -period.y() : period.y();
        yy = yy < 0 ? yy + g.n[1] : yy - g.n[1];
      }
      for (int dx = -1; dx <= 1; ++dx) {
        int xx = cx + dx;
        double sx = 0.0;
        if (xx < 0 || xx >= g.n[0]) {
          if (!g.periodic[0]) continue;
          sx = xx < 0 ? -period.x() : period.x();
          xx = xx < 0 ? xx + g.n[0] : xx - g.n[0];
        }
        const int c = xx + g.n[0] * yy;
        const Vec2 off(sx - xi.x(), sy - xi.y());
        for (int s = cell_start[c]; s < cell_start[c + 1]; ++s) {
          const Vec2 d = xs[s] + off;
          if (d.squaredNorm() < cut2 && sorted[s] != i) emit(sorted[s], d);
        }
      }
    }
  };

  out.start.assign(N + 1, 0);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    int n = 0;
    visit(i, [&](int, const Vec2&) { ++n; });
    out.start[i + 1] = n;
  }
  counts_to_offsets(out);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const int k0 = out.start[i];
    int k = k0;
    visit(i, [&](int j, const Vec2& d) {
      out.j[k] = j;
      out.xij[k] = d;
      ++k;
    });
    // Insertion sort by j: lists are short and nearly sorted, and the order must not
    // depend on the thread count.
    for (int a = k0 + 1; a < k; ++a) {
      const int jj = out.j[a];
      const Vec2 dd = out.xij[a];
      int b = a - 1;
      while (b >= k0 && out.j[b] > jj) {
        out.j[b + 1] = out.j[b];
        out.xij[b + 1] = out.xij[b];
        --b;
      }
      out.j[b + 1] = jj;
      out.xij[b + 1] = dd;
    }
  }
  reverse_by_search(out);
}

bool NeighbourCache::valid_for(const Points& x, const Domain& domain, double cutoff) const {
  if (cutoff != cutoff_ || x.cols() != x_ref_.cols()) return false;
  for (int c = 0; c < kDim; ++c)
    if (domain.periodic[c] != periodic_[c] || (domain.periodic[c] && (domain.lo[c] != lo_[c] || domain.hi[c] != hi_[c])))
      return false;
  // Two particles approach by at most the sum of their displacements; keep a margin for the
  // round-off of the minimum image.
  const double lim2 = 0.25 * skin_ * skin_ * (1.0 - 1e-6);
  const int N = static_cast<int>(x.cols());
  bool ok = true;
#pragma omp parallel for schedule(static) reduction(&& : ok)
  for (int i = 0; i < N; ++i) ok = ok && domain.min_image(Vec2(x.col(i) - x_ref_.col(i))).squaredNorm() <= lim2;
  return ok;
}

void NeighbourCache::find(const Points& x, const Domain& domain, double cutoff, NeighbourList& out) {
  ++calls_;
  const bool rebuilt = !valid_for(x, domain, cutoff);
  if (rebuilt) {
    double skin = skin_fraction_ * cutoff;
    for (int c = 0; c < kDim; ++c)
      if (domain.periodic[c]) skin = std::max(0.0, std::min(skin, domain.period(c) / 3.0 - cutoff));
    find_neighbours(x, domain, cutoff + skin, wide_);  // throws for a periodic length below 3 cutoffs
    // The displacements of the wide list are not used again (each call recomputes them from the
    // current positions): release them (16 B per wide entry).
    std::vector<Vec2>().swap(wide_.xij);
    x_ref_ = x;
    cutoff_ = cutoff;
    skin_ = skin;
    for (int c = 0; c < kDim; ++c) periodic_[c] = domain.periodic[c];
    lo_ = domain.lo;
    hi_ = domain.hi;
    ++rebuilds_;
  }
  const int N = static_cast<int>(x.cols());
  const double cut2 = cutoff * cutoff;
  const int W = static_cast<int>(wide_.j.size());
  kept_.resize(W);
  changed_.resize(N);
  out.start.assign(N + 1, 0);
  // Two passes over the wide list: the counts (and which entries are kept), then the kept entries
  // with their displacements computed again (the same operations, so the same bits) instead of
  // stored between the passes (16 B per wide entry).
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const Vec2 xi = x.col(i);
    int n = 0;
    bool changed = rebuilt;
    for (int k = wide_.start[i]; k < wide_.start[i + 1]; ++k) {
      const bool keep = domain.min_image(Vec2(x.col(wide_.j[k]) - xi)).squaredNorm() < cut2;
      changed |= (kept_[k] >= 0) != keep;  // kept_ holds the previous call's entries
      kept_[k] = keep ? 0 : -1;
      n += keep;
    }
    out.start[i + 1] = n;
    changed_[i] = changed;
  }
  counts_to_offsets(out);
  source_.resize(out.start[N]);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const Vec2 xi = x.col(i);
    int m = out.start[i];
    for (int k = wide_.start[i]; k < wide_.start[i + 1]; ++k) {
      if (kept_[k] < 0) continue;
      out.j[m] = wide_.j[k];
      out.xij[m] = domain.min_image(Vec2(x.col(wide_.j[k]) - xi));
      source_[m] = k;
      kept_[k] = m;
      ++m;
    }
  }
  const int M = out.start[N];
#pragma omp parallel for schedule(static)
  for (int m = 0; m < M; ++m) out.rev[m] = kept_[wide_.rev[source_[m]]];
}

void find_neighbours_brute_force(const Points& x, const Domain& domain, double cutoff, NeighbourList& out) {
  const int N = static_cast<int>(x.cols());
  out.start.assign(N + 1, 0);
  out.j.clear();
  out.xij.clear();
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      if (j == i) continue;
      const Vec2 d = domain.min_image(Vec2(x.col(j) - x.col(i)));
      if (d.norm() < cutoff) {
        out.j.push_back(j);
        out.xij.push_back(d);
      }
    }
    out.start[i + 1] = static_cast<int>(out.j.size());
  }
  reverse_by_search(out);
}

}  // namespace fvpm
