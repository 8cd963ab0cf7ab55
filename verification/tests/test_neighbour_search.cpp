// Unit tests for solver/neighbour_search: the cell-list search against the O(N^2) reference,
// periodic seams (including unwrapped positions slightly outside the box), the minimum image,
// the symmetry of the list and the minimum periodic length; the Verlet list (NeighbourCache).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/neighbour_search.hpp"

using fvpm::Domain;
using fvpm::NeighbourList;
using fvpm::Points;
using fvpm::Vec2;

namespace {

// Displacements are differences of coordinates of magnitude <= a few L = O(1); the fast search
// forms them from wrapped positions plus an exact period shift, the reference from unwrapped
// positions minus L*round(.). Both are a few roundings of O(1) numbers, i.e. O(1e-16) apart.
constexpr double kXijTol = 1e-14;

Points random_cloud(int n, Vec2 lo, Vec2 hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y());
  Points x(2, n);
  for (int i = 0; i < n; ++i) x.col(i) = Vec2(ux(rng), uy(rng));
  return x;
}

Domain box(Vec2 lo, Vec2 hi, bool px, bool py) {
  Domain d;
  d.lo = lo;
  d.hi = hi;
  d.periodic[0] = px;
  d.periodic[1] = py;
  return d;
}

// Smallest-norm displacement over all periodic images, found independently of Domain::min_image.
Vec2 nearest_image(const Vec2& d, const Domain& dom) {
  Vec2 best = d;
  for (int sx = -3; sx <= 3; ++sx) {
    for (int sy = -3; sy <= 3; ++sy) {
      if ((sx != 0 && !dom.periodic[0]) || (sy != 0 && !dom.periodic[1])) continue;
      const Vec2 c = d + Vec2(sx * dom.period(0), sy * dom.period(1));
      if (c.squaredNorm() < best.squaredNorm()) best = c;
    }
  }
  return best;
}

// Fast search == brute force (same j in the same order, xij to kXijTol); xij is the minimum
// image; the list is symmetric. Returns the number of pairs found.
int check_search(const Points& x, const Domain& dom, double cutoff, const std::string& what) {
  SCOPED_TRACE(what);
  NeighbourList fast, ref;
  fvpm::find_neighbours(x, dom, cutoff, fast);
  fvpm::find_neighbours_brute_force(x, dom, cutoff, ref);
  const int N = static_cast<int>(x.cols());
  EXPECT_EQ(fast.start, ref.start);
  EXPECT_EQ(fast.j, ref.j);
  if (fast.start != ref.start || fast.j != ref.j) return 0;

  double max_diff = 0.0, max_image_err = 0.0;
  for (std::size_t k = 0; k < fast.xij.size(); ++k) max_diff = std::max(max_diff, (fast.xij[k] - ref.xij[k]).norm());
  EXPECT_LE(max_diff, kXijTol);

  for (int i = 0; i < N; ++i) {
    for (int k = fast.start[i]; k < fast.start[i + 1]; ++k) {
      const int j = fast.j[k];
      EXPECT_NE(j, i);
      if (k > fast.start[i]) {
        EXPECT_LT(fast.j[k - 1], j) << "list of " << i << " not strictly ascending";
      }
      const Vec2 d = fast.xij[k];
      EXPECT_LT(d.norm(), cutoff);
      // Minimum image: every other image is farther away, and it is the raw difference
      // shifted by whole periods.
      const Vec2 raw = x.col(j) - x.col(i);
      max_image_err = std::max(max_image_err, (d - nearest_image(raw, dom)).norm());
      // Symmetry: i is in j's list, with the opposite displacement.
      const auto first = fast.j.begin() + fast.start[j], last = fast.j.begin() + fast.start[j + 1];
      const auto it = std::lower_bound(first, last, i);
      if (it == last || *it != i) {
        ADD_FAILURE() << j << " is a neighbour of " << i << " but not vice versa";
        continue;
      }
      const Vec2 back = fast.xij[it - fast.j.begin()];
      // x_i - x_j from the same two wrapped positions and the opposite shift: equal up to the
      // rounding of the shift addition.
      EXPECT_LE((back + d).norm(), kXijTol) << i << " <-> " << j;
    }
  }
  EXPECT_LE(max_image_err, kXijTol);
  // Measured (written to the XML output): max |xij - xij_ref| and the distance to the nearest
  // image both <= 2.2e-16 on every cloud here.
  char buf[64];
  std::snprintf(buf, sizeof buf, "xij err %.3g, image err %.3g", max_diff, max_image_err);
  ::testing::Test::RecordProperty(what, buf);
  // Every pair closer than the cutoff was found (brute force over all images).
  int pairs = 0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      if (j != i && nearest_image(Vec2(x.col(j) - x.col(i)), dom).norm() < cutoff) ++pairs;
  EXPECT_EQ(pairs, fast.start[N]);
  return fast.start[N];
}

TEST(NeighbourSearch, RandomCloudFullyPeriodic) {
  const Domain dom = box({0, 0}, {1, 1}, true, true);
  const Points x = random_cloud(600, dom.lo, dom.hi, 1);
  EXPECT_GT(check_search(x, dom, 0.1, "unit box, cutoff 0.1"), 0);
  EXPECT_GT(check_search(x, dom, 0.33, "unit box, 3 cells per direction"), 0);
  // Non-square box with lo != 0 and a cutoff that does not divide the period.
  const Domain d2 = box({-0.7, 1.3}, {1.6, 2.4}, true, true);
  const Points x2 = random_cloud(500, d2.lo, d2.hi, 2);
  EXPECT_GT(check_search(x2, d2, 0.137, "shifted non-square box"), 0);
}

TEST(NeighbourSearch, RandomCloudPeriodicInXOnly) {
  const Domain dom = box({0, 0}, {1.5, 1}, true, false);
  // y is not periodic: the cloud may extend beyond [lo.y, hi.y).
  const Points x = random_cloud(500, {0, -0.2}, {1.5, 1.3}, 3);
  EXPECT_GT(check_search(x, dom, 0.12, "periodic in x"), 0);
  const Domain dy = box({0, 0}, {1, 1.5}, false, true);
  const Points y = random_cloud(500, {-0.2, 0}, {1.3, 1.5}, 4);
  EXPECT_GT(check_search(y, dy, 0.12, "periodic in y"), 0);
}

TEST(NeighbourSearch, RandomCloudNonPeriodic) {
  const Domain dom = box({0, 0}, {1, 1}, false, false);
  const Points x = random_cloud(500, {-0.4, 0.2}, {1.7, 0.9}, 5);
  EXPECT_GT(check_search(x, dom, 0.1, "non-periodic"), 0);
  // The cutoff larger than the whole cloud: a single cell.
  EXPECT_GT(check_search(random_cloud(40, {0, 0}, {0.3, 0.2}, 6), dom, 1.0, "one cell"), 0);
  // Degenerate sizes.
  NeighbourList nl;
  fvpm::find_neighbours(Points(2, 0), dom, 0.1, nl);
  EXPECT_EQ(nl.start, std::vector<int>{0});
  EXPECT_TRUE(nl.j.empty());
  check_search(random_cloud(1, {0, 0}, {1, 1}, 7), dom, 0.1, "single particle");
  check_search(random_cloud(1, {0, 0}, {1, 1}, 7), box({0, 0}, {1, 1}, true, true), 0.1, "single periodic");
}

// Particles at and across the periodic seam, with unwrapped coordinates up to 0.3 dx outside
// [lo, hi) (the solver evaluates the geometry at RK stage positions before wrapping).
TEST(NeighbourSearch, PeriodicSeamAndUnwrappedPositions) {
  const double L = 1.0;
  const int n = 20;
  const double dx = L / n;
  for (int periodic_y = 0; periodic_y <= 1; ++periodic_y) {
    const Domain dom = box({0, 0}, {L, L}, true, periodic_y == 1);
    std::mt19937_64 rng(11 + periodic_y);
    std::uniform_real_distribution<double> u(0.0, 1.0), off(-0.3 * dx, 0.3 * dx);
    std::vector<Vec2> p;
    // Interior jittered lattice.
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) p.emplace_back((a + 0.5) * dx + off(rng), (b + 0.5) * dx + off(rng));
    // Exactly on / just inside the seam, in x, in y and at the corners.
    const double seam[] = {0.0, L - 1e-15, std::nextafter(L, 0.0), L};  // L itself is "unwrapped"
    for (double s : seam) {
      p.emplace_back(s, u(rng));
      p.emplace_back(u(rng), s);
      p.emplace_back(s, s);
    }
    // Slightly outside [0, L) by up to 0.3 dx on every side.
    for (int q = 0; q < 40; ++q) {
      const double o = 0.3 * dx * u(rng);
      p.emplace_back(-o, u(rng));
      p.emplace_back(L + o, u(rng));
      p.emplace_back(u(rng), -o);
      p.emplace_back(u(rng), L + o);
      p.emplace_back(-o, L + 0.3 * dx * u(rng));
    }
    Points x(2, static_cast<int>(p.size()));
    for (std::size_t i = 0; i < p.size(); ++i) x.col(static_cast<int>(i)) = p[i];
    EXPECT_GT(check_search(x, dom, 2.0 * 1.6 * dx, periodic_y ? "fully periodic" : "periodic in x"), 0);
    EXPECT_GT(check_search(x, dom, 0.3 * L, periodic_y ? "fully periodic, 3 cells" : "periodic in x, 3 cells"), 0);
  }
}

// A coordinate less than half an ulp of L below the seam: v - lo < 0 but (v - lo) + L rounds to
// L. Domain::wrap maps it to lo, so it belongs in cell 0. (Unwrapped positions reach the search
// at the second RK stage, Solver::step.) At the time of writing cell_coord computes
// t = (v - lo)/L - floor(.) = 1.0 and clamps it to the last cell, while the stored position is
// the wrapped one (= lo): the particle then finds none of its neighbours (observed: 0 instead
// of 2) and none of them finds it. Fix: in cell_coord, `if (t >= 1.0) t = 0.0;` after the floor.
TEST(NeighbourSearch, CoordinateJustBelowTheSeam) {
  for (double v : {-1e-17, -1e-300, std::nextafter(0.0, -1.0)}) {
    const Domain dom = box({0, 0}, {1, 1}, true, true);
    Points x(2, 4);
    x.col(0) = Vec2(v, 0.5);     // at the seam
    x.col(1) = Vec2(0.05, 0.5);  // just inside
    x.col(2) = Vec2(0.95, 0.5);  // across the seam
    x.col(3) = Vec2(0.5, v);     // at the seam in y, far from the others
    NeighbourList nl;
    fvpm::find_neighbours(x, dom, 0.2, nl);
    EXPECT_EQ(nl.size(0), 2) << "x = " << v;
    char label[48];
    std::snprintf(label, sizeof label, "x = %.17g", v);
    check_search(x, dom, 0.2, label);
  }
}

TEST(NeighbourSearch, ShortPeriodicBoxThrows) {
  const Points x = random_cloud(10, {0, 0}, {1, 1}, 8);
  NeighbourList nl;
  // Exactly 3 cutoffs is allowed (values exact in binary).
  EXPECT_NO_THROW(fvpm::find_neighbours(x, box({0, 0}, {0.75, 1}, true, false), 0.25, nl));
  EXPECT_THROW(fvpm::find_neighbours(x, box({0, 0}, {0.75, 1}, true, false), 0.2500001, nl), std::invalid_argument);
  EXPECT_THROW(fvpm::find_neighbours(x, box({0, 0}, {1, 0.5}, false, true), 0.2, nl), std::invalid_argument);
  EXPECT_THROW(fvpm::find_neighbours(x, box({0, 0}, {1, 1}, true, true), 0.34, nl), std::invalid_argument);
  // Non-periodic directions have no minimum length.
  EXPECT_NO_THROW(fvpm::find_neighbours(x, box({0, 0}, {0.1, 0.1}, false, false), 0.5, nl));
}

// The Verlet list gives, at every call, the brute-force list bit for bit (same j, same order,
// xij = min_image(x_j - x_i) exactly), while particles drift across periodic seams and through a
// non-periodic box; it rebuilds only when some particle has moved more than half the skin.
TEST(NeighbourSearch, ReverseEntriesPointBack) {
  const Domain dom = box({0, 0}, {1, 1}, true, false);
  const Points x = random_cloud(300, {0, 0}, {1, 1}, 5);
  NeighbourList nl;
  fvpm::find_neighbours(x, dom, 0.12, nl);
  ASSERT_EQ(nl.rev.size(), nl.j.size());
  const int N = static_cast<int>(x.cols());
  for (int i = 0; i < N; ++i)
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const int r = nl.rev[k], j = nl.j[k];
      ASSERT_GE(r, nl.start[j]);
      ASSERT_LT(r, nl.start[j + 1]);
      EXPECT_EQ(nl.j[r], i);
      EXPECT_EQ(nl.rev[r], k);
    }
}

TEST(NeighbourCache, EqualsTheBruteForceListBitForBitWhileParticlesMove) {
  for (const bool periodic : {true, false}) {
    SCOPED_TRACE(periodic ? "periodic" : "closed box");
    const Domain dom = box({0, 0}, {1, 1}, periodic, periodic);
    const double cutoff = 0.1;  // skin 0.01: a rebuild after about 0.005 of motion
    Points x = random_cloud(400, {0, 0}, {1, 1}, 11);
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> angle(0.0, 2.0 * std::acos(-1.0));
    Points v(2, x.cols());
    for (int i = 0; i < x.cols(); ++i) {
      const double a = angle(rng);
      v.col(i) = Vec2(std::cos(a), std::sin(a));
    }
    fvpm::NeighbourCache cache;
    NeighbourList got, ref, prev;
    const int calls = 60;
    long changed = 0, unchanged = 0, unchanged_at_rebuilds = 0;
    for (int c = 0; c < calls; ++c) {
      fvpm::find_neighbours_brute_force(x, dom, cutoff, ref);
      const long rebuilds = cache.rebuilds();
      cache.find(x, dom, cutoff, got);
      // changed(): exactly the lists whose j differ from the previous call's, between rebuilds
      // and across them (every list at the first call).
      ASSERT_EQ(cache.changed().size(), static_cast<std::size_t>(x.cols()));
      const bool rebuilt = cache.rebuilds() > rebuilds;
      for (int i = 0; i < x.cols(); ++i) {
        const bool differs = c == 0 || !std::equal(ref.j.begin() + ref.start[i], ref.j.begin() + ref.start[i + 1],
                                                   prev.j.begin() + prev.start[i], prev.j.begin() + prev.start[i + 1]);
        ASSERT_EQ(cache.changed()[i] != 0, differs) << "call " << c << ", particle " << i << (rebuilt ? " (rebuilt)" : "");
        if (c > 0) (differs ? changed : unchanged) += 1;
        unchanged_at_rebuilds += c > 0 && rebuilt && !differs;
      }
      prev = ref;
      ASSERT_EQ(got.start, ref.start) << "call " << c;
      ASSERT_EQ(got.j, ref.j) << "call " << c;
      for (std::size_t k = 0; k < ref.xij.size(); ++k) ASSERT_EQ(got.xij[k], ref.xij[k]) << "call " << c << ", entry " << k;
      // The reverse entries through the wide list's map equal the searched ones.
      ASSERT_EQ(got.rev, ref.rev) << "call " << c;
      x += 0.001 * v;  // 0.001 per call: rebuilds every 5th call at the most
      for (int i = 0; i < x.cols(); ++i) x.col(i) = dom.wrap(x.col(i));
    }
    EXPECT_EQ(cache.calls(), calls);
    EXPECT_GE(cache.rebuilds(), calls / 5);   // the criterion does trigger
    EXPECT_LE(cache.rebuilds(), calls / 4 + 1);  // and the list is reused in between
    EXPECT_GT(changed, 0);        // between rebuilds some lists change
    EXPECT_GT(unchanged, changed);  // and most do not
    EXPECT_GT(unchanged_at_rebuilds, 0);  // also across rebuilds
  }
}

TEST(NeighbourCache, RebuildsForANewCutoffOrDomainAndKeepsTheShortBoxError) {
  const Points x = random_cloud(50, {0, 0}, {1, 1}, 13);
  fvpm::NeighbourCache cache;
  NeighbourList a, ref;
  cache.find(x, box({0, 0}, {1, 1}, true, true), 0.2, a);
  cache.find(x, box({0, 0}, {1, 1}, true, true), 0.2, a);
  EXPECT_EQ(cache.rebuilds(), 1);
  cache.find(x, box({0, 0}, {1, 1}, true, true), 0.25, a);  // new cutoff
  fvpm::find_neighbours_brute_force(x, box({0, 0}, {1, 1}, true, true), 0.25, ref);
  EXPECT_EQ(a.j, ref.j);
  cache.find(x, box({0, 0}, {1, 1}, false, false), 0.25, a);  // periodicity gone
  fvpm::find_neighbours_brute_force(x, box({0, 0}, {1, 1}, false, false), 0.25, ref);
  EXPECT_EQ(a.j, ref.j);
  EXPECT_EQ(cache.rebuilds(), 3);
  // Exactly 3 cutoffs: no room for a skin, still valid; beyond: the same error as find_neighbours.
  EXPECT_NO_THROW(cache.find(x, box({0, 0}, {0.75, 1}, true, false), 0.25, a));
  fvpm::find_neighbours_brute_force(x, box({0, 0}, {0.75, 1}, true, false), 0.25, ref);
  EXPECT_EQ(a.j, ref.j);
  EXPECT_THROW(cache.find(x, box({0, 0}, {0.75, 1}, true, false), 0.2500001, a), std::invalid_argument);
}

}  // namespace
