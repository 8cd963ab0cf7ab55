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
// entry arrays (xij too unless told otherwise).
void counts_to_offsets(NeighbourList& out, bool with_xij = true) {
  const int N = static_cast<int>(out.start.size()) - 1;
  for (int i = 0; i < N; ++i) out.start[i + 1] += out.start[i];
  out.j.resize(out.start[N]);
  if (with_xij) out.xij.resize(out.start[N]);
  out.rev.resize(out.start[N]);
}

// rev[k] of a symmetric list with every j's list ascending: visiting the particles i in ascending
// order, the entries of j's list that point back are met in ascending i, i.e. in their order in
// j's list, so a cursor per particle finds each one (serial, O(pairs), no search).
void reverse_by_cursor(NeighbourList& nl, std::vector<int>& cursor) {
  const int N = static_cast<int>(nl.start.size()) - 1;
  nl.rev.resize(nl.j.size());
  cursor.assign(nl.start.begin(), nl.start.end() - 1);
  const int* j = nl.j.data();
  int* rev = nl.rev.data();
  int* cur = cursor.data();
  for (int i = 0; i < N; ++i)
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) rev[k] = cur[j[k]]++;
}

// The cell-list search: out.start, out.j (ascending) and out.rev of every pair closer than
// `cutoff`, and per entry payload(d) in pay (d = x_j - x_i, minimum image).
template <class P, class MakePayload>
void cell_list(const Points& x, const Domain& domain, double cutoff, NeighbourList& out, std::vector<P>& pay,
               MakePayload payload, CellListScratch& sc) {
  const int N = static_cast<int>(x.cols());
  const Grid g = make_grid(x, domain, cutoff);
  const int ncell = g.n[0] * g.n[1];

  // Counting sort of particles into cells; coordinates wrapped into the periodic box and
  // stored in cell order, so that the inner loop reads contiguous memory.
  sc.cell_of.resize(N);
  sc.cell_start.assign(ncell + 1, 0);
  sc.sorted.resize(N);
  sc.xs.resize(N);
  sc.slot.resize(N);
  for (int i = 0; i < N; ++i) {
    const int cx = cell_coord(g, domain, x(0, i), 0), cy = cell_coord(g, domain, x(1, i), 1);
    sc.cell_of[i] = cx + g.n[0] * cy;
    ++sc.cell_start[sc.cell_of[i] + 1];
  }
  int most = 0;  // the most particles in a cell
  for (int c = 0; c < ncell; ++c) {
    most = std::max(most, sc.cell_start[c + 1]);
    sc.cell_start[c + 1] += sc.cell_start[c];
  }
  sc.fill.assign(sc.cell_start.begin(), sc.cell_start.end() - 1);
  for (int i = 0; i < N; ++i) {
    const int s = sc.fill[sc.cell_of[i]]++;
    sc.sorted[s] = i;
    sc.xs[s] = domain.wrap(x.col(i));
  }
  for (int s = 0; s < N; ++s) sc.slot[sc.sorted[s]] = s;
  const int* cell_of = sc.cell_of.data();
  const int* cell_start = sc.cell_start.data();
  const int* sorted = sc.sorted.data();
  const int* slot = sc.slot.data();
  const Vec2* xs = sc.xs.data();

  const double cut2 = cutoff * cutoff;
  const Vec2 period(domain.period(0), domain.period(1));
  // Visits the candidates of particle i. With at least 3 cells per periodic direction, each
  // neighbouring cell is a single image, whose shift is known from the cell offset.
  auto visit = [&](int i, auto&& candidate) {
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
          candidate(sorted[s], d, (d.squaredNorm() < cut2) & (sorted[s] != i));
        }
      }
    }
  };

  // Counts, then the entries; both without a branch per candidate (about a third of the
  // candidates of the 3 x 3 cells are neighbours: a coin toss).
  out.start.assign(N + 1, 0);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    int n = 0;
    visit(i, [&](int, const Vec2&, bool in) { n += in; });
    out.start[i + 1] = n;
  }
  counts_to_offsets(out, false);
  pay.resize(out.j.size());
#pragma omp parallel
  {
    std::vector<int> bj(9 * static_cast<std::size_t>(most) + 1);  // every candidate fits
    std::vector<P> bp(bj.size());
#pragma omp for schedule(static)
    for (int i = 0; i < N; ++i) {
      int n = 0;
      visit(i, [&](int j, const Vec2& d, bool in) {
        bj[n] = j;
        bp[n] = payload(d);
        n += in;
      });
      // Insertion sort by j: lists are short and nearly sorted, and the order must not depend on
      // the thread count.
      for (int a = 1; a < n; ++a) {
        const int jj = bj[a];
        const P pp = bp[a];
        int b = a - 1;
        for (; b >= 0 && bj[b] > jj; --b) {
          bj[b + 1] = bj[b];
          bp[b + 1] = bp[b];
        }
        bj[b + 1] = jj;
        bp[b + 1] = pp;
      }
      std::copy(bj.begin(), bj.begin() + n, out.j.begin() + out.start[i]);
      std::copy(bp.begin(), bp.begin() + n, pay.begin() + out.start[i]);
    }
  }
  reverse_by_cursor(out, sc.cursor);
}

}  // namespace

void find_neighbours(const Points& x, const Domain& domain, double cutoff, NeighbourList& out) {
  CellListScratch sc;
  cell_list(x, domain, cutoff, out, out.xij, [](const Vec2& d) { return d; }, sc);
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

// The wide list at the current positions, with keep_ = 1 on the pairs closer than c - s (sure to
// stay within c: each end moves by less than s/2 (1 - 5e-7) before the next rebuild, and the
// margin 1e-9 covers the round-off of the two displacements, about 1e-16 L) and the others listed
// as unsure.
// A hash of particle i's filtered list from the wide list and the flags (the j in order).
inline std::uint64_t list_hash(const int* j, const std::uint8_t* keep, int k0, int k1) {
  std::uint64_t h = 0;
  for (int k = k0; k < k1; ++k) {
    const std::uint64_t g = h * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(j[k]) + 1;
    h = keep[k] ? g : h;
  }
  return h;
}

void NeighbourCache::rebuild(const Points& x, const Domain& domain, double cutoff) {
  const int N = static_cast<int>(x.cols());
  // The lists before the rebuild, to tell afterwards which changed (when the particles are the same).
  const bool same_particles = x_ref_.cols() == N && static_cast<int>(wide_.start.size()) == N + 1;
  hash_.resize(same_particles ? N : 0);
  if (same_particles) {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < N; ++i) hash_[i] = list_hash(wide_.j.data(), keep_.data(), wide_.start[i], wide_.start[i + 1]);
  }
  double skin = skin_fraction_ * cutoff;
  for (int c = 0; c < kDim; ++c)
    if (domain.periodic[c]) skin = std::max(0.0, std::min(skin, domain.period(c) / 3.0 - cutoff));
  const double sure = std::max(0.0, cutoff - skin), sure2 = sure * sure * (1.0 - 1e-9);
  // throws for a periodic length below 3 cutoffs
  cell_list(x, domain, cutoff + skin, wide_, keep_,
            [sure2](const Vec2& d) { return static_cast<std::uint8_t>(d.squaredNorm() < sure2); }, scratch_);
  unsure_start_.assign(N + 1, 0);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    int n = 0;
    for (int k = wide_.start[i]; k < wide_.start[i + 1]; ++k) n += keep_[k] == 0;
    unsure_start_[i + 1] = n;
  }
  for (int i = 0; i < N; ++i) unsure_start_[i + 1] += unsure_start_[i];
  unsure_.resize(unsure_start_[N]);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    int u = unsure_start_[i];
    for (int k = wide_.start[i]; k < wide_.start[i + 1]; ++k)
      if (keep_[k] == 0) unsure_[u++] = k;
  }
  x_ref_ = x;
  cutoff_ = cutoff;
  skin_ = skin;
  for (int c = 0; c < kDim; ++c) periodic_[c] = domain.periodic[c];
  lo_ = domain.lo;
  hi_ = domain.hi;
  ++rebuilds_;
}

void NeighbourCache::find(const Points& x, const Domain& domain, double cutoff, NeighbourList& out) {
  ++calls_;
  const bool rebuilt = !valid_for(x, domain, cutoff);
  if (rebuilt) rebuild(x, domain, cutoff);
  const int N = static_cast<int>(x.cols());
  const double cut2 = cutoff * cutoff;
  const int W = static_cast<int>(wide_.j.size());
  rank_.resize(W);
  kept_.resize(W);
  changed_.resize(N);
  out.start.assign(N + 1, 0);
  // The counts: the unsure entries measured (whether the list changed is whether one of them
  // flipped), then every entry's place in the filtered list and the kept entries in order, from
  // the flags, without a branch per entry.
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const Vec2 xi = x.col(i);
    bool changed = rebuilt;
    for (int u = unsure_start_[i]; u < unsure_start_[i + 1]; ++u) {
      const int k = unsure_[u];
      const std::uint8_t keep = domain.min_image(Vec2(x.col(wide_.j[k]) - xi)).squaredNorm() < cut2;
      changed |= keep != keep_[k];
      keep_[k] = keep;
    }
    const int k0 = wide_.start[i];
    if (rebuilt)
      changed = hash_.empty() || list_hash(wide_.j.data(), keep_.data(), k0, wide_.start[i + 1]) != hash_[i];
    int n = 0;
    for (int k = k0; k < wide_.start[i + 1]; ++k) {
      const int keep = keep_[k];
      rank_[k] = keep ? n : -1;
      kept_[k0 + n] = k;  // written always, kept where kept (k0 + n <= k: inside i's range)
      n += keep;
    }
    out.start[i + 1] = n;
    changed_[i] = changed;
  }
  counts_to_offsets(out);
  // The kept entries with their displacements (the same operations as the count's, so the same
  // bits) and their reverse entries.
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const Vec2 xi = x.col(i);
    const int m0 = out.start[i], n = out.start[i + 1] - m0, k0 = wide_.start[i];
    for (int r = 0; r < n; ++r) {
      const int k = kept_[k0 + r], j = wide_.j[k];
      out.j[m0 + r] = j;
      out.xij[m0 + r] = domain.min_image(Vec2(x.col(j) - xi));
      out.rev[m0 + r] = out.start[j] + rank_[wide_.rev[k]];
    }
  }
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
  std::vector<int> cursor;
  reverse_by_cursor(out, cursor);
}

}  // namespace fvpm
