// Wiring shared by the fvpm executable and the Python module: a case file (plus overrides)
// becomes a Case, a TransportCorrection, solver options and run settings; every key is
// validated before anything is written. Also the per-output diagnostics written to /series/.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cases/registry.hpp"
#include "solver/config.hpp"
#include "solver/run_driver.hpp"
#include "solver/solver.hpp"

namespace fvpm {

// Process exit statuses of `fvpm run`.
enum ExitStatus : int { kExitOk = 0, kExitError = 1, kExitBadInput = 2, kExitBreakdown = 3 };

// A monitor region (case file [[regions]]): uniformity and correction measures over the particles
// in a box, written to /series/ as <measure>_<name> (README.md, "Case files").
struct MonitorRegion {
  std::string name;
  Vec2 lo, hi;  // solver units
};

// The [time] schedule (end, output_interval, series_interval in solver time units; series_interval
// <= output_interval, e.g. pressure sensors between snapshots) and the [output] choices.
struct RunSettings : RunSchedule {
  bool snapshots = true;  // write particle fields at every output (else first and last only)
  std::vector<MonitorRegion> regions;
};

struct Simulation {
  std::string case_file;
  Config config;
  std::unique_ptr<FlowCase> flow_case;  // the solver's Case and the harness's Observables
  std::unique_ptr<Solver> solver;
  RunSettings settings;
  std::string correction_type;
};

// Upper limits of the schedule: more outputs (time.output_interval) or /series/ rows
// (time.series_interval) than these are refused as bad input (the file would not be usable).
inline constexpr double kMaxOutputs = 1.0e6;
inline constexpr double kMaxSeriesRows = 1.0e8;
// Outputs (including the initial one and an end time off the interval) and /series/ rows of a
// run from t = 0 to the end of the schedule.
double scheduled_outputs(const RunSchedule& s);
double scheduled_series_rows(const RunSchedule& s);

// Throws ConfigError for any bad input (file, key, reason), including a schedule over the limits
// above and a run that cannot fit in the available memory (app/memory_estimate.hpp), refused
// before the particles are allocated.
Simulation load_simulation(const std::string& case_file, const std::vector<std::string>& overrides);
Simulation load_simulation_from_string(const std::string& text, const std::string& source_name,
                                       const std::vector<std::string>& overrides);

// Largest distance from a concave wall corner to its nearest particle, in units of R (< 1: covered).
double corner_coverage(const Solver& s);

// Scalars for /series/ at the current state (call Solver::refresh() first): conservation and
// solver diagnostics, the comparisons of the case's probe lines with their reference profiles, the
// free-surface sensors, gauges and front probes, the uniformity metrics, the monitor regions, and
// the errors against the exact solution (README.md, "Output").
using SeriesRow = std::vector<std::pair<std::string, double>>;
SeriesRow output_series(Simulation& sim);

}  // namespace fvpm
