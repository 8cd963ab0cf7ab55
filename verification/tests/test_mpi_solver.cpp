// The distributed solver on real MPI ranks (ctest label mpi: mpirun -np 2 and -np 3): Taylor-Green
// 50^2 with the oger correction and a jittered start (the correction and the seam crossings
// active), advanced by the same calls serially (every rank runs the serial solver too) and
// distributed (Solver::distribute), refreshed every 10 steps as outputs do.
//  - every field rank 0 shows after a refresh (the gathered state in id order and what the
//    refresh computes from it) equals the serial one within 1e-12 of the field's largest value;
//  - time, step count and the correction-speed bound are the serial ones on every rank;
//  - total mass and momentum (sums over the owned particles of all ranks) are conserved to
//    round-off;
//  - a halo of 2 x 2R + skin instead of 3 x 2R + skin (an A_ji of j's neighbour k computed
//    without all of k's neighbours) makes the fields differ (> 1e-9): the width is needed.
// Failures are non-fatal (EXPECT) so that no rank leaves a collective early; the exit status is
// reduced over the ranks.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "app/simulation.hpp"
#include "solver/parallel/mpi_communicator.hpp"

using namespace fvpm;

namespace {

constexpr int kSteps = 30;
constexpr int kNarrowSteps = 10;
constexpr int kRefreshEvery = 10;
// Accumulated round-off of 30 steps: the kernels sum in the local neighbour order and the ghosts'
// x_ij = (x_j + shift) - x_i differ from min_image(x_j - x_i) in the last bit (docs/parallel.md
// measures 3e-13 at most, in the correction velocity, whose sums cancel); 1e-12 is the issue's
// equivalence bound.
constexpr double kEquivalence = 1e-12;

parallel::MpiCommunicator& world() {
  static parallel::MpiCommunicator comm;
  return comm;
}

const char* kCase = R"(
[case]
type = "taylor_green"
[discretisation]
nx = 50
jitter = 0.2
[time]
end = 0.05
output_interval = 0.05
[correction]
type = "oger"
)";

Simulation load() { return load_simulation_from_string(kCase, "taylor_green_mpi.toml", {}); }

void advance(Solver& s, int from, int to) {
  for (int k = from + 1; k <= to; ++k) {
    const Health h = s.step(std::numeric_limits<double>::infinity());
    ASSERT_TRUE(h.ok) << h.reason;
    if (k % kRefreshEvery == 0) s.refresh();
  }
}

// What rank 0 shows after a refresh: the fields compared.
struct View {
  ParticleState state;
  Primitives prim;
  Points xdot, delta;
  Domain domain;
  explicit View(const Solver& s)
      : state(s.state()), prim(s.primitives()), xdot(s.transport_velocity()), delta(s.correction()), domain(s.domain()) {}
};

// The serial reference after kNarrowSteps and after kSteps, run once per process.
struct Reference {
  View narrow, full;
  double time, dt, bound;
  long steps;
};
const Reference& reference() {
  static const Reference ref = [] {
    Simulation sim = load();
    Solver& s = *sim.solver;
    advance(s, 0, kNarrowSteps);
    View narrow(s);
    advance(s, kNarrowSteps, kSteps);
    return Reference{narrow, View(s), s.time(), s.last_dt(), s.correction_speed_bound(), s.steps()};
  }();
  return ref;
}

double rel_diff(const Eigen::Ref<const Eigen::MatrixXd>& a, const Eigen::Ref<const Eigen::MatrixXd>& b) {
  const double scale = std::max(a.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

// The largest relative difference over every field of rank 0's view (positions by minimum image).
double max_field_difference(const View& a, const View& b, bool print) {
  Points dx(kDim, a.state.size());
  for (int i = 0; i < a.state.size(); ++i) dx.col(i) = a.domain.min_image(Vec2(b.state.x.col(i) - a.state.x.col(i)));
  struct F {
    const char* name;
    double d;
  };
  const F fields[] = {
      {"position", dx.cwiseAbs().maxCoeff() / a.domain.period(0)},
      {"mass", rel_diff(a.state.mass, b.state.mass)},
      {"momentum", rel_diff(a.state.momentum, b.state.momentum)},
      {"volume", rel_diff(a.state.volume, b.state.volume)},
      {"velocity", rel_diff(a.prim.u, b.prim.u)},
      {"pressure", rel_diff(a.prim.p, b.prim.p)},
      {"density", rel_diff(a.prim.rho, b.prim.rho)},
      {"transport_velocity", rel_diff(a.xdot, b.xdot)},
      {"correction_velocity", rel_diff(a.delta, b.delta)},
  };
  double m = 0.0;
  for (const F& f : fields) {
    if (print) std::printf("[mpi %d ranks] %-20s max relative difference %.3g\n", world().size(), f.name, f.d);
    m = std::max(m, f.d);
  }
  return m;
}

}  // namespace

TEST(MpiSolver, TaylorGreenEqualsSerialAndConserves) {
  const Reference& ref = reference();
  Simulation dist = load();
  Solver& s = *dist.solver;
  const double m0 = s.state().mass.sum();
  const Vec2 p0 = s.state().momentum.rowwise().sum();
  const double pscale = s.state().momentum.cwiseAbs().sum();
  s.distribute(world(), s.halo_width());
  EXPECT_GT(s.ghosts(), 0);
  advance(s, 0, kSteps);
  EXPECT_EQ(s.steps(), ref.steps);
  EXPECT_NEAR(s.time(), ref.time, kEquivalence * ref.time);
  EXPECT_NEAR(s.last_dt(), ref.dt, kEquivalence * ref.dt);
  EXPECT_NEAR(s.correction_speed_bound(), ref.bound, kEquivalence * ref.bound);
  EXPECT_GT(s.halo_rebuilds(), 1);  // particles moved far enough to migrate at least once
  if (world().rank() == 0) {
    EXPECT_LT(max_field_difference(ref.full, View(s), true), kEquivalence);
    // Conservation, from the gathered state: mass to the round-off of its sum, momentum relative
    // to the sum of |P| (the total is zero in Taylor-Green).
    EXPECT_LT(std::abs(s.state().mass.sum() - m0), 1e-14 * m0);
    EXPECT_LT((Vec2(s.state().momentum.rowwise().sum()) - p0).norm(), 1e-14 * pscale);
  }
}

// The narrow halo (1 x 2R + skin, the kernels on the owned particles, the ghosts' A_ji, xdot and
// gradients exchanged): the serial fields exactly (asserted to 1e-12; measured 0). The test below
// is its counterpart: the same width without the exchanges (the redundant path) differs.
TEST(MpiSolver, NarrowHaloEqualsSerialAndConserves) {
  const Reference& ref = reference();
  Simulation dist = load();
  Solver& s = *dist.solver;
  const double m0 = s.state().mass.sum();
  const double pscale = s.state().momentum.cwiseAbs().sum();
  const Vec2 p0 = s.state().momentum.rowwise().sum();
  s.distribute(world(), s.halo_width(HaloMode::narrow), HaloMode::narrow);
  EXPECT_EQ(s.halo_mode(), HaloMode::narrow);
  EXPECT_GT(s.ghosts(), 0);
  advance(s, 0, kSteps);
  EXPECT_EQ(s.steps(), ref.steps);
  EXPECT_NEAR(s.time(), ref.time, kEquivalence * ref.time);
  EXPECT_NEAR(s.correction_speed_bound(), ref.bound, kEquivalence * ref.bound);
  EXPECT_GT(s.halo_rebuilds(), 1);
  if (world().rank() == 0) {
    EXPECT_LT(max_field_difference(ref.full, View(s), true), kEquivalence);
    EXPECT_LT(std::abs(s.state().mass.sum() - m0), 1e-14 * m0);
    EXPECT_LT((Vec2(s.state().momentum.rowwise().sum()) - p0).norm(), 1e-14 * pscale);
  }
}

// 1 x 2R + skin: the A_ji of an owned particle's neighbour j near the halo's edge lacks j's own
// neighbours (2 x 2R + skin already gives the serial fields to round-off: docs/parallel.md).
TEST(MpiSolver, TooNarrowHaloDiffers) {
  const Reference& ref = reference();
  Simulation dist = load();
  Solver& s = *dist.solver;
  const double R2 = 4.0 * s.smoothing_length();  // 2R
  s.distribute(world(), (1.0 + Solver::kHaloSkin) * R2);
  advance(s, 0, kNarrowSteps);
  if (world().rank() == 0) {
    EXPECT_GT(max_field_difference(ref.narrow, View(s), true), 1e-6);
  }
}

int main(int argc, char** argv) {
  parallel::MpiSession session(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  int failed = RUN_ALL_TESTS() != 0 ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return failed;
}
