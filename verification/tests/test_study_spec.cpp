// Study files (`fvpm study`, app/study_spec.hpp): strict validation with messages naming the file,
// the key and the reason; the sweep's runs; the tolerance-band file (verification/tolerances.hpp);
// the command line (exit 2 and nothing written for a bad study file).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/study_results.hpp"
#include "app/study_spec.hpp"
#include "solver/config.hpp"
#include "verification/tolerances.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;
using namespace fvpm;

namespace {

class StudySpecTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("fvpm_test_study_spec_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(fvpm::testing::source_dir() + "/cases/taylor_green.toml", dir / "tg.toml");
    std::ofstream(dir / "tol.toml") << "[a]\norder = { min = 1.5, max = 2.5 }\nerr = { max = 0.01 }\n";
  }
  void TearDown() override { fs::remove_all(dir); }

  std::string write(const std::string& body, const std::string& name = "study.toml") const {
    const std::string p = (dir / name).string();
    std::ofstream(p) << body;
    return p;
  }
  static std::string head() { return "[study]\ncase = \"tg.toml\"\ntolerances = \"tol.toml\"\n"; }
  fs::path dir;
};

// Expects parse (and, with `runs`, validation of the case keys) to fail naming file, key and reason.
void expect_error(const std::string& file, const std::string& key, const std::string& reason, bool runs = false) {
  try {
    const StudySpec s = parse_study_file(file);
    if (runs) validate_study_runs(s);
    ADD_FAILURE() << "no error for key '" << key << "'";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    if (!key.empty()) {
      EXPECT_NE(m.find("'" + key + "'"), std::string::npos) << "expected key '" << key << "' in: " << m;
    }
    EXPECT_NE(m.find(reason), std::string::npos) << "expected '" << reason << "' in: " << m;
  }
}

struct Cmd {
  int status;
  std::string output;
};
Cmd run(const std::string& args) {
  FILE* p = popen((fvpm::testing::fvpm_binary() + " " + args + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace

TEST_F(StudySpecTest, ValidFileGivesTheCartesianProductInFileOrder) {
  const auto f = write(head() + "[set]\n\"time.end\" = 0.1\n[sweep]\n\"discretisation.nx\" = [16, 24]\n"
                                "\"correction.type\" = [\"none\", \"oger\", \"lind\"]\n"
                                "[metrics]\nfinal = [\"error_L1\"]\nhistories = [\"nn_cv\"]\n"
                                "[convergence]\nerrors = [\"error_L1\"]\nresolution = \"discretisation.nx\"\n"
                                "[[checks]]\nquantity = \"order\"\nmetric = \"error_L1\"\nband = \"a.order\"\n"
                                "[[checks]]\nquantity = \"final\"\nmetric = \"error_L1\"\nmax = 0.1\n"
                                "runs = { \"correction.type\" = [\"oger\", \"lind\"] }\n");
  const StudySpec s = parse_study_file(f);
  EXPECT_EQ(s.name, "study");
  EXPECT_EQ(s.case_file, (dir / "tg.toml").string());
  ASSERT_EQ(s.sweep.size(), 2u);
  EXPECT_EQ(s.sweep[0].key, "discretisation.nx");  // file order, not alphabetical
  EXPECT_TRUE(s.sweep[0].numeric);
  EXPECT_FALSE(s.sweep[1].numeric);
  const auto runs = s.runs();
  ASSERT_EQ(runs.size(), 6u);
  EXPECT_EQ(runs[0].name, "nx16_none");
  EXPECT_EQ(runs[1].name, "nx16_oger");  // the last axis varies fastest
  EXPECT_EQ(runs[5].name, "nx24_lind");
  ASSERT_EQ(runs[5].overrides.size(), 3u);
  EXPECT_EQ(runs[5].overrides[0], "time.end=0.10000000000000001");
  EXPECT_EQ(runs[5].overrides[1], "discretisation.nx=24");
  EXPECT_EQ(runs[5].overrides[2], "correction.type=\"lind\"");
  ASSERT_EQ(s.checks.size(), 2u);
  EXPECT_DOUBLE_EQ(*s.checks[0].min, 1.5);  // from the tolerance file
  EXPECT_DOUBLE_EQ(*s.checks[0].max, 2.5);
  EXPECT_FALSE(s.checks[1].min);
  ASSERT_EQ(s.checks[1].runs.size(), 1u);
  EXPECT_EQ(s.checks[1].runs[0].second.size(), 2u);
  EXPECT_NO_THROW(validate_study_runs(s));
}

TEST_F(StudySpecTest, UnknownKeysAreRejected) {
  expect_error(write(head() + "[sweeps]\n\"correction.type\" = [\"none\"]\n"), "sweeps", "unknown key");
  expect_error(write("[study]\ncase = \"tg.toml\"\ncolour = 1\n"), "study.colour", "unknown key");
  expect_error(write(head() + "[metrics]\nfinall = [\"error_L1\"]\n"), "metrics.finall", "unknown key");
  expect_error(write(head() + "[[checks]]\nquantity = \"status\"\nexpect = \"completed\"\nmaxx = 1\n"), "checks.1.maxx",
               "unknown key");
  expect_error(write(head() + "[[checks]]\nquantity = \"median\"\nmetric = \"nn_cv\"\nmax = 1\n"), "checks.1.quantity",
               "unknown value 'median'");
}

TEST_F(StudySpecTest, BadSweepValuesAreRejected) {
  expect_error(write(head() + "[sweep]\n\"correction.type\" = \"none\"\n"), "sweep.correction.type",
               "expected an array of values, got a string");
  expect_error(write(head() + "[sweep]\n\"discretisation.nx\" = []\n"), "sweep.discretisation.nx", "empty sweep");
  expect_error(write(head() + "[sweep]\n\"discretisation.nx\" = [50, \"100\"]\n"), "sweep.discretisation.nx",
               "bad sweep value: mixed types");
  expect_error(write(head() + "[sweep]\n\"discretisation.nx\" = [50, 50]\n"), "sweep.discretisation.nx", "given twice");
  expect_error(write(head() + "[sweep]\n\"discretisation.nx\" = [[50]]\n"), "sweep.discretisation.nx", "bad sweep value");
  // An unquoted dotted key is a nested table, not a case key.
  expect_error(write(head() + "[sweep]\ncorrection.type = [\"none\"]\n"), "sweep.correction",
               "expected a dotted case key in quotes");
  // Values the case rejects: found before anything runs, naming the study key and the case's reason.
  expect_error(write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"magic\"]\n"), "sweep.correction.type",
               "unknown value 'magic'", true);
  expect_error(write(head() + "[sweep]\n\"discretisation.nx\" = [50, 0]\n"), "sweep.discretisation.nx",
               "outside the valid range", true);
  expect_error(write(head() + "[set]\n\"physics.colour\" = 1\n"), "set.physics.colour", "unknown key", true);
  expect_error(write(head() + "[metrics]\nfinal = [\"error_l1\"]\n"), "metrics.final", "unknown series 'error_l1'", true);
}

TEST_F(StudySpecTest, MissingFilesAndInconsistentChecksAreRejected) {
  expect_error(write("[study]\ncase = \"nope.toml\"\n"), "study.case", "does not exist");
  expect_error(write("[study]\ndescription = \"x\"\n"), "study.case", "missing required key");
  expect_error(write("[set]\n\"time.end\" = 1\n"), "study", "missing required table");
  expect_error(write("[study]\ncase = \"tg.toml\"\ntolerances = \"none.toml\"\n"), "study.tolerances", "does not exist");
  expect_error(write(head() + "[sweep]\n\"correction.type\" = [\"none\"]\n[[checks]]\nquantity = \"final\"\n"
                              "metric = \"nn_cv\"\nband = \"a.nope\"\n"),
               "checks.1.band", "no band 'a.nope'");
  expect_error(write(head() + "[sweep]\n\"correction.type\" = [\"none\"]\n[[checks]]\nquantity = \"final\"\n"
                              "metric = \"nn_cv\"\nmax = 1\nruns = { \"correction.type\" = \"oger\" }\n"),
               "checks.1.runs.correction.type", "not among the sweep values");
  expect_error(write(head() + "[[checks]]\nquantity = \"order\"\nmetric = \"error_L1\"\nmax = 3\n"), "checks.1.quantity",
               "needs a [convergence] table");
  expect_error(write(head() + "[[checks]]\nquantity = \"final\"\nmetric = \"nn_cv\"\n"), "checks.1.band", "missing");
  expect_error(write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"oger\"]\n[convergence]\n"
                              "errors = [\"error_L1\"]\nresolution = \"correction.type\"\n"),
               "convergence.resolution", "at least two numbers");
  // A syntax error names the line.
  expect_error(write("[study\ncase = 1\n"), "", "line 1");
}

TEST_F(StudySpecTest, CommandLineExitsWith2AndRunsNothing) {
  const auto f = write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"magic\"]\n");
  const fs::path out = dir / "out";
  const auto r = run("study " + f + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(f), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'sweep.correction.type'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unknown value 'magic'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run("study " + (dir / "missing.toml").string()).status, 2);
  EXPECT_EQ(run("study " + f + " --jobs 0").status, 2);
  EXPECT_EQ(run("study").status, 2);
}

// [linked]: a key whose value follows a sweep axis (the Mach number ∝ Δx of issue 17), not a product.
TEST_F(StudySpecTest, LinkedKeyMovesWithItsSweepAxis) {
  const auto f = write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"oger\"]\n\"discretisation.nx\" = [16, 32]\n"
                                "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1, 0.05] }\n"
                                "[convergence]\nerrors = [\"error_L1\"]\nresolution = \"discretisation.nx\"\n");
  const StudySpec s = parse_study_file(f);
  ASSERT_EQ(s.linked.size(), 1u);
  EXPECT_EQ(s.linked[0].key, "physics.mach");
  EXPECT_EQ(s.linked[0].with, "discretisation.nx");
  EXPECT_EQ(s.linked[0].labels, (std::vector<std::string>{"0.1", "0.05"}));
  const auto runs = s.runs();
  ASSERT_EQ(runs.size(), 4u);  // 2 x 2: the linked key adds no axis
  for (const auto& r : runs) {
    const std::string mach = r.param("discretisation.nx") == "16" ? "physics.mach=0.10000000000000001"
                                                                  : "physics.mach=0.050000000000000003";
    EXPECT_NE(std::find(r.overrides.begin(), r.overrides.end(), mach), r.overrides.end()) << r.name;
    EXPECT_EQ(r.params.size(), 2u) << r.name;  // not a param: names and convergence groups are unchanged
    EXPECT_EQ(r.param("physics.mach"), "");
  }
  EXPECT_EQ(runs[1].name, "none_nx32");
  EXPECT_NO_THROW(validate_study_runs(s));
}

TEST_F(StudySpecTest, BadLinkedKeysAreRejected) {
  const std::string sw = "[sweep]\n\"discretisation.nx\" = [16, 32]\n";
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1] }\n"),
               "linked.physics.mach.values", "1 value(s) for the 2 value(s) of sweep key 'discretisation.nx'");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1, 0.05, 0.02] }\n"),
               "linked.physics.mach.values", "3 value(s) for the 2 value(s)");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"correction.type\", values = [0.1, 0.05] }\n"),
               "linked.physics.mach.with", "'correction.type' is not a [sweep] key");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { values = [0.1, 0.05] }\n"),
               "linked.physics.mach.with", "missing required key");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\" }\n"),
               "linked.physics.mach.values", "missing required key");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = 0.1 }\n"),
               "linked.physics.mach.values", "expected an array of values");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [[0.1], [0.05]] }\n"),
               "linked.physics.mach.values", "bad value");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1, 0.05], step = 1 }\n"),
               "linked.physics.mach.step", "unknown key");
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = [0.1, 0.05]\n"), "linked.physics.mach",
               "expected a table");
  expect_error(write(head() + sw + "[linked]\n\"discretisation.nx\" = { with = \"discretisation.nx\", values = [1, 2] }\n"),
               "linked.discretisation.nx", "also a [sweep] key");
  expect_error(write(head() + sw + "[set]\n\"physics.mach\" = 0.1\n[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1, 0.05] }\n"),
               "linked.physics.mach", "also given in [set]");
  // A value the case rejects names the linked key.
  expect_error(write(head() + sw + "[linked]\n\"physics.mach\" = { with = \"discretisation.nx\", values = [0.1, 2.0] }\n"),
               "linked.physics.mach", "run 'nx32'", true);
}

TEST(Tolerances, ProjectFileParsesAndEveryBandIsBounded) {
  const Tolerances t = Tolerances::from_file(tolerances_file());
  const Band& b = t.band("taylor_green.none_32.error_L1");
  EXPECT_TRUE(b.max.has_value());
  EXPECT_TRUE(b.contains(0.5 * *b.max));
  EXPECT_FALSE(b.contains(2 * *b.max));
  EXPECT_FALSE(b.contains(std::nan("")));
  EXPECT_THROW(t.band("taylor_green.nope"), ConfigError);
}

TEST(Tolerances, MalformedBandsAreRejected) {
  const fs::path d = fs::temp_directory_path() / ("fvpm_test_tol_" + std::to_string(::getpid()));
  fs::create_directories(d);
  auto bad = [&](const std::string& text, const std::string& key, const std::string& reason) {
    const std::string p = (d / "t.toml").string();
    std::ofstream(p) << text;
    try {
      Tolerances::from_file(p);
      ADD_FAILURE() << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), p);
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  bad("[a]\nx = 1.0\n", "a.x", "expected a band");
  bad("[a]\nx = { min = \"1\" }\n", "a.x.min", "expected a finite number");
  bad("[a]\nx = { min = 2, max = 1 }\n", "a.x", "min is greater than max");
  fs::remove_all(d);
}

// Completed runs of the study without running them: dx = 1 / nx, series error_L1 = error(run, dx).
template <class ErrorOf>
std::vector<RunResult> synthetic_runs(const StudySpec& s, ErrorOf error) {
  std::vector<RunResult> runs;
  for (const auto& r : s.runs()) {
    RunResult x;
    x.run = r;
    x.status = "completed";
    x.dx = 1.0 / std::stod(r.param("discretisation.nx"));
    x.series["error_L1"] = error(r, x.dx);
    runs.push_back(x);
  }
  return runs;
}

// Convergence groups and checks on synthetic run results (no runs): an exact second-order sequence
// gives order 2, a failed run is left out of its group's fit and fails a status check.
TEST_F(StudySpecTest, ConvergenceAndChecksOnSyntheticResults) {
  const auto f = write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"oger\"]\n"
                                "\"discretisation.nx\" = [10, 20, 40]\n"
                                "[convergence]\nerrors = [\"error_L1\"]\nresolution = \"discretisation.nx\"\n"
                                "[[checks]]\nquantity = \"order\"\nmetric = \"error_L1\"\nband = \"a.order\"\n"
                                "[[checks]]\nquantity = \"status\"\nexpect = \"completed\"\n"
                                "[[checks]]\nquantity = \"max\"\nmetric = \"error_L1\"\nband = \"a.err\"\n"
                                "runs = { \"discretisation.nx\" = 40 }\n");
  const StudySpec s = parse_study_file(f);
  std::vector<RunResult> runs = synthetic_runs(s, [](const StudyRun& r, double dx) -> std::vector<double> {
    const double c = r.param("correction.type") == "none" ? 1.0 : 3.0;
    return {0.0, 0.5 * c * dx * dx, c * dx * dx};  // final = max = c dx^2
  });
  runs[5].status = "failed";  // oger, nx = 40
  runs[5].failure_time = 0.1;
  const auto conv = convergence_results(s, runs);
  ASSERT_EQ(conv.size(), 2u);
  EXPECT_EQ(conv[0].group, "correction.type = none");
  ASSERT_TRUE(conv[0].ok);
  EXPECT_NEAR(conv[0].fit.order, 2.0, 1e-9);
  ASSERT_EQ(conv[0].fit.pairwise.size(), 2u);
  EXPECT_NEAR(conv[0].fit.pairwise[1], 2.0, 1e-9);
  ASSERT_TRUE(conv[1].ok);
  EXPECT_EQ(conv[1].runs.size(), 2u);  // the failed 40^2 run is left out
  EXPECT_NE(conv[1].note.find("1 failed"), std::string::npos);
  const auto checks = evaluate_checks(s, runs, conv);
  ASSERT_EQ(checks.size(), 2u + 6u + 2u);
  EXPECT_TRUE(checks[0].pass && checks[1].pass);  // orders 2 in [1.5, 2.5]
  int status_failures = 0;
  for (std::size_t k = 2; k < 8; ++k) status_failures += !checks[k].pass;
  EXPECT_EQ(status_failures, 1);
  EXPECT_EQ(checks[7].subject, "oger_nx40");
  EXPECT_FALSE(checks[7].pass);
  EXPECT_TRUE(checks[8].pass);   // none 40^2: 1/1600 <= 0.01
  EXPECT_FALSE(checks[9].pass);  // oger 40^2 failed: a metric check of a failed run fails
  EXPECT_NE(checks[9].note.find("failed"), std::string::npos);
}

// quantity = "order_low" checks the lower end of the 95 % interval: an exact power law over three
// resolutions has a zero-width interval (2 in [1.5, 2.5], passes); a noisy one (log e off the line by
// +-0.3) has a wide interval whose lower end falls below 1.5 while its order stays inside the band; a
// group left with two resolutions has no interval and fails, saying so.
TEST_F(StudySpecTest, OrderLowerBoundChecks) {
  const auto f = write(head() + "[sweep]\n\"correction.type\" = [\"none\", \"oger\", \"lind\"]\n"
                                "\"discretisation.nx\" = [10, 20, 40]\n"
                                "[convergence]\nerrors = [\"error_L1\"]\nresolution = \"discretisation.nx\"\n"
                                "[[checks]]\nquantity = \"order\"\nmetric = \"error_L1\"\nband = \"a.order\"\n"
                                "[[checks]]\nquantity = \"order_low\"\nmetric = \"error_L1\"\nband = \"a.order\"\n");
  const StudySpec s = parse_study_file(f);
  std::vector<RunResult> runs = synthetic_runs(s, [](const StudyRun& r, double dx) -> std::vector<double> {
    // lind: log e = 2 log dx + (+0.3, -0.3, +0.3): order 2 (the noise is even in log dx), residuals
    // 0.2, -0.4, 0.2 about the shifted line.
    const bool mid = std::abs(dx - 1.0 / 20) < 1e-12;
    const double noise = r.param("correction.type") != "lind" ? 1.0 : std::exp(mid ? -0.3 : 0.3);
    return {0.0, dx * dx * noise};  // final = max
  });
  runs[5].status = "failed";  // oger, nx = 40: two resolutions left
  runs[5].failure_time = 0.1;
  const auto conv = convergence_results(s, runs);
  ASSERT_EQ(conv.size(), 3u);
  // lind by hand: x = log dx, Sxx = 2 ln(2)^2, SSR = 0.24, s^2 = SSR / (3 - 2), se = sqrt(s^2 / Sxx),
  // t_{0.975, 1} = 12.706205.
  const double se = std::sqrt(0.24 / (2 * std::log(2.0) * std::log(2.0)));
  EXPECT_NEAR(conv[2].fit.order, 2.0, 1e-9);
  EXPECT_NEAR(conv[2].fit.order_stderr, se, 1e-9);
  EXPECT_NEAR(conv[2].fit.order_ci95, 12.706205 * se, 1e-5);
  const auto checks = evaluate_checks(s, runs, conv);
  ASSERT_EQ(checks.size(), 6u);
  EXPECT_TRUE(checks[0].pass && checks[1].pass && checks[2].pass);  // orders: 2, 2, 2
  EXPECT_TRUE(checks[3].pass);                                      // none: lower end 2
  EXPECT_NEAR(checks[3].value, 2.0, 1e-6);
  EXPECT_FALSE(checks[4].pass);                                     // oger: two points, no interval
  EXPECT_NE(checks[4].note.find("no interval (2 points)"), std::string::npos) << checks[4].note;
  EXPECT_FALSE(checks[5].pass);                                     // lind: 2 - 12.7 se < 1.5
  EXPECT_NEAR(checks[5].value, 2.0 - 12.706205 * se, 1e-5);
  EXPECT_NE(checks[2].note.find("95 % interval"), std::string::npos) << checks[2].note;
}

// The impact metrics of [[compare]] (wet, impact_duration), the RMS from a median curve and the
// [[derived]] metrics on synthetic histories with known answers, through compute_run_metrics and the
// checks, in the run's units (L = 0.5, g = 2, rho = 4: t sqrt(g/L) = 2 t, p / (rho g L) = p / 4;
// case time = solver time / 2).
TEST_F(StudySpecTest, ImpactAndDerivedMetricsOnSyntheticHistories) {
  // Reference (nondimensional): dry until 2.0, first peak 2 at 2.1, then 0.5; median = it, band +-0.1.
  std::ofstream(dir / "ref.csv") << "t,p,median,lo,hi\n0,0,0,-0.1,0.1\n2.0,0,0,-0.1,0.1\n2.1,2,2,1.9,2.1\n"
                                    "2.2,0.5,0.5,0.4,0.6\n4.0,0.5,0.5,0.4,0.6\n";
  const std::string body =
      head() + "[sweep]\n\"correction.type\" = [\"none\", \"oger\"]\n"
               "[[compare]]\nname = \"p\"\nseries = \"sensor\"\nreference = \"ref.csv\"\ntime_column = \"t\"\n"
               "value_column = \"p\"\ntime_unit = \"sqrt(L/g)\"\nvalue_unit = \"rho g L\"\nwindow = [1.0, 7.0]\n"
               "wet = 0.05\nimpact_duration = 0.5\n"
               "[[compare]]\nname = \"band\"\nseries = \"sensor\"\nreference = \"ref.csv\"\ntime_column = \"t\"\n"
               "value_column = \"median\"\nband = [\"lo\", \"hi\"]\ntime_unit = \"sqrt(L/g)\"\n"
               "value_unit = \"rho g L\"\nwindow = [2.4, 7.0]\n"
               "[[derived]]\nname = \"growth\"\nseries = \"nn_cv\"\nratio = [1.0, 0.5]\n"
               "[[derived]]\nname = \"closest\"\nseries = \"nn_min\"\nreduction = \"min\"\nwindow = [0.25, 1.0]\n"
               "[[checks]]\nquantity = \"compare\"\nmetric = \"p.impact_peak_ratio\"\nmin = 0.5\nmax = 1.5\n"
               "[[checks]]\nquantity = \"compare\"\nmetric = \"p.dry_fraction\"\nmax = 0.1\n"
               "[[checks]]\nquantity = \"compare\"\nmetric = \"band.rms\"\nmax = 0.35\n"
               "[[checks]]\nquantity = \"derived\"\nmetric = \"growth\"\nmax = 1.3\n"
               "[[checks]]\nquantity = \"derived\"\nmetric = \"closest\"\nmin = 0.1\n";
  const StudySpec s = parse_study_file(write(body));
  ASSERT_EQ(s.derived.size(), 2u);
  const RunUnits units{2.0, 0.5, 2.0, 4.0};
  // Run "none": first peak 2.5 at t* = 2.1, back to 0 at 2.2 (dry from 2.198 to 2.30625), 0.8 from 2.4.
  auto sensor = [](double ts) {
    const double t = 2.0 * ts;
    const double p = t < 2.0 ? 0.0 : t < 2.1 ? 25.0 * (t - 2.0) : t < 2.2 ? 2.5 - 25.0 * (t - 2.1)
                   : t < 2.3 ? 0.0 : t < 2.4 ? 8.0 * (t - 2.3) : 0.8;
    return 4.0 * p;  // Pa-like: rho g L = 4
  };
  std::vector<RunResult> runs;
  for (const auto& r : s.runs()) {
    RunResult x;
    x.run = r;
    x.status = "completed";
    for (int k = 0; k <= 400; ++k) {
      const double ts = 0.005 * k, tc = ts / 2.0;  // t* = 0 .. 4, case time 0 .. 1
      x.series["time"].push_back(ts);
      x.series["sensor"].push_back(sensor(ts) * (r.param("correction.type") == "oger" ? 4.0 : 1.0));
      x.series["nn_cv"].push_back(0.05 + 0.1 * tc);
      x.series["nn_min"].push_back(k == 40 ? 0.05 : k == 240 ? 0.3 : 1.0);  // tc = 0.1 and 0.6
    }
    runs.push_back(x);
  }
  // Run "oger": four times the pressure (peak ratio 5), and it fails at case time 0.8 (t* = 3.2).
  runs[1].status = "failed";
  runs[1].failure_time = 0.8;
  for (auto& [name, v] : runs[1].series) v.resize(321);
  for (auto& r : runs) compute_run_metrics(s, units, r);
  const RunResult& a = runs[0];
  EXPECT_NEAR(a.compare.at("p.contact"), 2.002, 1e-9);
  EXPECT_NEAR(a.compare.at("p.ref_contact"), 2.0025, 1e-9);
  EXPECT_NEAR(a.compare.at("p.impact_peak"), 2.5, 1e-9);
  EXPECT_NEAR(a.compare.at("p.ref_impact_peak"), 2.0, 1e-12);
  EXPECT_NEAR(a.compare.at("p.impact_peak_ratio"), 1.25, 1e-9);
  EXPECT_NEAR(a.compare.at("p.dry_fraction"), (2.30625 - 2.198) / 0.5, 1e-9);
  EXPECT_NEAR(a.compare.at("band.rms"), 0.3, 1e-9);  // 0.8 against the median 0.5 over [2.4, 4]
  EXPECT_TRUE(std::isnan(a.compare.at("band.contact")));  // no wet threshold for that comparison
  EXPECT_NEAR(a.derived.at("growth"), 0.15 / 0.10, 1e-9);
  EXPECT_NEAR(a.derived.at("closest"), 0.3, 1e-12);  // 0.05 at case time 0.1 is before the window
  EXPECT_NEAR(runs[1].compare.at("p.impact_peak_ratio"), 5.0, 1e-9);
  EXPECT_TRUE(std::isnan(runs[1].derived.at("growth")));  // never reached case time 1
  EXPECT_FALSE(runs[1].derived_covers.at("closest"));
  const auto checks = evaluate_checks(s, runs, {});
  ASSERT_EQ(checks.size(), 10u);
  EXPECT_TRUE(checks[0].pass);    // none: peak ratio 1.25 in [0.5, 1.5]
  EXPECT_FALSE(checks[1].pass);   // oger: 5
  EXPECT_FALSE(checks[2].pass);   // none: dry 21.7 % > 10 %
  EXPECT_TRUE(checks[4].pass);    // none: rms 0.3 <= 0.35
  EXPECT_FALSE(checks[5].pass);   // oger failed inside the RMS window
  EXPECT_NE(checks[5].note.find("inside the compared window"), std::string::npos) << checks[5].note;
  EXPECT_FALSE(checks[6].pass);   // none: nn_cv grew 1.5 x > 1.3
  EXPECT_FALSE(checks[7].pass);   // oger: undefined
  EXPECT_TRUE(checks[8].pass);    // none: closest 0.3 >= 0.1
  EXPECT_FALSE(checks[9].pass);   // oger: failed before the window's end, though 0.3 so far
  EXPECT_NE(checks[9].note.find("before the time the metric needs"), std::string::npos) << checks[9].note;
  // Bad [[derived]] and impact keys.
  const std::string d = "[[derived]]\nname = \"g\"\nseries = \"nn_cv\"\n";
  expect_error(write(head() + d), "derived.1.ratio", "give either ratio");
  expect_error(write(head() + d + "ratio = [1.0]\n"), "derived.1.ratio", "expected [ta, tb]");
  expect_error(write(head() + d + "reduction = \"median\"\n"), "derived.1.reduction", "unknown value 'median'");
  expect_error(write(head() + d + "ratio = [1, 2]\nwindow = [0, 1]\n"), "derived.1.window", "not used with ratio");
  expect_error(write(head() + d + "reduction = \"min\"\n" + d + "reduction = \"min\"\n"), "derived.2.name", "given twice");
  expect_error(write(head() + d + "reduction = \"min\"\n[[checks]]\nquantity = \"derived\"\nmetric = \"h\"\nmax = 1\n"),
               "checks.1.metric", "[[derived]] name (g)");
  const std::string c = "[[compare]]\nname = \"k\"\nseries = \"kinetic_energy\"\nreference = \"ref.csv\"\n"
                        "time_column = \"t\"\nvalue_column = \"p\"\n";
  expect_error(write(head() + c + "wet = 0.05\n"), "compare.1.impact_duration", "give both wet and impact_duration");
  expect_error(write(head() + c + "wet = 0.05\nimpact_duration = -1\n"), "compare.1.impact_duration", "must be positive");
  expect_error(write(head() + c + "[[checks]]\nquantity = \"compare\"\nmetric = \"k.dry_fraction\"\nmax = 1\n"),
               "checks.1.metric", "needs wet and impact_duration");
}

TEST_F(StudySpecTest, ComparisonsWithReferenceDataAreValidated) {
  std::ofstream(dir / "ref.csv") << "t,v,lo,hi\n0,0,-1,1\n1,1,0,2\n2,0,-1,1\n";
  std::ofstream(dir / "bad.csv") << "t,v\n0,0\n0,1\n";
  const std::string cmp = "[[compare]]\nname = \"k\"\nseries = \"kinetic_energy\"\nreference = \"ref.csv\"\n"
                          "time_column = \"t\"\nvalue_column = \"v\"\n";
  // A valid one: resolved to an absolute path, band, units, window, arrival; a check on one of its fields.
  const StudySpec s = parse_study_file(write(head() + cmp + "band = [\"lo\", \"hi\"]\ntime_unit = \"solver\"\n"
                                             "window = [0.5, 2]\narrival = 0.5\n[[checks]]\nquantity = \"compare\"\n"
                                             "metric = \"k.arrival_delay\"\nmax = 1\n"));
  ASSERT_EQ(s.comparisons.size(), 1u);
  EXPECT_TRUE(fs::path(s.comparisons[0].reference).is_absolute());
  EXPECT_EQ(s.comparisons[0].band_high, "hi");
  EXPECT_DOUBLE_EQ(s.comparisons[0].t0, 0.5);
  EXPECT_EQ(s.comparisons[0].label, "v");
  EXPECT_NO_THROW(validate_study_runs(s));
  // Bad ones.
  expect_error(write(head() + "[[compare]]\nname = \"k\"\nseries = \"kinetic_energy\"\nreference = \"nope.csv\"\n"
                              "time_column = \"t\"\nvalue_column = \"v\"\n"),
               "compare.1.reference", "nope.csv");
  expect_error(write(head() + cmp + "band = [\"lo\"]\n"), "compare.1.band", "two column names");
  expect_error(write(head() + cmp + "band = [\"lo\", \"top\"]\n"), "compare.1.band", "no column 'top'");
  expect_error(write(head() + cmp + "time_unit = \"hours\"\n"), "compare.1.time_unit", "unknown value 'hours'");
  expect_error(write(head() + cmp + "value_unit = \"bar\"\n"), "compare.1.value_unit", "unknown value 'bar'");
  expect_error(write(head() + cmp + "window = [2, 1]\n"), "compare.1.window", "t0 < t1");
  expect_error(write(head() + cmp + "colour = 1\n"), "compare.1.colour", "unknown key");
  expect_error(write(head() + cmp + cmp), "compare.2.name", "given twice");
  expect_error(write(head() + "[[compare]]\nname = \"k\"\nseries = \"kinetic_energy\"\nreference = \"bad.csv\"\n"
                              "time_column = \"t\"\nvalue_column = \"v\"\n"),
               "compare.1.reference", "strictly increasing");
  expect_error(write(head() + cmp + "[[checks]]\nquantity = \"compare\"\nmetric = \"q.rms\"\nmax = 1\n"),
               "checks.1.metric", "[[compare]] name (k)");
  expect_error(write(head() + cmp + "[[checks]]\nquantity = \"compare\"\nmetric = \"k.median\"\nmax = 1\n"),
               "checks.1.metric", "unknown field 'median'");
  expect_error(write(head() + cmp + "[[checks]]\nquantity = \"compare\"\nmetric = \"k.arrival\"\nmax = 1\n"),
               "checks.1.metric", "needs an arrival threshold");
  expect_error(write(head() + "[[compare]]\nname = \"k\"\nseries = \"kinetic\"\nreference = \"ref.csv\"\n"
                              "time_column = \"t\"\nvalue_column = \"v\"\n"),
               "compare.1.series", "unknown series 'kinetic'", true);
}
