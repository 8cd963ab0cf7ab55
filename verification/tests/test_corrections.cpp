// Transport velocity corrections: registry-wide contract, the particle-free wall term, corners,
// segment invariance, Nestor's per-segment additivity, free-surface rules and void classification.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "methods/free_surface_rules.hpp"
#include "methods/registry.hpp"
#include "solver/geometry.hpp"

using namespace fvpm;

namespace {

// A particle cloud with its geometry and the CorrectionContext the solver would build.
struct Scene {
  Points x, u;
  Scalars V;
  Domain domain;
  Geometry g;
  std::vector<char> surface;
  double dx = 0.05, h = 0.04, U = 1.0, dt = 0.002;
  bool free_surface = false;

  void build() {
    g.compute(x, domain, 2.0 * h, true);
    V = Eigen::Map<const Scalars>(g.volumes().data(), static_cast<Eigen::Index>(g.volumes().size()));
    u = Points::Zero(2, x.cols());
    surface.assign(x.cols(), 0);
    for (int i = 0; i < g.size(); ++i) surface[i] = g.has_free_surface(i);
  }
  CorrectionContext input() const {
    return CorrectionContext{x, u, V, g, domain, surface, 0.0, dt, dx, h, U, free_surface};
  }
};

Scene periodic_lattice(int n) {
  Scene s;
  s.dx = 1.0 / n;
  s.h = 0.8 * s.dx;
  s.domain.periodic[0] = s.domain.periodic[1] = true;
  s.x.resize(2, n * n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) s.x.col(a * n + b) = Vec2((a + 0.5) * s.dx, (b + 0.5) * s.dx);
  return s;
}

// Box [0,1]^2 with walls, each side split into `pieces` collinear segments at uneven break points.
std::vector<WallSegment> box_walls(int pieces) {
  const Vec2 c[5] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}};
  std::vector<WallSegment> w;
  for (int side = 0; side < 4; ++side) {
    double t0 = 0.0;
    for (int p = 0; p < pieces; ++p) {
      // Uneven pieces: break points follow a quadratic map of the uniform ones.
      const double u1 = double(p + 1) / pieces;
      const double t1 = p + 1 == pieces ? 1.0 : 0.5 * (u1 + u1 * u1);
      w.push_back({c[side] + t0 * (c[side + 1] - c[side]), c[side] + t1 * (c[side + 1] - c[side]), 0});
      t0 = t1;
    }
  }
  return w;
}

Scene box_lattice(int n, int pieces) {
  Scene s;
  s.dx = 1.0 / n;
  s.h = 0.8 * s.dx;
  s.domain.segments = box_walls(pieces);
  s.x.resize(2, n * n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) s.x.col(a * n + b) = Vec2((a + 0.5) * s.dx, (b + 0.5) * s.dx);
  return s;
}

// Open tank [0,1] x [0,1] (walls left, bottom, right; free top), an na x nb lattice of spacing dx
// from the corner, without the particles (a, b) for which `hole` is true.
template <class Hole>
Scene open_tank_lattice(int na, int nb, double dx, Hole hole) {
  Scene s;
  s.dx = dx;
  s.h = 0.8 * dx;
  s.free_surface = true;
  s.domain.segments = {{Vec2(0, 1), Vec2(0, 0), 0}, {Vec2(0, 0), Vec2(1, 0), 0}, {Vec2(1, 0), Vec2(1, 1), 0}};
  std::vector<Vec2> pts;
  for (int a = 0; a < na; ++a)
    for (int b = 0; b < nb; ++b)
      if (!hole(a, b)) pts.emplace_back((a + 0.5) * dx, (b + 0.5) * dx);
  s.x.resize(2, static_cast<int>(pts.size()));
  for (std::size_t k = 0; k < pts.size(); ++k) s.x.col(static_cast<int>(k)) = pts[k];
  return s;
}

std::unique_ptr<TransportCorrection> make(const std::string& type, const Scene& s, bool walls) {
  const Config cfg = Config::from_string("[correction]\ntype = \"" + type + "\"\n", "test", {});
  return make_correction(cfg, walls ? s.domain : Domain{});
}

class EveryCorrection : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(EveryCorrection, FiniteDeterministicZeroOnLatticeRestoringCapped) {
  const std::string type = GetParam();
  Scene s = periodic_lattice(16);
  s.build();
  auto c = make(type, s, false);
  Points d1, d2;
  c->compute(s.input(), d1);
  ASSERT_EQ(d1.cols(), s.x.cols());
  EXPECT_TRUE(d1.allFinite());
  // Zero on a perfect lattice (symmetry; round-off of sums of ~20 terms of size ~U).
  EXPECT_LT(d1.colwise().norm().maxCoeff(), 1e-12 * s.U) << type;

  // One particle displaced by 0.05 dx towards +x.
  const int i = 8 * 16 + 8;
  s.x(0, i) += 0.05 * s.dx;
  s.build();
  c->compute(s.input(), d1);
  c->compute(s.input(), d2);
  EXPECT_TRUE(d1.allFinite());
  EXPECT_EQ((d1 - d2).cwiseAbs().maxCoeff(), 0.0) << type << ": not deterministic";
  if (c->cap() > 0.0) {
    EXPECT_LT(d1(0, i), -0.01 * s.U) << type << ": not restoring";
    EXPECT_NEAR(d1(1, i), 0.0, 1e-12) << type;
  } else {
    EXPECT_EQ(d1.cwiseAbs().maxCoeff(), 0.0) << type;  // `none` is zero everywhere
  }
  // A large displacement hits the cap and never exceeds it.
  s.x(0, i) += 0.35 * s.dx;
  s.build();
  c->compute(s.input(), d1);
  EXPECT_LE(d1.colwise().norm().maxCoeff(), c->cap() * s.U * (1 + 1e-12)) << type;
  if (c->cap() > 0.0) {
    EXPECT_NEAR(d1.col(i).norm(), c->cap() * s.U, 1e-12) << type << ": expected at the cap";
    EXPECT_NEAR(c->cap(), 0.25, 1e-15);
  }
}

namespace {

// Disordered scenes for the contract: a jittered periodic lattice, a jittered box with walls split
// into uneven pieces, and a jittered open tank with a hole (physical free surface and a void), all
// with a non-zero fluid velocity.
std::vector<std::pair<std::string, Scene>> contract_scenes() {
  std::vector<std::pair<std::string, Scene>> out;
  auto jitter = [](Scene& s, double amplitude) {
    for (int i = 0; i < s.x.cols(); ++i)
      s.x.col(i) += amplitude * s.dx * Vec2(std::sin(7.3 * i + 0.4), std::cos(3.1 * i + 1.1));
  };
  auto flow = [](Scene& s) {
    for (int i = 0; i < s.x.cols(); ++i) s.u.col(i) = Vec2(std::sin(2.0 * s.x(1, i)), -0.5 * std::cos(3.0 * s.x(0, i)));
  };
  Scene periodic = periodic_lattice(16);
  jitter(periodic, 0.3);
  Scene box = box_lattice(16, 3);
  jitter(box, 0.3);
  Scene tank = open_tank_lattice(20, 10, 0.05, [](int a, int b) { return a >= 9 && a <= 11 && b >= 4 && b <= 6; });
  jitter(tank, 0.2);
  for (auto* s : {&periodic, &box, &tank}) {
    s->build();
    flow(*s);
  }
  out.emplace_back("periodic", periodic);
  out.emplace_back("walls", box);
  out.emplace_back("free surface", tank);
  return out;
}

Points compute_with_threads(TransportCorrection& c, const Scene& s, int threads) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Points d;
  c.compute(s.input(), d);
  omp_set_num_threads(before);
  return d;
}

}  // namespace

// The contract of solver/correction.hpp, for every registered correction (a new one is tested
// without a line here): complete, finite, |delta| <= cap U, deterministic, thread-count independent.
TEST_P(EveryCorrection, KeepsTheContractOnDisorderedCloudsWithWallsAndFreeSurfaces) {
  const std::string type = GetParam();
  for (const auto& [what, s] : contract_scenes()) {
    auto c = make(type, s, true);
    EXPECT_EQ(c->name(), type);
    const Points d1 = compute_with_threads(*c, s, 1);
    ASSERT_EQ(d1.rows(), 2) << type << ", " << what;
    ASSERT_EQ(d1.cols(), s.x.cols()) << type << ", " << what;
    EXPECT_TRUE(d1.allFinite()) << type << ", " << what;
    EXPECT_LE(d1.colwise().norm().maxCoeff(), c->cap() * s.U * (1 + 1e-12)) << type << ", " << what;
    for (int threads : {2, 3}) {
      const Points d2 = compute_with_threads(*c, s, threads);
      EXPECT_EQ((d1 - d2).cwiseAbs().maxCoeff(), 0.0) << type << ", " << what << ": differs with " << threads
                                                      << " threads";
    }
    Points stale = Points::Constant(2, s.x.cols(), 7.0);  // overwritten completely, whatever it held
    c->compute(s.input(), stale);
    EXPECT_EQ((d1 - stale).cwiseAbs().maxCoeff(), 0.0) << type << ", " << what << ": not deterministic";
    if (c->cap() > 0.0) {
      EXPECT_GT(d1.colwise().norm().maxCoeff(), 0.0) << type << ", " << what << ": vacuous";
    }
  }
}

TEST(Registry, AKeyTheChosenCorrectionDoesNotReadIsAnError) {
  const Scene s = box_lattice(16, 1);
  struct Bad {
    std::string type, key;
  };
  for (const Bad& b : std::vector<Bad>{{"nestor", "kernel_h"},
                                       {"nestor", "pair_floor"},
                                       {"nestor", "pair_unprojected"},
                                       {"nestor", "wall_offset"},
                                       {"nestor", "length"},
                                       {"oger", "particle_coefficient"},
                                       {"oger", "coefficient"},
                                       {"lind", "length"},
                                       {"none", "cap"},
                                       {"none", "wall_filter"}}) {
    const Config cfg = Config::from_string("[correction]\ntype = \"" + b.type + "\"\n" + b.key + " = 0.5\n", "case.toml");
    try {
      make_correction(cfg, s.domain);
      ADD_FAILURE() << b.type << " accepted " << b.key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "case.toml");
      EXPECT_EQ(e.key(), "correction." + b.key);
      EXPECT_NE(e.reason().find("not a parameter of correction '" + b.type + "'"), std::string::npos) << e.what();
    }
  }
  // Its own keys are accepted, and the message lists them.
  const Config ok = Config::from_string("[correction]\ntype = \"nestor\"\ncutoff = 1.5\ncap = 0.3\n", "case.toml");
  EXPECT_NO_THROW(make_correction(ok, s.domain));
  try {
    make_correction(Config::from_string("[correction]\ntype = \"nestor\"\nkernel_h = 1.0\n", "case.toml"), s.domain);
  } catch (const ConfigError& e) {
    EXPECT_NE(e.reason().find("cutoff"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("particle_coefficient"), std::string::npos) << e.what();
  }
}

// methods/surface_ghosts.hpp: with the ghosts (one per physical surface particle, dx beyond it along
// its normal) a lattice below a flat free surface is an equilibrium of every correction, and a
// particle of the second row displaced by 0.1 dx along the normal is sent back from either side.
// (Without the ghosts the near-surface rule passes only the inward half of this restoring motion.)
TEST(SurfaceGhosts, LatticeBelowAFlatSurfaceIsAnEquilibriumAndNormalDisplacementsAreRestored) {
  const int nb = 10;
  const Scene tank = open_tank_lattice(20, nb, 0.05, [](int, int) { return false; });  // index a * nb + b
  const int probe = 10 * nb + (nb - 2);  // second row from the top, mid-tank
  for (const std::string type : {"oger", "lind", "nestor"}) {
    const Config cfg = Config::from_string(
        "[correction]\ntype = \"" + type + "\"\nsurface_ghosts = true\n", "test", {});
    auto c = make_correction(cfg, tank.domain);
    Scene s = tank;
    s.build();
    Points d;
    c->compute(s.input(), d);
    ASSERT_TRUE(d.allFinite()) << type;
    // Columns 6-13 are more than 2 dx (every correction's reach) from the side walls; rows 6-9 are
    // within reach of the ghosts (the top row, 9, is a surface particle: tangential part only).
    for (int a = 6; a <= 13; ++a)
      for (int b = 6; b < nb; ++b)
        EXPECT_LT(d.col(a * nb + b).norm(), 1e-12 * s.U) << type << " at column " << a << ", row " << b;
    for (const double shift : {0.1, -0.1}) {
      Scene m = tank;
      m.x(1, probe) += shift * m.dx;
      m.build();
      c->compute(m.input(), d);
      EXPECT_LT(d(1, probe) * shift, -1e-3 * m.U) << type << ": shift " << shift << " dx not restored";
      EXPECT_NEAR(d(0, probe), 0.0, 1e-12) << type;
    }
  }
  // The ghost search does not wrap: the option is an error in a periodic domain.
  const Scene periodic = periodic_lattice(16);
  try {
    make_correction(Config::from_string("[correction]\ntype = \"oger\"\nsurface_ghosts = true\n", "case.toml"),
                    periodic.domain);
    ADD_FAILURE() << "surface_ghosts accepted in a periodic domain";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "case.toml");
    EXPECT_EQ(e.key(), "correction.surface_ghosts");
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryCorrection, ::testing::ValuesIn(corrections().names()),
                         [](const auto& info) { return info.param; });

TEST(WallTerm, FirstRowPushedAwayFromStraightWallAndSegmentInvariant) {
  for (const std::string type : {"oger", "lind"}) {
    Scene one = box_lattice(16, 1);
    one.build();
    auto c = make(type, one, true);
    Points d1;
    c->compute(one.input(), d1);
    // Mid-wall first-row particle above the bottom wall: (8.5 dx, 0.5 dx), index a*n + b.
    const int i = 8 * 16 + 0;
    EXPECT_GT(d1(1, i), 0.05) << type << ": first row must move away from the wall";
    EXPECT_NEAR(d1(0, i), 0.0, 1e-12);
    // Notes §3.1: oger net Δx·Σ = -0.814 -> delta_y = +2 * 0.814 U = 1.63 U -> capped at 0.25 U.
    for (int pieces : {2, 7, 50}) {
      Scene split = box_lattice(16, pieces);
      split.build();
      Points d2;
      make(type, split, true)->compute(split.input(), d2);
      EXPECT_LT((d1 - d2).cwiseAbs().maxCoeff(), 1e-12) << type << " split into " << pieces;
    }
  }
}

TEST(WallTerm, UncappedLatticeValuesMatchTheNotes) {
  // With the cap lifted, oger's delta is -U l (dx^-1 units) times the notes' lattice sums
  // (docs/numerics.md, "Sources"): mid-wall first row net -0.814, corner particle (-0.407, -0.407).
  Scene s = box_lattice(16, 1);
  s.build();
  const Config cfg = Config::from_string("[correction]\ntype = \"oger\"\ncap = 10.0\n", "test", {});
  auto c = make_correction(cfg, s.domain);
  Points d;
  c->compute(s.input(), d);
  const double l = 2.0;  // default length in dx
  EXPECT_NEAR(d(1, 8 * 16 + 0) / l, 0.814, 0.002);  // +y: away from the bottom wall
  EXPECT_NEAR(d(0, 0) / l, 0.407, 0.002);
  EXPECT_NEAR(d(1, 0) / l, 0.407, 0.002);
}

TEST(WallTerm, CornerParticleMovesAlongTheBisector) {
  for (const std::string type : {"oger", "lind"}) {
    Scene s = box_lattice(16, 1);
    s.build();
    Points d;
    make(type, s, true)->compute(s.input(), d);
    const int corner = 0;  // (0.5, 0.5) dx
    EXPECT_GT(d(0, corner), 0.0) << type;
    EXPECT_NEAR(d(0, corner), d(1, corner), 1e-12) << type << ": not along the bisector";
    // Upper-right corner: pointing to (-1, -1).
    const int ur = 15 * 16 + 15;
    EXPECT_LT(d(0, ur), 0.0);
    EXPECT_NEAR(d(0, ur), d(1, ur), 1e-12) << type;
  }
}

TEST(WallTerm, NestorIsNotSegmentInvariant) {
  // Nestor's wall repulsion is summed per segment ([F] (docs/numerics.md) Sec. II.C): splitting the wall
  // adds contributions from every piece whose nearest point is within the cut-off. The test
  // documents by how much the first-row correction changes (measured values printed).
  Scene one = box_lattice(16, 1);
  one.build();
  const Config cfg = Config::from_string("[correction]\ntype = \"nestor\"\ncap = 10.0\n", "test", {});
  Points d1;
  make_correction(cfg, one.domain)->compute(one.input(), d1);
  const int i = 8 * 16 + 0;
  for (int pieces : {2, 7, 50}) {
    Scene split = box_lattice(16, pieces);
    split.build();
    Points d2;
    make_correction(cfg, split.domain)->compute(split.input(), d2);
    const double change = (d2.col(i) - d1.col(i)).norm() / d1.col(i).norm();
    const double worst = ((d2 - d1).colwise().norm().array() / d1.colwise().norm().array().max(1e-300)).maxCoeff();
    std::printf("nestor, wall split into %2d pieces: first-row (mid-wall) change %.3g, worst particle %.3g\n", pieces,
                change, worst);
    // With 50 pieces (length 0.02 < cut-off 2 dx = 0.125) several pieces are within reach of
    // every first-row particle: the push grows many-fold.
    if (pieces == 50) {
      EXPECT_GT(change, 1.0);
    }
    EXPECT_GT(worst, 0.01) << pieces;
  }
}

namespace {

// The classification as it was until 2026-12-24 (methods/free_surface_rules.hpp, rule 1), for
// comparison: the same occupancy grid, then the whole outside flood-filled from the border and
// every enclosed component labelled with its area, before the probes look.
std::vector<SurfaceKind> classify_by_whole_grid(const CorrectionContext& in, const SurfaceParams& p) {
  const int N = static_cast<int>(in.x.cols());
  std::vector<SurfaceKind> kind(N, SurfaceKind::interior);
  for (int i = 0; i < N; ++i)
    if (in.surface[i]) kind[i] = SurfaceKind::physical;
  const double R = 2.0 * in.h, c = 0.25 * in.dx;
  Vec2 lo = in.x.rowwise().minCoeff(), hi = in.x.rowwise().maxCoeff();
  lo.array() -= R + 3 * c;
  hi.array() += R + 3 * c;
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / c)), ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / c));
  std::vector<int> cell(std::size_t(nx) * ny, 0);  // 0 uncovered, 1 covered, 2 outside
  const int rc = static_cast<int>(std::ceil(R / c));
  for (int i = 0; i < N; ++i) {
    const double px = (in.x(0, i) - lo.x()) / c - 0.5, py = (in.x(1, i) - lo.y()) / c - 0.5;
    const int cx = static_cast<int>(std::lround(px)), cy = static_cast<int>(std::lround(py));
    for (int y = std::max(0, cy - rc); y <= std::min(ny - 1, cy + rc); ++y)
      for (int x = std::max(0, cx - rc); x <= std::min(nx - 1, cx + rc); ++x)
        if (((x - px) * c) * ((x - px) * c) + ((y - py) * c) * ((y - py) * c) < R * R) cell[std::size_t(y) * nx + x] = 1;
  }
  std::vector<int> label(cell.size(), -1);
  std::vector<double> area;
  std::vector<int> stack;
  // Components of the uncovered cells: the ones touching the border are the outside (2).
  for (std::size_t k0 = 0; k0 < cell.size(); ++k0) {
    if (cell[k0] != 0 || label[k0] >= 0) continue;
    const int id = static_cast<int>(area.size());
    area.push_back(0.0);
    bool outside = false;
    std::vector<int> members;
    stack.assign(1, static_cast<int>(k0));
    label[k0] = id;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      members.push_back(k);
      area[id] += c * c;
      const int x = k % nx, y = k / nx;
      outside = outside || x == 0 || y == 0 || x == nx - 1 || y == ny - 1;
      const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= nx || q[1] < 0 || q[1] >= ny) continue;
        const std::size_t kk = std::size_t(q[1]) * nx + q[0];
        if (cell[kk] == 0 && label[kk] < 0) {
          label[kk] = id;
          stack.push_back(static_cast<int>(kk));
        }
      }
    }
    if (outside)
      for (int k : members) cell[std::size_t(k)] = 2;
  }
  const double amax = p.void_max_area * in.dx * in.dx;
  for (int i = 0; i < N; ++i) {
    if (!in.surface[i] || in.geometry.free_surface_vector(i).norm() == 0.0) continue;
    const Vec2 n = in.geometry.free_surface_vector(i).normalized();
    for (double s = R + 0.5 * c; s <= R + 4.0 * c; s += 0.5 * c) {
      const Vec2 q = Vec2(in.x.col(i)) + s * n;
      const int x = static_cast<int>(std::floor((q.x() - lo.x()) / c)), y = static_cast<int>(std::floor((q.y() - lo.y()) / c));
      if (x < 0 || x >= nx || y < 0 || y >= ny) break;
      const std::size_t k = std::size_t(y) * nx + x;
      if (cell[k] == 1) continue;
      if (cell[k] == 0 && area[std::size_t(label[k])] <= amax) kind[i] = SurfaceKind::void_rim;
      break;
    }
  }
  return kind;
}

}  // namespace

TEST(FreeSurface, TheClassificationFillsOnlyWhatTheProbesMeet) {
  // Since 2026-12-24 the classification fills from the probes, only until a component proves open;
  // it must classify exactly as the whole-grid labelling. An open tank 48 x 24 with holes of 2 x 2
  // (covered), 3 x 3, 4 x 4, 5 x 5 and 7 x 7 particles and a notch open to the surface, jittered
  // (seeded), under void_max_area from 0.5 to 100 dx^2 (so each hole is a void under some and
  // surface under others).
  const auto holes = [](int a, int b) {
    const auto in = [&](int a0, int b0, int n) { return a >= a0 && a < a0 + n && b >= b0 && b < b0 + n; };
    return in(3, 3, 2) || in(9, 4, 3) || in(16, 10, 4) || in(25, 3, 5) || in(34, 9, 7) ||
           (a >= 44 && a <= 45 && b >= 17);
  };
  int voids = 0, physical = 0;
  for (int seed = 0; seed < 3; ++seed) {
    Scene s = open_tank_lattice(48, 24, 0.02, holes);
    for (int i = 0; i < s.x.cols(); ++i)
      s.x.col(i) += 0.15 * s.dx * Vec2(std::sin(7.0 * i + seed), std::cos(3.0 * i + 2.0 * seed));
    s.build();
    const CorrectionContext in = s.input();
    for (double amax : {0.5, 2.0, 4.0, 8.0, 16.0, 100.0}) {
      SurfaceParams p;
      p.void_max_area = amax;
      std::vector<SurfaceKind> kind;
      classify_surface(in, p, kind);
      const std::vector<SurfaceKind> ref = classify_by_whole_grid(in, p);
      ASSERT_EQ(kind.size(), ref.size());
      for (std::size_t i = 0; i < ref.size(); ++i) {
        ASSERT_EQ(int(kind[i]), int(ref[i])) << "seed " << seed << ", void_max_area " << amax << ", particle " << i;
        voids += kind[i] == SurfaceKind::void_rim;
        physical += kind[i] == SurfaceKind::physical;
      }
    }
  }
  // Both outcomes occur (else the comparison would prove little).
  EXPECT_GT(voids, 100);
  EXPECT_GT(physical, 100);
}

TEST(FreeSurface, ProjectionRemovesTheNormalComponentAndVoidsAreNonPhysical) {
  // Open tank 1 x 0.5 (walls left, bottom, right), 40 x 20 lattice, with a hole of 3 x 3 particles
  // removed from the middle of the fluid (a 2 x 2 hole stays covered: its centre is 1.58 dx < R from
  // the nearest particle).
  Scene s = open_tank_lattice(40, 20, 0.025, [](int a, int b) {
    return a >= 19 && a <= 21 && b >= 9 && b <= 11;  // hole of 3 x 3 particles
  });
  // Disturb the lattice so that the correction is non-zero everywhere.
  for (int i = 0; i < s.x.cols(); ++i) s.x.col(i) += 0.1 * s.dx * Vec2(std::sin(7.0 * i), std::cos(3.0 * i));
  s.build();
  const CorrectionContext in = s.input();
  std::vector<SurfaceKind> kind;
  SurfaceParams p;
  classify_surface(in, p, kind);
  int phys = 0, voids = 0;
  for (int i = 0; i < s.x.cols(); ++i) {
    if (kind[i] == SurfaceKind::physical) {
      ++phys;
      EXPECT_GT(s.x(1, i), 0.4) << "a physical surface particle must be in the top rows";
    }
    if (kind[i] == SurfaceKind::void_rim) {
      ++voids;
      EXPECT_NEAR(s.x(0, i), 0.5125, 0.1);
      EXPECT_NEAR(s.x(1, i), 0.2625, 0.1);
    }
  }
  EXPECT_GE(phys, 40);  // the whole top row
  EXPECT_GE(voids, 4);  // the particles around the hole

  Points delta = Points::Zero(2, s.x.cols());
  for (int i = 0; i < s.x.cols(); ++i) delta.col(i) = Vec2(0.1 * std::cos(5.0 * i), 0.1 * std::sin(5.0 * i));
  const Points raw = delta;
  apply_surface_rules(in, p, kind, delta);
  for (int i = 0; i < s.x.cols(); ++i) {
    if (kind[i] == SurfaceKind::physical) {
      const Vec2 n = s.g.free_surface_vector(i).normalized();
      EXPECT_NEAR(delta.col(i).dot(n), 0.0, 1e-15);
    } else if (kind[i] == SurfaceKind::void_rim) {
      EXPECT_EQ((delta.col(i) - raw.col(i)).norm(), 0.0) << "void particles keep the full correction";
    }
  }
  // Particles within 2 dx of a physical surface particle never move outward along the normal of the
  // nearest one.
  int near = 0;
  for (int i = 0; i < s.x.cols(); ++i) {
    if (kind[i] != SurfaceKind::interior) continue;
    double best = INFINITY;
    int js = -1;
    for (int k = s.g.neighbours().start[i]; k < s.g.neighbours().start[i + 1]; ++k) {
      const int j = s.g.neighbours().j[k];
      if (kind[j] == SurfaceKind::physical && s.g.neighbours().xij[k].norm() < std::min(best, 2.0 * s.dx)) {
        best = s.g.neighbours().xij[k].norm();
        js = j;
      }
    }
    if (js < 0) continue;
    ++near;
    EXPECT_LE(delta.col(i).dot(s.g.free_surface_vector(js).normalized()), 1e-15);
  }
  EXPECT_GE(near, 40);
}

TEST(Registry, CorrectionWithoutItsWallTermIsRejectedInADomainWithWalls) {
  Scene s = box_lattice(16, 1);
  const Config cfg = Config::from_string("[correction]\ntype = \"oger\"\nwall_term = false\n", "test", {});
  EXPECT_THROW(make_correction(cfg, s.domain), ConfigError);
  EXPECT_NO_THROW(make_correction(cfg, Domain{}));
}

// A distributed run classifies on its local set (owned + halo) with the serial run's grid cells
// (SurfaceGrid: the corners of all particles). Open tanks with a 3 x 3 hole,
// disturbed by up to 0.35 dx (8 patterns), cut at 8 positions: the particles right of the cut as
// the local set, those right of cut + W (W = 3 x 2R + skin = 0.26, the solver's halo width) as its
// owned ones. Their kinds must equal the classification of the whole tank. Without the corner
// (each set's grid from its own corner) the cells are shifted and `shifted` counts the owned
// particles classified otherwise (measured 6 of 5879: the alignment matters). 0.4 s.
TEST(FreeSurface, AWindowOfTheSerialGridClassifiesTheOwnedParticlesAsTheWholeGrid) {
  constexpr int kPatterns = 4, kCuts = 3;
  int owned = 0, rims = 0, shifted = 0;
  for (int pattern = 0; pattern < kPatterns; ++pattern) {
    Scene all = open_tank_lattice(40, 20, 0.025, [](int a, int b) { return a >= 19 && a <= 21 && b >= 9 && b <= 11; });
    for (int i = 0; i < all.x.cols(); ++i)
      all.x.col(i) += 0.35 * all.dx * Vec2(std::sin(7.0 * i + pattern), std::cos(3.0 * i + 2.0 * pattern));
    all.build();
    std::vector<SurfaceKind> serial;
    const SurfaceParams p;
    classify_surface(all.input(), p, serial);
    const Vec2 corner = all.x.rowwise().minCoeff();
    for (int c = 0; c < kCuts; ++c) {
      const double cut = 0.05 + 0.2 * c / kCuts, W = 3.25 * 2.0 * (2.0 * all.h);
      Scene local = all;
      std::vector<int> from;
      for (int i = 0; i < all.x.cols(); ++i)
        if (all.x(0, i) > cut) from.push_back(i);
      local.x.resize(2, static_cast<int>(from.size()));
      for (std::size_t k = 0; k < from.size(); ++k) local.x.col(static_cast<int>(k)) = all.x.col(from[k]);
      local.build();
      CorrectionContext in = local.input();
      std::vector<SurfaceKind> own_grid, windowed;
      classify_surface(in, p, own_grid);
      SurfaceGrid grid;  // only the corners: no particle is checked for being decided
      grid.corner = corner;
      grid.upper = all.x.rowwise().maxCoeff();
      in.surface_grid = &grid;
      classify_surface(in, p, windowed);
      for (std::size_t k = 0; k < from.size(); ++k) {
        if (all.x(0, from[k]) <= cut + W) continue;
        ++owned;
        EXPECT_EQ(windowed[k], serial[from[k]]) << "pattern " << pattern << ", cut " << cut << ", particle " << from[k];
        rims += windowed[k] == SurfaceKind::void_rim;
        shifted += own_grid[k] != serial[from[k]];
      }
    }
  }
  EXPECT_GT(owned, 5000);                      // measured 5879
  EXPECT_GE(rims, 4 * kPatterns * kCuts);      // the hole's rim in every scene (measured 81)
  EXPECT_GT(shifted, 0) << "the grid alignment no longer matters here: the test does not discriminate";  // 6
}

// A void at the edge of a local set (docs/parallel.md, "The free-surface grid"): the open tank's
// 3 x 3 hole (x 0.475 .. 0.55) cut by the local set's edge x = 0.5, so that on the local set the hole
// is open to the left. The subdomain is x >= 0.6; its relevant particles lie within 0.05 of it, so
// the hole's right rim (x = 0.5625) is relevant; the local set holds every particle within 0.1 of
// it. Locally the rim is physical (serially a void): its probe is counted undecided, and classified
// again with every particle's position (SurfaceGrid::all) every relevant particle's kind is the
// whole tank's. The relevant particles of the top surface are decided locally (their probes reach
// the serial grid's border within the certain cells).
TEST(FreeSurface, AVoidAtTheEdgeOfALocalSetIsUndecidedAndResolvedWithAllPositions) {
  Scene all = open_tank_lattice(40, 20, 0.025, [](int a, int b) { return a >= 19 && a <= 21 && b >= 9 && b <= 11; });
  for (int i = 0; i < all.x.cols(); ++i) all.x.col(i) += 0.1 * all.dx * Vec2(std::sin(7.0 * i), std::cos(3.0 * i));
  all.build();
  std::vector<SurfaceKind> serial;
  const SurfaceParams p;
  classify_surface(all.input(), p, serial);

  Scene local = all;
  std::vector<int> from;
  for (int i = 0; i < all.x.cols(); ++i)
    if (all.x(0, i) > 0.5) from.push_back(i);
  local.x.resize(2, static_cast<int>(from.size()));
  for (std::size_t k = 0; k < from.size(); ++k) local.x.col(static_cast<int>(k)) = all.x.col(from[k]);
  local.build();
  SurfaceGrid grid;
  grid.corner = all.x.rowwise().minCoeff();
  grid.upper = all.x.rowwise().maxCoeff();
  grid.box_lo = Vec2(0.6, -INFINITY);
  grid.box_hi = Vec2(INFINITY, INFINITY);
  grid.relevant = 0.05;
  grid.complete = 0.1;
  CorrectionContext in = local.input();
  in.surface_grid = &grid;
  std::vector<SurfaceKind> windowed, resolved;
  classify_surface(in, p, windowed);
  const int undecided = grid.undecided;
  grid.all = &all.x;
  classify_surface(in, p, resolved);
  int relevant_rims = 0, wrong_locally = 0, top = 0;
  for (std::size_t k = 0; k < from.size(); ++k) {
    const Vec2 x = all.x.col(from[k]);
    if (x.x() <= 0.6 - grid.relevant) continue;
    EXPECT_EQ(resolved[k], serial[from[k]]) << "particle " << from[k] << " at " << x.transpose();
    relevant_rims += serial[from[k]] == SurfaceKind::void_rim;
    wrong_locally += windowed[k] != serial[from[k]];
    top += serial[from[k]] == SurfaceKind::physical;
  }
  // Measured: 3 relevant rim particles, all 3 wrong locally, 3 undecided; 18 on the top surface.
  EXPECT_GE(relevant_rims, 1);              // the hole's right rim
  EXPECT_GE(wrong_locally, 1);              // what the local set alone gets wrong
  EXPECT_GE(undecided, wrong_locally);      // every one of them is undecided
  EXPECT_LE(undecided, relevant_rims + 2);  // and few others (the top surface is decided)
  EXPECT_GE(top, 15);
}
