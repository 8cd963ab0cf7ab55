// Unit tests of solver/parallel (serial logic): recursive coordinate bisection for any rank count,
// weights, tied coordinates and walls (non-periodic) domains; the imbalance measure and the
// rebalance rule; the refusal of rank counts the particles cannot carry.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "parallel_helpers.hpp"
#include "solver/parallel/load_balance.hpp"
#include "solver/parallel/rank_limits.hpp"

using namespace fvpm;
using namespace fvpm::parallel;
using fvpm::test::lattice;
using fvpm::test::unit_square;

namespace {

std::vector<int> counts(const Decomposition& dec, const Points& x) {
  std::vector<int> c(static_cast<std::size_t>(dec.ranks()), 0);
  for (int i = 0; i < x.cols(); ++i) ++c[dec.owner(x.col(i))];
  return c;
}

int depth(int ranks) { return static_cast<int>(std::ceil(std::log2(static_cast<double>(ranks)))); }

}  // namespace

// Distinct coordinates: each cut is within half a particle of its target, so a leaf's count is
// within one particle per level of N/R (the target's own rounding included).
TEST(Bisection, BalancesCountsForAnyRankCount) {
  const Points x = lattice(50, 0.3);
  const Domain d = unit_square(true, true);
  SerialCommunicator comm;
  for (int R : {1, 2, 3, 4, 5, 7, 8, 12}) {
    const Decomposition dec = bisect(x, {}, d, R, comm);
    ASSERT_EQ(dec.ranks(), R);
    const std::vector<int> c = counts(dec, x);
    EXPECT_EQ(std::accumulate(c.begin(), c.end(), 0), 2500);
    for (int r = 0; r < R; ++r) EXPECT_LE(std::abs(c[r] - 2500.0 / R), std::max(depth(R), 1)) << "R=" << R << " r=" << r;
  }
}

// The boxes tile the periodic box: each particle lies in its owner's box and in no other, and the
// areas add up to the box's (up to the rounding of the cut coordinates, ~1e-16 each).
TEST(Bisection, BoxesTileThePeriodicBox) {
  const Points x = lattice(50, 0.3);
  const Domain d = unit_square(true, true);
  SerialCommunicator comm;
  for (int R : {2, 3, 6}) {
    const Decomposition dec = bisect(x, {}, d, R, comm);
    double area = 0.0;
    for (int r = 0; r < R; ++r) area += (dec.box(r).hi - dec.box(r).lo).prod();
    EXPECT_NEAR(area, 1.0, 1e-14);
    for (int i = 0; i < x.cols(); ++i) {
      int inside = 0;
      for (int r = 0; r < R; ++r) inside += dec.box(r).contains(x.col(i));
      EXPECT_EQ(inside, 1);
      EXPECT_TRUE(dec.box(dec.owner(x.col(i))).contains(x.col(i)));
    }
  }
}

// A rank count of 3 is cut 1 : 2 first, then the 2 in half: about 833 particles each.
TEST(Bisection, UnevenSplitOfThreeRanks) {
  const Points x = lattice(50, 0.3);
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, {}, unit_square(true, true), 3, comm);
  ASSERT_GE(dec.nodes().size(), 5u);
  EXPECT_EQ(dec.nodes()[0].ranks, 3);
  EXPECT_EQ(dec.nodes()[dec.nodes()[0].below].ranks, 1);
  EXPECT_EQ(dec.nodes()[dec.nodes()[0].above].ranks, 2);
  EXPECT_NEAR(dec.nodes()[0].cut, 1.0 / 3.0, 0.02);  // one lattice spacing
  for (int c : counts(dec, x)) EXPECT_NEAR(c, 2500.0 / 3.0, 2.0);
}

// Weights on a 2 x 1 periodic box (so the first cut is across x): the left half weighs 3 per
// particle, so 2 ranks split at half the weight, 5000 = 3 * 2500 * c / 1: at x = c ~ 2/3.
TEST(Bisection, BalancesWeights) {
  Points x = lattice(50, 0.3);
  x.row(0) *= 2.0;
  Domain d = unit_square(true, true);
  d.hi = Vec2(2.0, 1.0);
  std::vector<double> w(2500);
  for (int i = 0; i < 2500; ++i) w[i] = x(0, i) < 1.0 ? 3.0 : 1.0;
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, w, d, 2, comm);
  double lw[2] = {0.0, 0.0};
  for (int i = 0; i < 2500; ++i) lw[dec.owner(x.col(i))] += w[i];
  EXPECT_EQ(dec.nodes()[0].axis, 0);
  EXPECT_LE(std::abs(lw[0] - lw[1]), 2 * 3.0);  // within one heaviest particle of each side's target
  EXPECT_NEAR(dec.nodes()[0].cut, 2.0 / 3.0, 0.04);  // one lattice spacing
}

// An unperturbed lattice: ties along whole columns; the cuts fall between columns, exactly balanced
// when the column count divides.
TEST(Bisection, TiedCoordinatesCutBetweenColumns) {
  const Points x = lattice(40, 0.0);
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, {}, unit_square(true, true), 4, comm);
  for (int c : counts(dec, x)) EXPECT_EQ(c, 400);
}

// Without periodicity the outer subdomains extend to infinity: a particle that leaves the fluid's
// bounding box still has an owner (the nearest edge subdomain).
TEST(Bisection, WallsDomainHasUnboundedOuterBoxes) {
  const Points x = lattice(30, 0.3);
  const Domain d = unit_square(false, false);
  SerialCommunicator comm;
  const Decomposition dec = bisect(x, {}, d, 3, comm);
  for (int c : counts(dec, x)) EXPECT_NEAR(c, 300.0, 2.0);
  int unbounded = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 2; ++c) unbounded += std::isinf(dec.box(r).lo[c]) + std::isinf(dec.box(r).hi[c]);
  EXPECT_EQ(unbounded, 3 * 4 - 5);  // finite: the first cut bounds all three boxes, the second two
  const Vec2 far(-5.0, 7.0);
  EXPECT_TRUE(dec.box(dec.owner(far)).contains(far));
}

TEST(Bisection, RejectsBadArguments) {
  const Points x = lattice(5, 0.3);
  SerialCommunicator comm;
  EXPECT_THROW(bisect(x, {}, unit_square(true, true), 0, comm), std::invalid_argument);
  std::vector<double> w(3, 1.0);
  EXPECT_THROW(bisect(x, w, unit_square(true, true), 2, comm), std::invalid_argument);
}

TEST(LoadBalance, ImbalanceAndRule) {
  const LoadBalance lb = load_balance({100.0, 100.0, 200.0});
  EXPECT_DOUBLE_EQ(lb.mean, 400.0 / 3.0);
  EXPECT_DOUBLE_EQ(lb.max, 200.0);
  EXPECT_DOUBLE_EQ(lb.imbalance, 0.5);
  EXPECT_DOUBLE_EQ(load_balance({5.0, 5.0}).imbalance, 0.0);
  EXPECT_DOUBLE_EQ(load_balance({0.0, 0.0}).imbalance, 0.0);
  EXPECT_TRUE(RebalanceRule{0.1}.due(lb));
  EXPECT_FALSE(RebalanceRule{0.6}.due(lb));
  EXPECT_FALSE(RebalanceRule{0.1}.due(load_balance({105.0, 95.0})));  // 5 % < 10 %
  SerialCommunicator comm;
  EXPECT_DOUBLE_EQ(measure_load(42.0, comm).imbalance, 0.0);
  EXPECT_THROW(load_balance({}), std::invalid_argument);
}

// 50^2 on the periodic unit square with a halo of 0.1: subdomains thinner than the halo are
// accepted (200 ranks: ~0.07 x 0.07; the halo reaches beyond the adjacent subdomains, which
// HaloSendLists.ThinSubdomainsReachBeyondTheirNeighbours checks), and so is a walled box whose
// column is split into slabs thinner than the halo (the 3-rank dam break at H/dx = 10).
TEST(RankLimits, AcceptsSubdomainsThinnerThanTheHalo) {
  const Points x = lattice(50, 0.3);
  for (int R : {1, 2, 3, 200}) {
    const RankCheck c = check_ranks(x, unit_square(true, true), 0.1, R);
    EXPECT_TRUE(c.ok) << c.reason;
    EXPECT_EQ(c.largest, R);
  }
  EXPECT_TRUE(check_ranks(x, unit_square(false, false), 0.5, 3).ok);
}

TEST(RankLimits, RefusesMoreRanksThanParticles) {
  Points x(2, 4);
  x << 0.1, 0.6, 0.1, 0.6, 0.1, 0.1, 0.6, 0.6;
  const Domain d = unit_square(false, false);
  const RankCheck c = check_ranks(x, d, 0.01, 6);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.reason.find("holds no particle"), std::string::npos) << c.reason;
  EXPECT_NE(c.reason.find("6 ranks for 4 particles: subdomain"), std::string::npos) << c.reason;
  EXPECT_NE(c.reason.find("; 4 ranks fit"), std::string::npos) << c.reason;
  EXPECT_EQ(c.largest, 4);
  EXPECT_TRUE(check_ranks(x, d, 0.01, 4).ok);
}

TEST(RankLimits, RefusesAHaloWiderThanThePeriod) {
  const Points x = lattice(10, 0.3);
  const RankCheck c = check_ranks(x, unit_square(true, false), 1.5, 1);
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.largest, 0);
  EXPECT_NE(c.reason.find("periodic length"), std::string::npos) << c.reason;
  EXPECT_FALSE(check_ranks(x, unit_square(true, true), 0.1, 0).ok);
}
