// The domain-decomposition layer on real MPI ranks (ctest label mpi: mpirun -np 2 and -np 3): a
// jittered 50^2 lattice on the periodic unit square (and a channel, a walled box), every particle
// a function of its id, so that each rank can compute the brute-force answer for the whole set.
//  - the distributed bisection equals the one-process bisection of all particles, bit for bit;
//  - after the migration every id is owned exactly once, inside its owner's box, with its fields;
//  - after random displacements and a second migration (and a rebalance) the same holds;
//  - the ghosts of every rank are exactly the brute-force ones (id, image, shift), each once, and
//    exchanges reproduce the owners' values (positions shifted), also after a move without rebuild.
// Each rank runs every test; failures are non-fatal (EXPECT) so that no rank leaves a collective
// early; the exit status is the same on all ranks (any failure fails all).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <bit>
#include <numeric>
#include <set>
#include <vector>

#include "parallel_helpers.hpp"
#include "solver/parallel/domain_decomposition.hpp"
#include "solver/parallel/load_balance.hpp"
#include "solver/parallel/migration.hpp"
#include "solver/parallel/mpi_communicator.hpp"

using namespace fvpm;
using namespace fvpm::parallel;
using fvpm::test::GhostKey;

namespace {

constexpr int kN = 50;
constexpr int kParticles = kN * kN;
constexpr double kJitter = 0.3;

MpiCommunicator& world() {
  static MpiCommunicator comm;
  return comm;
}

Points all_positions() {
  Points x(2, kParticles);
  for (int id = 0; id < kParticles; ++id) x.col(id) = fvpm::test::lattice_point(id, kN, kJitter);
  return x;
}

// This rank's share before any decomposition: ids rank, rank + R, ... (spread over the whole box).
void strided_share(const Points& x_all, ParticleState& s, std::vector<std::int64_t>& ids) {
  ids.clear();
  for (int id = world().rank(); id < kParticles; id += world().size()) ids.push_back(id);
  Points x(2, static_cast<int>(ids.size()));
  for (std::size_t k = 0; k < ids.size(); ++k) x.col(static_cast<int>(k)) = x_all.col(static_cast<int>(ids[k]));
  s = fvpm::test::state_of(ids, x);
}

// Every rank's owned ids, gathered.
std::vector<std::int64_t> gathered_ids(const std::vector<std::int64_t>& ids) {
  std::vector<double> v;
  for (auto id : ids) v.push_back(std::bit_cast<double>(id));
  std::vector<std::int64_t> out;
  for (double d : world().gather_all(v)) out.push_back(std::bit_cast<std::int64_t>(d));
  return out;
}

// Ownership: every id exactly once over the ranks, each inside this rank's box, fields carried;
// x_all: the current position of every id.
void expect_owned_exactly_once(const Decomposition& dec, const ParticleState& s, const std::vector<std::int64_t>& ids,
                               const Points& x_all) {
  std::vector<std::int64_t> all = gathered_ids(ids);
  std::sort(all.begin(), all.end());
  std::vector<std::int64_t> expected(kParticles);
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(all, expected) << "rank " << world().rank();
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
  for (int k = 0; k < s.size(); ++k) {
    const auto id = ids[k];
    EXPECT_TRUE(dec.box(world().rank()).contains(s.x.col(k))) << "id " << id;
    EXPECT_EQ(Vec2(s.x.col(k)), Vec2(x_all.col(static_cast<int>(id))));
    EXPECT_EQ(s.mass[k], fvpm::test::mass_of(id));
    EXPECT_EQ(Vec2(s.momentum.col(k)), fvpm::test::momentum_of(id));
    EXPECT_EQ(s.volume[k], fvpm::test::volume_of(id));
  }
}

// This rank's ghosts against the brute force over all particles, and exchanges of positions and
// of a scalar and a vector field against the owners' values.
void expect_halo_exact(const Decomposition& dec, Halo& halo, const ParticleState& s, const std::vector<std::int64_t>& ids,
                       const Points& x_all, const Domain& d, double w) {
  const int me = world().rank();
  std::multiset<GhostKey> expected;
  for (const GhostKey& g : fvpm::test::brute_force_ghosts(dec, x_all, d, w))
    if (std::get<0>(g) == me) expected.insert(g);
  std::multiset<GhostKey> got;
  for (int g = 0; g < halo.ghosts(); ++g) {
    const auto id = halo.ghost_ids()[g];
    got.insert({me, id, halo.ghost_images()[g][0], halo.ghost_images()[g][1]});
    EXPECT_EQ(halo.ghost_ranks()[g], dec.owner(x_all.col(static_cast<int>(id))));
    EXPECT_EQ(Vec2(halo.ghost_shifts().col(g)), image_shift(halo.ghost_images()[g], d));
  }
  EXPECT_EQ(got, expected) << "rank " << me << ": " << got.size() << " ghosts, " << expected.size() << " expected";
  EXPECT_FALSE(expected.empty());

  Points xg, pg;
  Scalars mg;
  halo.exchange_positions(s.x, xg, world());
  halo.exchange(s.mass, mg, world());
  halo.exchange(s.momentum, pg, world());
  for (int g = 0; g < halo.ghosts(); ++g) {
    const auto id = halo.ghost_ids()[g];
    EXPECT_EQ(Vec2(xg.col(g)), Vec2(x_all.col(static_cast<int>(id)) + halo.ghost_shifts().col(g)));
    EXPECT_EQ(mg[g], fvpm::test::mass_of(id));
    EXPECT_EQ(Vec2(pg.col(g)), fvpm::test::momentum_of(id));
  }
  (void)ids;
}

Points displaced(const Points& x, const Domain& d, double amplitude, unsigned salt) {
  Points y = x;
  for (int id = 0; id < y.cols(); ++id) y.col(id) = d.wrap(Vec2(x.col(id) + fvpm::test::displacement(id, amplitude, salt)));
  return y;
}

void move_to(ParticleState& s, const std::vector<std::int64_t>& ids, const Points& x_all) {
  for (int k = 0; k < s.size(); ++k) s.x.col(k) = x_all.col(static_cast<int>(ids[k]));
}

}  // namespace

TEST(MpiDecomposition, DistributedBisectionEqualsSerial) {
  const Points x_all = all_positions();
  const Domain d = fvpm::test::unit_square(true, true);
  ParticleState s;
  std::vector<std::int64_t> ids;
  strided_share(x_all, s, ids);
  SerialCommunicator serial;
  const Decomposition serial_dec = bisect(x_all, {}, d, world().size(), serial);
  const Decomposition dec = bisect(s.x, {}, d, world().size(), world());
  EXPECT_TRUE(dec == serial_dec);
  // Weighted: equal up to the rounding of the weight sums; here all weights are multiples of 1/4
  // (exact sums), so bit for bit as well.
  std::vector<double> w_all(kParticles), w;
  for (int id = 0; id < kParticles; ++id) w_all[id] = 1.0 + 0.25 * (id % 4);
  for (auto id : ids) w.push_back(w_all[id]);
  EXPECT_TRUE(bisect(s.x, w, d, world().size(), world()) == bisect(x_all, w_all, d, world().size(), serial));
}

TEST(MpiDecomposition, MigrationOwnsEveryParticleOnceAndKeepsIt) {
  Points x_all = all_positions();
  const Domain d = fvpm::test::unit_square(true, true);
  ParticleState s;
  std::vector<std::int64_t> ids;
  strided_share(x_all, s, ids);
  const Decomposition dec = bisect(s.x, {}, d, world().size(), world());
  const MigrationStats st = migrate(dec, s, ids, world());
  EXPECT_GT(st.sent, 0);
  expect_owned_exactly_once(dec, s, ids, x_all);
  // Random displacements of up to 0.05 (2.5 dx) in each direction, across the periodic seams too.
  for (unsigned salt : {1u, 2u}) {
    x_all = displaced(x_all, d, 0.05, salt);
    move_to(s, ids, x_all);
    const MigrationStats st2 = migrate(dec, s, ids, world());
    std::vector<double> moved{static_cast<double>(st2.sent), static_cast<double>(st2.received)};
    world().sum(moved);
    EXPECT_EQ(moved[0], moved[1]);  // every particle sent is received once
    EXPECT_GT(moved[0], 0.0);
    expect_owned_exactly_once(dec, s, ids, x_all);
  }
}

TEST(MpiDecomposition, GhostsMatchBruteForceAndExchangeOwnersValues) {
  for (const Domain& d : {fvpm::test::unit_square(true, true), fvpm::test::unit_square(true, false),
                          fvpm::test::unit_square(false, false)}) {
    Points x_all = all_positions();
    ParticleState s;
    std::vector<std::int64_t> ids;
    strided_share(x_all, s, ids);
    const Decomposition dec = bisect(s.x, {}, d, world().size(), world());
    migrate(dec, s, ids, world());
    const double w = 0.1;  // 5 dx: about the wide halo 3 * 2R of a smoothing length of 0.8 dx
    Halo halo;
    halo.build(dec, s.x, ids, d, w, world());
    expect_halo_exact(dec, halo, s, ids, x_all, d, w);
    // A small move without a rebuild: the same send list, the new values.
    const Points x_moved = displaced(x_all, d, 0.002, 7);
    move_to(s, ids, x_moved);
    Points xg;
    halo.exchange_positions(s.x, xg, world());
    for (int g = 0; g < halo.ghosts(); ++g)
      EXPECT_EQ(Vec2(xg.col(g)), Vec2(x_moved.col(static_cast<int>(halo.ghost_ids()[g])) + halo.ghost_shifts().col(g)));
  }
}

// The run-driver facade: replicated start, then rebuilds after motion; with a threshold of 0 any
// imbalance rebalances, and the new decomposition is the serial bisection of the moved particles.
TEST(MpiDecomposition, RebuildMigratesRebalancesAndRebuildsTheHalo) {
  Points x_all = all_positions();
  const Domain d = fvpm::test::unit_square(true, true);
  std::vector<std::int64_t> ids(kParticles);
  std::iota(ids.begin(), ids.end(), 0);
  ParticleState s = fvpm::test::state_of(ids, x_all);
  const double w = 0.08;
  DomainDecomposition dd(world(), d, w, RebalanceRule{0.0});
  dd.partition_replicated(s, ids);
  SerialCommunicator serial;
  EXPECT_TRUE(dd.decomposition() == bisect(x_all, {}, d, world().size(), serial));
  expect_owned_exactly_once(dd.decomposition(), s, ids, x_all);
  expect_halo_exact(dd.decomposition(), dd.halo(), s, ids, x_all, d, w);

  // Push everything towards (0.2, 0.2) (a compression): the loads become unequal whatever the cuts.
  for (int id = 0; id < kParticles; ++id) x_all.col(id) = Vec2::Constant(0.2) + 0.6 * (x_all.col(id) - Vec2::Constant(0.2));
  x_all = displaced(x_all, d, 0.01, 3);
  move_to(s, ids, x_all);
  std::vector<double> loads(static_cast<std::size_t>(world().size()), 0.0);
  const Decomposition old = dd.decomposition();
  for (int id = 0; id < kParticles; ++id) loads[old.owner(x_all.col(id))] += 1.0;
  const RebuildReport rep = dd.rebuild(s, ids);
  EXPECT_DOUBLE_EQ(rep.imbalance, load_balance(loads).imbalance);
  EXPECT_GT(rep.imbalance, 0.05);
  EXPECT_TRUE(rep.rebalanced);
  EXPECT_TRUE(dd.decomposition() == bisect(x_all, {}, d, world().size(), serial));
  EXPECT_EQ(rep.ghosts, dd.halo().ghosts());
  expect_owned_exactly_once(dd.decomposition(), s, ids, x_all);
  expect_halo_exact(dd.decomposition(), dd.halo(), s, ids, x_all, d, w);
  const LoadBalance after = measure_load(s.size(), world());
  EXPECT_LT(after.imbalance, 0.01);  // a few particles of 833-1250 per rank
}

int main(int argc, char** argv) {
  MpiSession session(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  int failed = RUN_ALL_TESTS() != 0 ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return failed;
}
