// Input checks found by the fuzzed input files (verification/tests/test_fuzz.py): each input here
// crashed, hung or ran nonsense before the check existed, and must now be refused with the file,
// the key and a reason (ConfigError; `fvpm` exits 2 and writes nothing).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app/simulation.hpp"

using namespace fvpm;

namespace {

const char* const kCavity = R"([case]
type = "lid_driven_cavity"
[discretisation]
nx = 20
[[walls]]
vertices = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
[[walls]]
vertices = [[1.0, 1.0], [0.0, 1.0]]
velocity = [1.0, 0.0]
[time]
end = 0.0
)";

// The ConfigError of loading `text` with `overrides`; fails the test if it loads.
ConfigError refusal(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    load_simulation_from_string(text, "case.toml", overrides);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "loaded without an error";
  return ConfigError("", "", "");
}

std::string cavity_with(const std::string& wall0, const std::string& wall1 = "[[1.0, 1.0], [0.0, 1.0]]") {
  return std::string("[case]\ntype = \"lid_driven_cavity\"\n[discretisation]\nnx = 20\n[[walls]]\nvertices = ") + wall0 +
         "\n[[walls]]\nvertices = " + wall1 + "\nvelocity = [1.0, 0.0]\n[time]\nend = 0.0\n";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(InputLimits, TheReferenceCavityLoads) { EXPECT_NO_THROW(load_simulation_from_string(kCavity, "case.toml", {})); }

// physics.height = inf passed the range check [0, inf] and sized a vector by inf (std::length_error,
// an abort); nan passed every getter without a range and gave nan pressures.
TEST(InputLimits, NanAndInfAreNoNumbers) {
  for (const char* v : {"inf", "-inf", "nan"}) {
    const ConfigError e = refusal(kCavity, {std::string("physics.background_pressure=") + v});
    EXPECT_EQ(e.key(), "physics.background_pressure");
    EXPECT_TRUE(contains(e.reason(), "finite")) << e.what();
    EXPECT_EQ(refusal(kCavity, {std::string("physics.length=") + v}).key(), "physics.length");
    EXPECT_EQ(refusal(kCavity, {std::string("walls.1.velocity=[0.0, ") + v + "]"}).key(), "walls.1.velocity");
  }
}

// The lid dropped: the even-odd inside test still saw the U-shaped wall's interior as fluid and
// the run broke down at step 0 (a void at the open top) instead of being refused.
TEST(InputLimits, WallsMustCloseTheirLoops) {
  const ConfigError e = refusal(cavity_with("[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]", "[[1.0, 1.0], [0.0, 0.9]]"));
  EXPECT_EQ(e.key(), "walls.0.vertices");
  EXPECT_TRUE(contains(e.reason(), "closed loops")) << e.what();
}

// Two vertices swapped in the rough section of lid_driven_cavity_complex.toml: a polyline that
// crosses itself ran (its inside test is meaningless there).
TEST(InputLimits, WallsMustNotCrossOrFoldBack) {
  // Bottom vertices swapped: segments 0 and 2 of wall 0 cross.
  EXPECT_TRUE(contains(refusal(cavity_with("[[0.0, 1.0], [1.0, 0.0], [0.0, 0.0], [1.0, 1.0]]")).reason(), "cross"));
  // A lid that goes out and back along itself (fold back).
  EXPECT_TRUE(contains(refusal(cavity_with("[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]",
                                           "[[1.0, 1.0], [0.5, 1.0], [0.7, 1.0], [0.0, 1.0]]"))
                           .reason(),
                       "overlap"));
  // A figure 8: the cavity's wall passes twice through (0.5, 0.5).
  EXPECT_TRUE(contains(refusal(cavity_with("[[0.0, 1.0], [0.5, 0.5], [0.0, 0.0], [1.0, 0.0], [0.5, 0.5], [1.0, 1.0]]"))
                           .reason(),
                       "more than two segments"));
  // A wall touching another away from the vertex they share: the lid dips onto the bottom.
  const ConfigError e = refusal(cavity_with("[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]",
                                            "[[1.0, 1.0], [0.5, 0.0], [0.0, 1.0]]"));
  EXPECT_EQ(e.key(), "walls.1.vertices");
}

// A vertex at 1e6 L: the lattice of the walls' bounding box (4e14 points at nx = 20) was filled
// point by point (hours) and its size overflowed an int.
TEST(InputLimits, TheLatticeOfTheWallsIsBounded) {
  const ConfigError e = refusal(cavity_with("[[0.0, 1.0], [0.0, 0.0], [1000000.0, -1000000.0], [1.0, 1.0]]"));
  EXPECT_EQ(e.key(), "walls");
  EXPECT_TRUE(contains(e.reason(), "lattice points")) << e.what();
}

// Each key in range, the derived scales not: gravity 1.8e308 makes c0^2 = inf (nan pressures and a
// schedule finer than its tolerance: RunDriver::catch_up looped for ever); a height of 1e300
// overflowed the periodic length (a segfault).
TEST(InputLimits, DerivedScalesMustBeRepresentable) {
  const std::string tank = "[case]\ntype = \"hydrostatic_tank\"\n[time]\nend = 0.0\n";
  const ConfigError g = refusal(tank, {"physics.gravity=1.7976931348623157e308"});
  EXPECT_EQ(g.key(), "physics.gravity");
  EXPECT_TRUE(contains(g.reason(), "double precision")) << g.what();
  const std::string couette = "[case]\ntype = \"couette\"\n[time]\nend = 0.0\n";
  EXPECT_EQ(refusal(couette, {"physics.height=1e300"}).key(), "physics.height");
  EXPECT_EQ(refusal(kCavity, {"walls.1.velocity=[1e300, 0.0]"}).key(), "walls.1.velocity");
  // Scales of 1e30 are representable: the run is physically odd but computable.
  EXPECT_NO_THROW(load_simulation_from_string(tank, "case.toml", {"physics.density=1e30"}));
}

// An output interval below the schedule's tolerance could never be passed.
TEST(InputLimits, TheOutputIntervalMustBeResolvable) {
  const ConfigError e = refusal(kCavity, {"time.end=1.0", "time.output_interval=1e-14"});
  EXPECT_EQ(e.key(), "time.output_interval");
}

// A monitor region entirely outside the cavity ran, with measures over no particle at every output.
TEST(InputLimits, RegionsMustMeetTheDomain) {
  const ConfigError e = refusal(std::string(kCavity) + "[[regions]]\nname = \"far\"\nbox = [2.0, 3.0, 2.0, 3.0]\n");
  EXPECT_EQ(e.key(), "regions.0.box");
  // Inside the cavity (or partly), the box is fine even if it holds no particle yet.
  EXPECT_NO_THROW(load_simulation_from_string(std::string(kCavity) + "[[regions]]\nname = \"corner\"\nbox = [0.9, 1.5, 0.9, 1.5]\n",
                                              "case.toml", {}));
}

// column.height = 1e-300 rounded to zero particle spacings and passed the whole-number check; the
// liquid block's set-up then threw std::invalid_argument (an abort).
TEST(InputLimits, ALiquidBlockHoldsAtLeastOneSpacing) {
  const std::string dam = "[case]\ntype = \"dam_break\"\n[gate]\ntype = \"none\"\n[time]\nend = 0.0\n";
  EXPECT_NO_THROW(load_simulation_from_string(dam, "case.toml", {"discretisation.nx=10"}));
  EXPECT_EQ(refusal(dam, {"discretisation.nx=10", "column.height=1e-300"}).key(), "column.height");
  EXPECT_EQ(refusal(dam, {"discretisation.nx=10", "column.length=5e-324"}).key(), "column.length");
  const std::string tank = "[case]\ntype = \"hydrostatic_tank\"\n[time]\nend = 0.0\n";
  EXPECT_EQ(refusal(tank, {"tank.width=1e-30"}).key(), "tank.width");
}

// time.cfl = 1e-30 (in its range (0, 1]) or physics.reynolds = 1e-30 asked for 1e25 steps or more:
// the run hung. The stable step at the start bounds the step count.
TEST(InputLimits, ARunMustBeAbleToEnd) {
  const ConfigError e = refusal(kCavity, {"time.end=1.0", "time.cfl=1e-30"});
  EXPECT_EQ(e.key(), "time.end");
  EXPECT_TRUE(contains(e.reason(), "steps")) << e.what();
  EXPECT_EQ(refusal(kCavity, {"time.end=1.0", "physics.reynolds=1e-30"}).key(), "time.end");
  EXPECT_NO_THROW(load_simulation_from_string(kCavity, "case.toml", {"time.end=1.0", "time.cfl=1e-3"}));
}
