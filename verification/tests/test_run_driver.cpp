// The run driver (solver/run_driver.hpp): when outputs and series rows happen, that a run split
// at an output time is the same run, that the schedule continues past the end time as a resumed
// run's would, that hooks can stop it, that the driver refreshes a state only once, and that a
// refresh (an output or a series row) does not change the trajectory.
#include "solver/run_driver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "run_helpers.hpp"
#include "test_paths.hpp"

using namespace fvpm;

namespace {

// Taylor-Green 12^2 with the Fickian correction (whose coefficient depends on the CFL step, so any
// change of the steps shows): end 0.025, outputs every 0.01, series every 0.005.
Simulation small_run(const std::string& end = "0.025") {
  return fvpm::testing::load("taylor_green", {"discretisation.nx=12", "correction.type=lind", "time.end=" + end,
                                              "time.output_interval=0.01", "time.series_interval=0.005"});
}

struct Recorder final : RunHooks {
  const Solver& s;
  explicit Recorder(const Solver& solver) : s(solver) {}
  struct Output {
    int index;
    OutputEvent::Kind kind;
    double t;
  };
  std::vector<Output> outputs;
  std::vector<double> rows;
  int steps = 0, stop_after = -1;
  void output(const OutputEvent& e) override { outputs.push_back({e.index, e.kind, s.time()}); }
  void series_row() override { rows.push_back(s.time()); }
  bool after_step() override { return ++steps != stop_after; }
};

using Kind = OutputEvent::Kind;

}  // namespace

TEST(RunDriver, OutputsAndSeriesRowsAtTheScheduledTimes) {
  Simulation sim = small_run();
  RunDriver driver(*sim.solver, sim.settings);
  Recorder rec(*sim.solver);
  const DriverResult r = driver.run(rec);
  ASSERT_TRUE(r.health.ok) << r.health.reason;
  EXPECT_FALSE(r.interrupted);
  const std::vector<double> t_out = {0.0, 0.01, 0.02, 0.025};
  const std::vector<Kind> kinds = {Kind::initial, Kind::interval, Kind::interval, Kind::end};
  ASSERT_EQ(rec.outputs.size(), t_out.size());
  for (std::size_t k = 0; k < t_out.size(); ++k) {
    EXPECT_EQ(rec.outputs[k].index, int(k));
    EXPECT_EQ(rec.outputs[k].kind, kinds[k]) << k;
    EXPECT_NEAR(rec.outputs[k].t, t_out[k], 1e-14) << k;  // steps end on the scheduled times
  }
  // Rows between outputs only (an output writes its own row; 0.025 is the end output).
  ASSERT_EQ(rec.rows.size(), 2u);
  EXPECT_NEAR(rec.rows[0], 0.005, 1e-14);
  EXPECT_NEAR(rec.rows[1], 0.015, 1e-14);
  EXPECT_EQ(driver.outputs_written(), 4);
  EXPECT_EQ(rec.steps, sim.solver->steps());
}

TEST(RunDriver, ARunStoppedAtAnOutputTimeContinuesBitForBit) {
  Simulation a = small_run(), b = small_run();
  RunHooks nothing;
  RunDriver da(*a.solver, a.settings), db(*b.solver, b.settings);
  ASSERT_TRUE(da.run(nothing).health.ok);
  ASSERT_TRUE(db.run(nothing, 0.01).health.ok);
  EXPECT_NEAR(b.solver->time(), 0.01, 1e-14);
  db.refresh();  // already refreshed there by the output: no second refresh
  ASSERT_TRUE(db.run(nothing).health.ok);
  EXPECT_EQ(a.solver->steps(), b.solver->steps());
  EXPECT_TRUE(a.solver->state().x == b.solver->state().x);
  EXPECT_TRUE(a.solver->state().momentum == b.solver->state().momentum);
  EXPECT_EQ(a.solver->correction_speed_bound(), b.solver->correction_speed_bound());
}

TEST(RunDriver, ThePastTheEndScheduleIsTheResumedOne) {
  // Run to 0.025 then on to 0.045 with one driver; and a "resumed" run: a fresh driver that finds
  // four outputs written, with time.end = 0.045. Both continue on the outputs 0.03, 0.04.
  Simulation a = small_run(), b = small_run("0.045");
  Recorder ra(*a.solver), rb(*b.solver);
  RunDriver da(*a.solver, a.settings);
  ASSERT_TRUE(da.run(ra).health.ok);
  ra.outputs.clear();
  ASSERT_TRUE(da.run(ra, 0.045).health.ok);
  ASSERT_EQ(ra.outputs.size(), 2u);
  EXPECT_NEAR(ra.outputs[0].t, 0.03, 1e-14);
  EXPECT_NEAR(ra.outputs[1].t, 0.04, 1e-14);
  EXPECT_EQ(ra.outputs[1].index, 5);

  RunHooks nothing;
  RunDriver first(*b.solver, b.settings);
  ASSERT_TRUE(first.run(nothing, 0.025).health.ok);  // 0.025 is not on b's output schedule
  RunDriver resumed(*b.solver, b.settings, 4);
  ASSERT_TRUE(resumed.run(rb).health.ok);
  ASSERT_EQ(rb.outputs.size(), 3u);
  EXPECT_NEAR(rb.outputs[0].t, 0.03, 1e-14);
  EXPECT_NEAR(rb.outputs[1].t, 0.04, 1e-14);
  EXPECT_EQ(rb.outputs[2].kind, Kind::end);
  EXPECT_EQ(rb.outputs[0].index, 4);
}

TEST(RunDriver, HooksCanStopTheRunAndRefreshHappensOncePerState) {
  Simulation sim = small_run();
  Recorder rec(*sim.solver);
  rec.stop_after = 3;
  RunDriver driver(*sim.solver, sim.settings);
  const DriverResult r = driver.run(rec);
  EXPECT_TRUE(r.interrupted);
  EXPECT_TRUE(r.health.ok);
  EXPECT_EQ(sim.solver->steps(), 3);
  // Off the schedule now: a refresh by the driver happens once, a second one changes nothing.
  driver.refresh();
  const double bound = sim.solver->correction_speed_bound();
  driver.refresh();
  EXPECT_EQ(sim.solver->correction_speed_bound(), bound);
  EXPECT_TRUE(driver.step(1.0).ok);
  driver.refresh();  // a new state is refreshed again
  EXPECT_EQ(sim.solver->steps(), 4);
}

TEST(RunDriver, ARefreshDoesNotChangeTheTrajectory) {
  // Until 2026-12-24 a refresh reset the correction-speed bound of the next CFL estimate to
  // max |delta| at the refreshed state, so the output and series schedule changed the steps
  // (4.5 % in the Taylor-Green L1 error at 100^2 with a row per step).
  Simulation a = small_run(), b = small_run();
  for (int n = 0; n < 12; ++n) {
    ASSERT_TRUE(a.solver->step(1.0).ok);
    ASSERT_TRUE(b.solver->step(1.0).ok);
    b.solver->refresh();
    ASSERT_EQ(a.solver->last_dt(), b.solver->last_dt()) << n;
    ASSERT_EQ(a.solver->correction_speed_bound(), b.solver->correction_speed_bound()) << n;
  }
  EXPECT_TRUE(a.solver->state().x == b.solver->state().x);
  EXPECT_TRUE(a.solver->state().momentum == b.solver->state().momentum);
  EXPECT_TRUE(a.solver->state().volume == b.solver->state().volume);
}

namespace {

// Every /series/ row (output_series) of a run, in order.
struct SeriesRecorder final : RunHooks {
  Simulation& sim;
  explicit SeriesRecorder(Simulation& s) : sim(s) {}
  std::vector<SeriesRow> rows;
  void output(const OutputEvent&) override { rows.push_back(output_series(sim)); }
  void series_row() override { rows.push_back(output_series(sim)); }
};

// Runs `sim` on its schedule with or without the first stage taken from the refresh; the rows.
std::vector<SeriesRow> series_of(Simulation& sim, bool reuse) {
  sim.solver->set_refresh_reuse(reuse);
  SeriesRecorder rec(sim);
  RunDriver driver(*sim.solver, sim.settings);
  const DriverResult r = driver.run(rec);
  EXPECT_TRUE(r.health.ok) << r.health.reason;
  return rec.rows;
}

void expect_same_run(Simulation& a, Simulation& b, const std::vector<SeriesRow>& ra, const std::vector<SeriesRow>& rb) {
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t k = 0; k < ra.size(); ++k) {
    ASSERT_EQ(ra[k].size(), rb[k].size()) << k;
    for (std::size_t q = 0; q < ra[k].size(); ++q) {
      ASSERT_EQ(ra[k][q].first, rb[k][q].first);
      // Bit for bit (NaN rows, e.g. a gauge that sees no liquid, equal as NaN).
      if (!(std::isnan(ra[k][q].second) && std::isnan(rb[k][q].second))) {
        ASSERT_EQ(ra[k][q].second, rb[k][q].second) << "row " << k << ", " << ra[k][q].first;
      }
    }
  }
  EXPECT_EQ(a.solver->steps(), b.solver->steps());
  EXPECT_TRUE(a.solver->state().x == b.solver->state().x);
  EXPECT_TRUE(a.solver->state().momentum == b.solver->state().momentum);
  EXPECT_TRUE(a.solver->state().mass == b.solver->state().mass);
  EXPECT_TRUE(a.solver->state().volume == b.solver->state().volume);
  EXPECT_EQ(a.solver->correction_speed_bound(), b.solver->correction_speed_bound());
}

}  // namespace

TEST(RunDriver, TheFirstStageFromTheRefreshIsTheEvaluatedOne) {
  // A series row after every step (the interval below the stable step, so every step is cut to
  // it and the correction's dt_stable differs from the step), so every step but the first of a
  // run starts from a refresh. Lind's Fickian coefficient depends on dt_stable; the dam break
  // has a free surface, a lifted (moving) gate, walls, gradient guards and gauges.
  const std::vector<std::pair<std::string, std::function<Simulation()>>> runs = {
      {"taylor_green",
       [] {
         return fvpm::testing::load("taylor_green", {"discretisation.nx=12", "correction.type=lind", "time.end=0.01",
                                                     "time.output_interval=0.005", "time.series_interval=0.0001"});
       }},
      {"dam_break", [] {
         return load_simulation(fvpm::testing::source_dir() + "/cases/dam_break.toml",
                                {"discretisation.nx=15", "time.end=0.02", "time.output_interval=0.01",
                                 "time.series_interval=0.0001"});
       }}};
  for (const auto& [name, load] : runs) {
    SCOPED_TRACE(name);
    Simulation a = load(), b = load();
    const std::vector<SeriesRow> ra = series_of(a, false), rb = series_of(b, true);
    EXPECT_EQ(a.solver->reused_first_stages(), 0);
    // Every step reused the refresh of the row before it (the rows fall on every step).
    ASSERT_EQ(long(ra.size()), a.solver->steps() + 1);
    EXPECT_EQ(b.solver->reused_first_stages(), b.solver->steps());
    expect_same_run(a, b, ra, rb);
  }
}

TEST(RunDriver, ARestoredRunReusesOnlyTheRestoredRefresh) {
  // restore() replaces the state after a refresh of another one: the next step must start from
  // the restored state's own refresh, as an unreused run does.
  Simulation a = small_run(), b = small_run();
  a.solver->set_refresh_reuse(false);
  RunHooks nothing;
  RunDriver da(*a.solver, a.settings), db(*b.solver, b.settings);
  ASSERT_TRUE(da.run(nothing, 0.01).health.ok);
  ASSERT_TRUE(db.run(nothing, 0.01).health.ok);
  RestartPoint p{a.solver->state(), a.solver->ids(), a.solver->time(), a.solver->steps(),
                 a.solver->last_dt(), a.solver->correction_speed_bound(), a.solver->void_events()};
  ASSERT_TRUE(b.solver->step(1.0).ok);  // b moves on, then goes back to a's state
  b.solver->refresh();
  b.solver->restore(p);
  const long reused = b.solver->reused_first_stages();
  for (int n = 0; n < 3; ++n) {
    ASSERT_TRUE(a.solver->step(1.0).ok);
    ASSERT_TRUE(b.solver->step(1.0).ok);
  }
  EXPECT_EQ(b.solver->reused_first_stages(), reused + 1);  // the first step after restore()
  EXPECT_TRUE(a.solver->state().x == b.solver->state().x);
  EXPECT_TRUE(a.solver->state().momentum == b.solver->state().momentum);
  EXPECT_TRUE(a.solver->state().volume == b.solver->state().volume);
}

TEST(RunDriver, RejectsAnImpossibleSchedule) {
  Simulation sim = small_run();
  EXPECT_THROW(RunDriver(*sim.solver, RunSchedule{1.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(RunDriver(*sim.solver, RunSchedule{1.0, 0.1, 0.2}), std::invalid_argument);
  EXPECT_THROW(RunDriver(*sim.solver, RunSchedule{-1.0, 0.1, 0.1}), std::invalid_argument);
  EXPECT_THROW(RunDriver(*sim.solver, RunSchedule{1.0, 0.1, 0.1}, -1), std::invalid_argument);
}
