// The migration field list (solver/parallel/particle_fields.hpp) against ParticleState, and the
// serial migration pieces: a member added to ParticleState but not to kStateFields fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>
#include <string>

#include "parallel_helpers.hpp"
#include "solver/parallel/migration.hpp"
#include "solver/parallel/particle_fields.hpp"

using namespace fvpm;
using namespace fvpm::parallel;

// Every data member of ParticleState takes room, so listing all of them is the same as the sizes
// adding up (members are Points and Scalars; any other addition also changes the size).
TEST(ParticleFields, ListEveryMemberOfParticleState) {
  std::size_t listed = 0;
  std::set<std::string> names;
  for (const StateField& f : kStateFields) {
    EXPECT_TRUE((f.points != nullptr) != (f.scalars != nullptr)) << f.name;
    listed += f.points ? sizeof(Points) : sizeof(Scalars);
    names.insert(f.name);
  }
  EXPECT_EQ(names.size(), kStateFields.size());
  EXPECT_EQ(listed, sizeof(ParticleState))
      << "ParticleState has a member that is not in kStateFields (solver/parallel/particle_fields.hpp): "
         "it would be lost when a particle migrates";
  // No two entries name the same member.
  ParticleState s;
  s.resize(3);
  std::set<const double*> data;
  for (const StateField& f : kStateFields) data.insert(f.data(s));
  EXPECT_EQ(data.size(), kStateFields.size());
  EXPECT_EQ(state_doubles(), 2 * kDim + 2);
}

// keep_owned over a 3-way cut of a shuffled state: the three parts are disjoint, cover every id,
// are in ascending id order and carry every field's values.
TEST(ParticleFields, KeepOwnedCarriesEveryField) {
  const int n = 30, N = n * n;
  std::vector<std::int64_t> ids(N);
  std::iota(ids.begin(), ids.end(), 0);
  std::shuffle(ids.begin(), ids.end(), std::mt19937_64(5));
  Points x(2, N);
  for (int k = 0; k < N; ++k) x.col(k) = fvpm::test::lattice_point(ids[k], n, 0.3);
  const ParticleState all = fvpm::test::state_of(ids, x);
  const Domain d = fvpm::test::unit_square(true, true);
  SerialCommunicator comm;
  const Decomposition dec = bisect(all.x, {}, d, 3, comm);
  std::set<std::int64_t> seen;
  for (int r = 0; r < 3; ++r) {
    ParticleState s = all;
    std::vector<std::int64_t> mine = ids;
    keep_owned(dec, r, s, mine);
    EXPECT_TRUE(std::is_sorted(mine.begin(), mine.end()));
    EXPECT_EQ(s.size(), static_cast<int>(mine.size()));
    for (int k = 0; k < s.size(); ++k) {
      EXPECT_TRUE(seen.insert(mine[k]).second);
      EXPECT_EQ(dec.owner(s.x.col(k)), r);
      EXPECT_EQ(Vec2(s.x.col(k)), fvpm::test::lattice_point(mine[k], n, 0.3));
      EXPECT_EQ(s.mass[k], fvpm::test::mass_of(mine[k]));
      EXPECT_EQ(Vec2(s.momentum.col(k)), fvpm::test::momentum_of(mine[k]));
      EXPECT_EQ(s.volume[k], fvpm::test::volume_of(mine[k]));
    }
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(N));
}

// One rank: migrate keeps everything, sorts by id, refuses duplicates and a wrong rank count.
TEST(ParticleFields, SerialMigrateSortsAndChecks) {
  std::vector<std::int64_t> ids{4, 2, 9};
  Points x(2, 3);
  x << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  ParticleState s = fvpm::test::state_of(ids, x);
  const Domain d = fvpm::test::unit_square(true, true);
  SerialCommunicator comm;
  const Decomposition one = bisect(s.x, {}, d, 1, comm);
  const MigrationStats st = migrate(one, s, ids, comm);
  EXPECT_EQ(st.sent, 0);
  EXPECT_EQ(st.received, 0);
  EXPECT_EQ(ids, (std::vector<std::int64_t>{2, 4, 9}));
  EXPECT_EQ(Vec2(s.x.col(0)), Vec2(0.2, 0.5));
  EXPECT_EQ(s.mass[2], fvpm::test::mass_of(9));
  std::vector<std::int64_t> dup{1, 1, 2};
  EXPECT_THROW(migrate(one, s, dup, comm), std::logic_error);
  const Decomposition two = bisect(s.x, {}, d, 2, comm);
  EXPECT_THROW(migrate(two, s, ids, comm), std::invalid_argument);
}
