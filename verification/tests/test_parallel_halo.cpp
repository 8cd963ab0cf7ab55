// Unit tests of the halo of solver/parallel (serial logic): the send lists of every (virtual) rank
// against the brute-force ghost set, the periodic shifts of corner and seam particles, a channel
// (one periodic direction), and the one-rank halo (only periodic self-images) with its exchange.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "parallel_helpers.hpp"
#include "solver/parallel/migration.hpp"

using namespace fvpm;
using namespace fvpm::parallel;
using fvpm::test::GhostKey;
using fvpm::test::lattice;
using fvpm::test::unit_square;

namespace {

// Every virtual rank's send lists (from the particles it owns), as the ghost set they produce.
std::multiset<GhostKey> ghosts_from_send_lists(const Decomposition& dec, const Points& x, const Domain& d, double w) {
  std::multiset<GhostKey> out;
  for (int me = 0; me < dec.ranks(); ++me) {
    std::vector<int> owned;
    for (int i = 0; i < x.cols(); ++i)
      if (dec.owner(x.col(i)) == me) owned.push_back(i);
    Points xo(2, static_cast<int>(owned.size()));
    for (std::size_t k = 0; k < owned.size(); ++k) xo.col(static_cast<int>(k)) = x.col(owned[k]);
    for (const SendList& s : build_send_lists(dec, xo, d, w, me)) {
      EXPECT_NE(s.size(), 0);
      for (int e = 0; e < s.size(); ++e) out.insert({s.rank, owned[s.index[e]], s.image[e][0], s.image[e][1]});
    }
  }
  return out;
}

}  // namespace

// All 2500 particles of a jittered 50^2 lattice cut into 1, 2, 3 and 5 subdomains, on a periodic
// square, a channel and a walled box: the send lists give exactly the brute-force ghosts (each
// (rank, id, image) once; the multiset also catches duplicates).
TEST(HaloSendLists, MatchBruteForce) {
  const Points x = lattice(50, 0.3);
  SerialCommunicator comm;
  for (const Domain& d : {unit_square(true, true), unit_square(true, false), unit_square(false, false)})
    for (int R : {1, 2, 3, 5})
      for (double w : {0.04, 0.12}) {
        const Decomposition dec = bisect(x, {}, d, R, comm);
        const auto expected = fvpm::test::brute_force_ghosts(dec, x, d, w);
        const auto got = ghosts_from_send_lists(dec, x, d, w);
        EXPECT_EQ(got, expected) << "R=" << R << " w=" << w << " periodic=" << d.periodic[0] << d.periodic[1];
        if (R > 1 || d.periodic[0]) {
          EXPECT_FALSE(expected.empty());
        }
        for (const GhostKey& g : expected) EXPECT_EQ(got.count(g), 1u);
      }
}

// Subdomains thinner than the halo (12 ranks on the unit square, ~0.25 x 0.33, w = 0.4; the
// walled box's edge subdomains reach to infinity): the send lists still give exactly the
// brute-force ghosts, among them ghosts from subdomains that do not touch the receiver's (two or
// more hops away), so check_ranks need not refuse thin subdomains.
TEST(HaloSendLists, ThinSubdomainsReachBeyondTheirNeighbours) {
  const Points x = lattice(50, 0.3);
  SerialCommunicator comm;
  for (const Domain& d : {unit_square(true, true), unit_square(false, false)}) {
    const double w = 0.4;
    const Decomposition dec = bisect(x, {}, d, 12, comm);
    const auto expected = fvpm::test::brute_force_ghosts(dec, x, d, w);
    EXPECT_EQ(ghosts_from_send_lists(dec, x, d, w), expected) << "periodic=" << d.periodic[0];
    int far = 0;  // ghosts whose owner's subdomain does not touch the receiver's (unshifted images)
    for (const auto& [rank, id, kx, ky] : expected)
      if (kx == 0 && ky == 0) {
        const Box& a = dec.box(rank);
        const Box& b = dec.box(dec.owner(x.col(static_cast<int>(id))));
        bool apart = false;
        for (int c = 0; c < 2; ++c) apart = apart || a.lo[c] > b.hi[c] || b.lo[c] > a.hi[c];
        far += apart ? 1 : 0;
      }
    EXPECT_GT(far, 0) << "periodic=" << d.periodic[0];
  }
}

// One rank, periodic unit square, w = 0.05: a corner particle has exactly its three images as
// ghosts, shifted by whole periods; an edge particle one; a central particle none.
TEST(HaloSendLists, PeriodicShiftsOfCornerEdgeAndCentre) {
  Points x(2, 3);
  x << 0.01, 0.5, 0.5, 0.02, 0.98, 0.5;
  const Domain d = unit_square(true, true);
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, {}, d, 1, comm);
  const std::vector<SendList> lists = build_send_lists(dec, x, d, 0.05, 0);
  ASSERT_EQ(lists.size(), 1u);
  std::set<std::tuple<int, int, int>> got;
  for (int e = 0; e < lists[0].size(); ++e) got.insert({lists[0].index[e], lists[0].image[e][0], lists[0].image[e][1]});
  const std::set<std::tuple<int, int, int>> expected{{0, 1, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, -1}};
  EXPECT_EQ(got, expected);
  EXPECT_EQ(image_shift({1, 1}, d), Vec2(1.0, 1.0));
  EXPECT_EQ(image_shift({0, -1}, d), Vec2(0.0, -1.0));
}

// The one-rank halo through the SerialCommunicator: ghosts carry ids and shifts, the position
// exchange gives owner + shift bit for bit, and a scalar exchange the owner's value; the send list
// is reused after the particles have moved (no rebuild) and gives the new positions.
TEST(Halo, OneRankPeriodicImagesAndExchange) {
  const int n = 20;
  Points x = lattice(n, 0.3);
  std::vector<std::int64_t> ids(n * n);
  for (int i = 0; i < n * n; ++i) ids[i] = i;
  const Domain d = unit_square(true, true);
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, {}, d, 1, comm);
  Halo halo;
  const double w = 0.12;
  halo.build(dec, x, ids, d, w, comm);
  EXPECT_EQ(halo.sent_to_others(), 0);
  const auto expected = fvpm::test::brute_force_ghosts(dec, x, d, w);
  ASSERT_EQ(static_cast<std::size_t>(halo.ghosts()), expected.size());
  std::multiset<GhostKey> got;
  for (int g = 0; g < halo.ghosts(); ++g) {
    got.insert({0, halo.ghost_ids()[g], halo.ghost_images()[g][0], halo.ghost_images()[g][1]});
    EXPECT_EQ(halo.ghost_ranks()[g], 0);
    EXPECT_EQ(Vec2(halo.ghost_shifts().col(g)), image_shift(halo.ghost_images()[g], d));
  }
  EXPECT_EQ(got, expected);

  for (int step = 0; step < 2; ++step) {
    Points xg;
    halo.exchange_positions(x, xg, comm);
    Scalars v(n * n), vg;
    for (int i = 0; i < n * n; ++i) v[i] = 3.0 * i + step;
    halo.exchange(v, vg, comm);
    for (int g = 0; g < halo.ghosts(); ++g) {
      const auto j = halo.ghost_ids()[g];
      EXPECT_EQ(Vec2(xg.col(g)), Vec2(x.col(j) + halo.ghost_shifts().col(g)));
      EXPECT_EQ(vg[g], v[j]);
    }
    x.array() += 1e-3;  // a small motion, the send list kept
  }
  Scalars wrong(3), out;
  EXPECT_THROW(halo.exchange(wrong, out, comm), std::invalid_argument);
}
