// Study files (`fvpm study FILE.toml`): which case, which fixed overrides, which sweep, which
// metrics, which convergence fit and which tolerance checks. Format: README.md, "Studies".
// parse_study_file() validates the file strictly (unknown keys, wrong types, empty or mixed sweeps,
// unknown check quantities, missing case or tolerance files) and throws ConfigError naming the
// study file, the key and the reason. Case keys themselves are validated by validate_study_runs().
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "verification/series_compare.hpp"
#include "verification/series_stats.hpp"

namespace fvpm {

struct SweepAxis {
  std::string key;                  // case key, e.g. "correction.type"
  std::vector<std::string> values;  // TOML literals as passed to --set, e.g. "\"oger\"", "100"
  std::vector<std::string> labels;  // display form, e.g. "oger", "100"
  bool numeric = false;             // all values are numbers
};

// A [linked] key: a case key whose value moves with a sweep axis instead of being swept itself
// (e.g. the Mach number ∝ Δx). values[k] is used in every run with the k-th value of `with`.
struct LinkedKey {
  std::string key;                  // case key, e.g. "physics.mach"
  std::string with;                 // the sweep key it follows, e.g. "discretisation.nx"
  std::vector<std::string> values;  // TOML literals, one per value of `with`
  std::vector<std::string> labels;  // display form
};

struct StudyCheck {
  std::string name;      // display name (default: generated from quantity and metric)
  std::string quantity;  // final | max | min | mean | order | status | failure_time | wall_time | compare | derived
  std::string metric;    // /series/ name for final/max/min/mean/order; "<comparison>.<field>" for compare;
                         // a [[derived]] name for derived
  std::vector<std::pair<std::string, std::vector<std::string>>> runs;  // sweep key -> accepted labels
  std::string band;      // tolerance band name (tolerances file), or empty with min/max inline
  std::optional<double> min, max;
  std::string expect;    // status checks: "completed" or "failed"
};

// A /series/ history against a reference CSV column ([[compare]]; verification/series_compare.hpp).
// The run's history is scaled to the reference's units first: time by time_unit, values by
// value_unit, with L, g, rho the run's root attributes reference_length, gravity, density.
struct StudyComparison {
  std::string name;         // unique; check metrics are "<name>.<field>" (kCompareFields)
  std::string series;       // /series/ name
  std::string reference;    // resolved CSV path
  std::string reference_given;  // as written in the study file
  std::string time_column, value_column;
  std::string band_low, band_high;  // optional band curves (both or neither)
  std::string time_unit = "case";   // solver | case | sqrt(L/g) | sqrt(L/(2g))
  std::string value_unit = "1";     // 1 | L | rho g L
  double t0 = -HUGE_VAL, t1 = HUGE_VAL;  // window, reference time units
  std::optional<double> arrival;    // threshold (reference value units) for arrival times
  // First impact (verification/series_compare.hpp, first_impact): the wet threshold (reference value
  // units) and the length of the impact window after contact (reference time units); both or neither.
  std::optional<double> wet, impact_duration;
  std::string label;                // display name of the reference (default: the column)
  // The reference columns, read and validated once when the study file is parsed.
  TimeSeries ref, ref_low, ref_high;  // ref_low/ref_high empty without a band
};

// Fields of a comparison a check can use ("p2.band_fraction"): those of SeriesComparison (t_begin and
// t_end NaN without overlap) plus
// peak_ratio = peak / ref_peak, peak_delay = peak_time − ref_peak_time and, with an arrival
// threshold, arrival, ref_arrival and arrival_delay = arrival − ref_arrival; with wet and
// impact_duration, from first_impact of the run and of the reference each over the window:
// contact, ref_contact, impact_peak, impact_peak_time, ref_impact_peak, ref_impact_peak_time,
// impact_peak_ratio = impact_peak / ref_impact_peak and dry_fraction (of the run).
const std::vector<std::string>& compare_fields();

// A [[derived]] metric: one number per run from a /series/ history, in case time units — either
// the ratio of its values at two times (ratio = [ta, tb]: value(ta) / value(tb), interpolated
// linearly) or a reduction (final | max | min | mean) over the outputs in a time window.
// Checks use it with quantity = "derived", metric = its name.
struct StudyDerived {
  std::string name, series;
  std::optional<std::pair<double, double>> ratio;  // (ta, tb)
  Reduction reduction = Reduction::Min;            // without ratio
  double t0 = -HUGE_VAL, t1 = HUGE_VAL;            // window, without ratio
  double reached() const;  // the time the run must reach for the metric to be complete
};

struct StudyConvergence {
  bool enabled = false;
  std::vector<std::string> errors;  // /series/ errors at the final output
  std::string resolution;           // sweep key that refines the discretisation
  std::vector<double> reference_slopes{1.0, 2.0};
};

struct StudyRun {
  std::string name;                                         // file-name safe, unique
  std::vector<std::string> overrides;                       // "key=value" for fvpm run --set
  std::vector<std::pair<std::string, std::string>> params;  // sweep key -> label
  std::string param(const std::string& key) const;          // label of a sweep key ("" if none)
};

struct StudySpec {
  std::string file;        // the study file as given
  std::string name, description;
  std::string case_file;   // resolved path
  std::string tolerances;  // resolved path, empty if none
  std::vector<std::pair<std::string, std::string>> set;  // key -> TOML literal
  std::vector<std::pair<std::string, std::string>> set_labels;  // key -> display form
  std::vector<SweepAxis> sweep;                          // in file order; the last varies fastest
  std::vector<LinkedKey> linked;                         // keys that move with a sweep axis
  std::vector<std::string> final_metrics, max_metrics, min_metrics, mean_metrics, histories;
  StudyConvergence convergence;
  std::vector<StudyComparison> comparisons;
  std::vector<StudyDerived> derived;
  std::vector<StudyCheck> checks;

  std::vector<StudyRun> runs() const;  // Cartesian product of the sweep (plus the linked keys' values)
  const SweepAxis* axis(const std::string& key) const;
};

StudySpec parse_study_file(const std::string& path);

// Loads every run's case configuration (nothing is run) so that a bad case key or value is reported
// before anything starts, and checks the metric names against the /series/ the case writes.
// Throws ConfigError naming the study file and the [set]/[sweep]/[metrics] key at fault.
void validate_study_runs(const StudySpec& spec);

}  // namespace fvpm
