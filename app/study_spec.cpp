#include "app/study_spec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "app/simulation.hpp"
#include "solver/config.hpp"
#include "solver/toml_reader.hpp"
#include "verification/reference_data.hpp"
#include "verification/series_compare.hpp"
#include "verification/series_stats.hpp"
#include "verification/tolerances.hpp"

namespace fs = std::filesystem;

namespace fvpm {

namespace {

const std::vector<std::string> kQuantities = {"final", "max", "min", "mean", "order", "order_low", "status",
                                              "failure_time", "wall_time", "compare", "derived"};
const std::vector<std::string> kTimeUnits = {"solver", "case", "sqrt(L/g)", "sqrt(L/(2g))"};
const std::vector<std::string> kValueUnits = {"1", "L", "rho g L"};

// "order": the least-squares order; "order_low": the lower end of its 95 % confidence interval.
bool is_order(const std::string& quantity) { return quantity == "order" || quantity == "order_low"; }

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// TOML literal of a value (for --set) and its display label.
bool literal(const toml::node& n, std::string& lit, std::string& label) {
  if (const auto* s = n.as_string()) {
    label = s->get();
    lit = "\"";
    for (char c : label) {
      if (c == '"' || c == '\\') lit += '\\';
      lit += c;
    }
    lit += "\"";
    return true;
  }
  if (const auto* i = n.as_integer()) {
    lit = label = std::to_string(i->get());
    return true;
  }
  if (const auto* d = n.as_floating_point()) {
    if (!std::isfinite(d->get())) return false;
    lit = fmt::format("{:.17g}", d->get());
    if (lit.find_first_of(".e") == std::string::npos) lit += ".0";
    label = fmt::format("{:g}", d->get());
    return true;
  }
  if (const auto* b = n.as_boolean()) {
    lit = label = b->get() ? "true" : "false";
    return true;
  }
  if (const auto* a = n.as_array()) {
    lit = "[";
    label = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      std::string l, b;
      if (!literal(*a->get(k), l, b)) return false;
      lit += (k ? ", " : "") + l;
      label += (k ? "," : "") + b;
    }
    lit += "]";
    label += "]";
    return true;
  }
  return false;
}

bool is_impact_field(const std::string& f) {
  return f.find("contact") != std::string::npos || f.find("impact") != std::string::npos || f == "dry_fraction";
}


std::string safe_name(const std::string& s) {
  std::string o;
  for (char c : s) o += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '_';
  return o;
}

// Two numbers [a, b] (with `increasing`, a < b), or fails naming the key with `what`.
std::pair<double, double> two_numbers(TomlTable& r, const std::string& key, const char* what, bool increasing) {
  const toml::node* n = r.get(key);
  const toml::array* a = n ? n->as_array() : nullptr;
  std::vector<double> w;
  if (a)
    for (const auto& e : *a)
      if (const auto v = toml_number(e); v && std::isfinite(*v)) w.push_back(*v);  // nan, inf: no time
  if (!a || a->size() != 2 || w.size() != 2 || (increasing && !(w[0] < w[1]))) r.fail(key, what);
  return {w[0], w[1]};
}

std::pair<double, double> parse_window(TomlTable& r, const std::string& key, const char* what) {
  return two_numbers(r, key, what, true);
}

// The `name` of a [[compare]] or [[derived]] entry: a plain name without dots.
std::string plain_name(TomlTable& r) {
  std::string n = r.string("name");
  if (n.empty() || safe_name(n) != n || n.find('.') != std::string::npos)
    r.fail("name", "'" + n + "' is not a plain name (letters, digits, '-', '_')");
  return n;
}

void check_case_key(TomlTable& r, const std::string& key) {
  if (key.empty() || key.front() == '.' || key.back() == '.' || key.find('.') == std::string::npos ||
      key.find("..") != std::string::npos)
    r.fail(key, "expected a dotted case key in quotes, such as \"correction.type\" = ... (unquoted, "
                "a.b = ... is a nested TOML table)");
}

StudyCheck parse_check(const std::string& file, const toml::table& t, const std::string& prefix,
                       const StudySpec& spec) {
  TomlTable r(file, t, prefix);
  StudyCheck c;
  c.quantity = r.string("quantity");
  if (std::find(kQuantities.begin(), kQuantities.end(), c.quantity) == kQuantities.end())
    r.fail("quantity", "unknown value '" + c.quantity + "' (expected one of: " + join(kQuantities) + ")");
  const bool needs_metric =
      parse_reduction(c.quantity) || is_order(c.quantity) || c.quantity == "compare" || c.quantity == "derived";
  c.metric = r.string("metric", "");
  if (needs_metric && c.metric.empty()) r.fail("metric", "missing required key (quantity '" + c.quantity + "')");
  if (!needs_metric && !c.metric.empty()) r.fail("metric", "not used with quantity '" + c.quantity + "'");
  if (is_order(c.quantity)) {
    if (!spec.convergence.enabled) r.fail("quantity", "'" + c.quantity + "' needs a [convergence] table");
    const auto& e = spec.convergence.errors;
    if (std::find(e.begin(), e.end(), c.metric) == e.end())
      r.fail("metric", "'" + c.metric + "' is not one of convergence.errors (" + join(e) + ")");
  }
  if (c.quantity == "compare") {
    const auto dot = c.metric.rfind('.');
    const std::string cmp = dot == std::string::npos ? "" : c.metric.substr(0, dot);
    const std::string field = dot == std::string::npos ? "" : c.metric.substr(dot + 1);
    const auto it = std::find_if(spec.comparisons.begin(), spec.comparisons.end(),
                                 [&](const StudyComparison& x) { return x.name == cmp; });
    if (it == spec.comparisons.end()) {
      std::vector<std::string> names;
      for (const auto& x : spec.comparisons) names.push_back(x.name);
      r.fail("metric", "expected \"<comparison>.<field>\" with a [[compare]] name (" +
                           (names.empty() ? std::string("there are none") : join(names)) + "), got '" + c.metric + "'");
    }
    const auto& f = compare_fields();
    if (std::find(f.begin(), f.end(), field) == f.end())
      r.fail("metric", "unknown field '" + field + "' (expected one of: " + join(f) + ")");
    if (field.find("arrival") != std::string::npos && !it->arrival)
      r.fail("metric", "'" + field + "' needs an arrival threshold in [[compare]] '" + cmp + "'");
    if (is_impact_field(field) && !it->wet)
      r.fail("metric", "'" + field + "' needs wet and impact_duration in [[compare]] '" + cmp + "'");
  }
  if (c.quantity == "derived") {
    const auto it = std::find_if(spec.derived.begin(), spec.derived.end(),
                                 [&](const StudyDerived& x) { return x.name == c.metric; });
    if (it == spec.derived.end()) {
      std::vector<std::string> names;
      for (const auto& x : spec.derived) names.push_back(x.name);
      r.fail("metric", "expected a [[derived]] name (" + (names.empty() ? std::string("there are none") : join(names)) +
                           "), got '" + c.metric + "'");
    }
  }
  c.expect = r.string("expect", "");
  if (c.quantity == "status") {
    if (c.expect != "completed" && c.expect != "failed")
      r.fail("expect", c.expect.empty() ? "missing required key (quantity 'status'): \"completed\" or \"failed\""
                                        : "unknown value '" + c.expect + "' (expected \"completed\" or \"failed\")");
  } else if (!c.expect.empty()) {
    r.fail("expect", "only used with quantity 'status'");
  }
  c.band = r.string("band", "");
  c.min = r.number("min");
  c.max = r.number("max");
  if (c.quantity != "status") {
    if (c.band.empty() && !c.min && !c.max) r.fail("band", "missing: give band = \"name\" or min and/or max");
    if (!c.band.empty() && (c.min || c.max)) r.fail("band", "give either band or min/max, not both");
    if (c.min && c.max && *c.min > *c.max) r.fail("min", "greater than max");
    if (!c.band.empty()) {
      if (spec.tolerances.empty()) r.fail("band", "needs study.tolerances (the tolerance file)");
      const Tolerances tol = Tolerances::from_file(spec.tolerances);
      if (!tol.has(c.band)) r.fail("band", "no band '" + c.band + "' in " + spec.tolerances);
      const Band& b = tol.band(c.band);
      c.min = b.min;
      c.max = b.max;
    }
  } else if (!c.band.empty() || c.min || c.max) {
    r.fail("band", "not used with quantity 'status' (use expect)");
  }
  if (const toml::table* runs = r.table("runs")) {
    for (const auto& [key, node] : in_file_order(*runs)) {
      const SweepAxis* ax = spec.axis(key);
      const std::string full = r.full("runs." + key);
      if (!ax) throw ConfigError(file, full, "not a sweep key");
      if (is_order(c.quantity) && key == spec.convergence.resolution)
        throw ConfigError(file, full, "an order check covers all resolutions; do not filter on the resolution key");
      std::vector<std::string> labels;
      std::vector<const toml::node*> items;
      if (const toml::array* a = node->as_array()) {
        for (const auto& e : *a) items.push_back(&e);
      } else {
        items.push_back(node);
      }
      for (const toml::node* e : items) {
        std::string lit, label;
        if (!literal(*e, lit, label) || e->is_array())
          throw ConfigError(file, full, "expected a sweep value or an array of sweep values");
        if (std::find(ax->labels.begin(), ax->labels.end(), label) == ax->labels.end())
          throw ConfigError(file, full, "'" + label + "' is not among the sweep values (" + join(ax->labels) + ")");
        labels.push_back(label);
      }
      c.runs.emplace_back(key, labels);
    }
  }
  c.name = r.string("name", "");
  if (c.name.empty()) {
    c.name = c.quantity + (c.metric.empty() ? "" : " " + c.metric);
    for (const auto& [k, v] : c.runs) c.name += ", " + k + " = " + join(v, "|");
  }
  r.check_all_used("name, quantity, metric, runs, band, min, max, expect");
  return c;
}

StudyComparison parse_comparison(const std::string& file, const toml::table& t, const std::string& prefix,
                                 const fs::path& dir) {
  TomlTable r(file, t, prefix);
  StudyComparison c;
  c.name = plain_name(r);
  c.series = r.string("series");
  c.reference_given = r.string("reference");
  // Absolute: the figure script reads it from metrics.json, from another working directory.
  c.reference = fs::absolute(dir / c.reference_given).lexically_normal().string();
  c.time_column = r.string("time_column");
  c.value_column = r.string("value_column");
  const std::vector<std::string> band = r.strings("band");
  if (!band.empty() && band.size() != 2) r.fail("band", "expected two column names [lower, upper]");
  if (band.size() == 2) c.band_low = band[0], c.band_high = band[1];
  c.time_unit = r.string("time_unit", "case");
  if (std::find(kTimeUnits.begin(), kTimeUnits.end(), c.time_unit) == kTimeUnits.end())
    r.fail("time_unit", "unknown value '" + c.time_unit + "' (expected one of: " + join(kTimeUnits) + ")");
  c.value_unit = r.string("value_unit", "1");
  if (std::find(kValueUnits.begin(), kValueUnits.end(), c.value_unit) == kValueUnits.end())
    r.fail("value_unit", "unknown value '" + c.value_unit + "' (expected one of: " + join(kValueUnits) + ")");
  if (r.get("window"))
    std::tie(c.t0, c.t1) = parse_window(r, "window", "expected [t0, t1] with t0 < t1 (reference time units)");
  c.arrival = r.number("arrival");
  c.wet = r.number("wet");
  c.impact_duration = r.number("impact_duration");
  if (c.wet.has_value() != c.impact_duration.has_value())
    r.fail(c.wet ? "impact_duration" : "wet", "give both wet and impact_duration (the first-impact metrics) or neither");
  if (c.impact_duration && !(*c.impact_duration > 0)) r.fail("impact_duration", "must be positive");
  c.label = r.string("label", c.value_column);
  r.check_all_used("name, series, reference, time_column, value_column, band, time_unit, value_unit, window, "
                   "arrival, wet, impact_duration, label");
  // The reference must load and have the columns now, not after the runs.
  CsvTable tab;
  try {
    tab = read_csv(c.reference);
  } catch (const std::exception& e) {
    r.fail("reference", e.what());
  }
  for (const auto& [key, col] : {std::pair<std::string, std::string>{"time_column", c.time_column},
                                 {"value_column", c.value_column}, {"band", c.band_low}, {"band", c.band_high}}) {
    if (col.empty()) continue;
    if (!tab.data.count(col)) r.fail(key, "no column '" + col + "' in " + c.reference + " (columns: " + join(tab.columns) + ")");
  }
  try {
    c.ref = TimeSeries{tab.column(c.time_column), tab.column(c.value_column), c.reference + ": " + c.value_column};
    arrival_time(c.ref, 0.0);  // validates the times (strictly increasing, finite)
    if (!c.band_low.empty()) {
      c.ref_low = TimeSeries{c.ref.t, tab.column(c.band_low), c.reference + ": " + c.band_low};
      c.ref_high = TimeSeries{c.ref.t, tab.column(c.band_high), c.reference + ": " + c.band_high};
    }
  } catch (const std::exception& e) {
    r.fail("reference", e.what());
  }
  return c;
}

// Paths in a study file are relative to the study file.
std::string resolve_path(const fs::path& dir, const std::string& p) {
  return fs::path(p).is_absolute() ? p : (dir / p).lexically_normal().string();
}

// [study]: name, description, case and tolerance files.
void parse_study_table(const std::string& path, const toml::table& study, StudySpec& spec) {
  const fs::path dir = fs::path(path).parent_path();
  TomlTable r(path, study, "study");
  spec.name = r.string("name", fs::path(path).stem().string());
  if (spec.name.empty() || safe_name(spec.name) != spec.name)
    r.fail("name", "'" + spec.name + "' is not a plain name (letters, digits, '-', '.', '_')");
  spec.description = r.string("description", "");
  const std::string c = r.string("case");
  spec.case_file = resolve_path(dir, c);
  std::error_code ec;
  if (!fs::is_regular_file(spec.case_file, ec))
    r.fail("case", "case file '" + spec.case_file + "' does not exist (paths are relative to the study file)");
  const std::string t = r.string("tolerances", "");
  if (!t.empty()) {
    spec.tolerances = resolve_path(dir, t);
    if (!fs::is_regular_file(spec.tolerances, ec))
      r.fail("tolerances", "tolerance file '" + spec.tolerances + "' does not exist");
  }
  r.check_all_used("name, description, case, tolerances");
}

// [set]: fixed case keys.
void parse_set(const std::string& path, const toml::table& set, StudySpec& spec) {
  TomlTable r(path, set, "set");
  for (const auto& [key, node] : in_file_order(set)) {
    check_case_key(r, key);
    std::string lit, label;
    if (node->is_table() || !literal(*node, lit, label))
      r.fail(key, std::string("expected a value for the case key (quote dotted keys: \"") + key +
                      "\" = ...), got " + toml_type_name(*node));
    spec.set.emplace_back(key, lit);
    spec.set_labels.emplace_back(key, label);
  }
}

// [sweep]: the axes, each an array of values of one case key.
void parse_sweep(const std::string& path, const toml::table& sweep, StudySpec& spec) {
  TomlTable r(path, sweep, "sweep");
  for (const auto& [key, node] : in_file_order(sweep)) {
    check_case_key(r, key);
    for (const auto& [k, v] : spec.set)
      if (k == key) r.fail(key, "also given in [set]");
    const toml::array* a = node->as_array();
    if (!a) r.fail(key, wrong_type_reason("array of values", *node));
    if (a->empty()) r.fail(key, "empty sweep (give at least one value)");
    SweepAxis ax;
    ax.key = key;
    ax.numeric = true;
    const toml::node_type t0 = a->get(0)->type();
    for (const auto& e : *a) {
      std::string lit, label;
      if (e.is_table() || e.is_array() || !literal(e, lit, label))
        r.fail(key, std::string("bad sweep value: expected strings, numbers or booleans, found ") + toml_type_name(e));
      const bool num = e.is_integer() || e.is_floating_point();
      if (e.type() != t0 && !(num && (t0 == toml::node_type::integer || t0 == toml::node_type::floating_point)))
        r.fail(key, std::string("bad sweep value: mixed types (") + toml_type_name(*a->get(0)) + " and " + toml_type_name(e) + ")");
      if (std::find(ax.labels.begin(), ax.labels.end(), label) != ax.labels.end())
        r.fail(key, "bad sweep value: '" + label + "' given twice");
      ax.numeric = ax.numeric && num;
      ax.values.push_back(lit);
      ax.labels.push_back(label);
    }
    spec.sweep.push_back(std::move(ax));
  }
}

// [linked]: "case.key" = { with = "sweep.key", values = [...] }, one value per value of the sweep key.
void parse_linked(const std::string& path, const toml::table& linked, StudySpec& spec) {
  TomlTable top(path, linked, "linked");
  for (const auto& [key, node] : in_file_order(linked)) {
    check_case_key(top, key);
    for (const auto& [k, v] : spec.set)
      if (k == key) top.fail(key, "also given in [set]");
    if (spec.axis(key)) top.fail(key, "also a [sweep] key");
    const toml::table* t = node->as_table();
    if (!t) top.fail(key, "expected a table { with = \"<sweep key>\", values = [...] }, got " + toml_type_name(*node));
    TomlTable r(path, *t, "linked." + key);
    LinkedKey lk;
    lk.key = key;
    lk.with = r.string("with");
    const SweepAxis* ax = spec.axis(lk.with);
    if (!ax) r.fail("with", "'" + lk.with + "' is not a [sweep] key");
    const toml::node* vn = r.get("values");
    const toml::array* a = vn ? vn->as_array() : nullptr;
    if (!a) r.fail("values", vn ? wrong_type_reason("array of values", *vn) : std::string("missing required key"));
    if (a->size() != ax->values.size())
      r.fail("values", fmt::format("{} value(s) for the {} value(s) of sweep key '{}' (one per sweep value, in order)",
                                   a->size(), ax->values.size(), lk.with));
    for (const auto& e : *a) {
      std::string lit, label;
      if (e.is_table() || e.is_array() || !literal(e, lit, label))
        r.fail("values", std::string("bad value: expected strings, numbers or booleans, found ") + toml_type_name(e));
      lk.values.push_back(lit);
      lk.labels.push_back(label);
    }
    r.check_all_used("with, values");
    spec.linked.push_back(std::move(lk));
  }
}

void parse_metrics(const std::string& path, const toml::table& m, StudySpec& spec) {
  TomlTable r(path, m, "metrics");
  spec.final_metrics = r.strings("final");
  spec.max_metrics = r.strings("max");
  spec.min_metrics = r.strings("min");
  spec.mean_metrics = r.strings("mean");
  spec.histories = r.strings("histories");
  r.check_all_used("final, max, min, mean, histories");
}

void parse_convergence(const std::string& path, const toml::table& c, StudySpec& spec) {
  TomlTable r(path, c, "convergence");
  spec.convergence.enabled = true;
  spec.convergence.errors = r.strings("errors");
  if (spec.convergence.errors.empty()) r.fail("errors", "missing required key (an array of /series/ error names)");
  spec.convergence.resolution = r.string("resolution");
  const SweepAxis* ax = spec.axis(spec.convergence.resolution);
  if (!ax) r.fail("resolution", "'" + spec.convergence.resolution + "' is not a sweep key");
  if (!ax->numeric || ax->values.size() < 2)
    r.fail("resolution", "the sweep of '" + ax->key + "' must have at least two numbers");
  if (const toml::node* n = r.get("reference_slopes")) {
    const toml::array* a = n->as_array();
    if (!a) r.fail("reference_slopes", "expected an array of numbers");
    spec.convergence.reference_slopes.clear();
    for (const auto& e : *a) {
      const auto v = toml_number(e);
      if (!v || !std::isfinite(*v) || *v <= 0) r.fail("reference_slopes", "expected positive numbers");
      spec.convergence.reference_slopes.push_back(*v);
    }
  }
  r.check_all_used("errors, resolution, reference_slopes");
}

// [[compare]] entries (unique names).
void parse_comparisons(const std::string& path, TomlTable& top, const toml::node& n, StudySpec& spec) {
  const fs::path dir = fs::path(path).parent_path();
  const toml::array* a = n.as_array();
  if (!a || !a->is_array_of_tables()) top.fail("compare", "expected an array of tables ([[compare]])");
  for (std::size_t k = 0; k < a->size(); ++k) {
    const std::string prefix = "compare." + std::to_string(k + 1);
    StudyComparison c = parse_comparison(path, *a->get(k)->as_table(), prefix, dir);
    for (const auto& o : spec.comparisons)
      if (o.name == c.name) throw ConfigError(path, prefix + ".name", "'" + c.name + "' given twice");
    spec.comparisons.push_back(std::move(c));
  }
}

StudyDerived parse_derived(const std::string& file, const toml::table& t, const std::string& prefix) {
  TomlTable r(file, t, prefix);
  StudyDerived d;
  d.name = plain_name(r);
  d.series = r.string("series");
  const bool has_ratio = r.get("ratio") != nullptr, has_reduction = r.get("reduction") != nullptr;
  if (has_ratio == has_reduction) r.fail(has_ratio ? "reduction" : "ratio", "give either ratio = [ta, tb] or reduction (with window)");
  if (has_ratio) {
    d.ratio = two_numbers(r, "ratio", "expected [ta, tb] (case time units): value(ta) / value(tb)", false);
    if (r.get("window")) r.fail("window", "not used with ratio");
  } else {
    const std::string red = r.string("reduction");
    const auto red_parsed = parse_reduction(red);
    if (!red_parsed) r.fail("reduction", "unknown value '" + red + "' (expected one of: final, max, min, mean)");
    d.reduction = *red_parsed;
    if (r.get("window"))
      std::tie(d.t0, d.t1) = parse_window(r, "window", "expected [t0, t1] with t0 < t1 (case time units)");
  }
  r.check_all_used("name, series, ratio, reduction, window");
  return d;
}

void parse_derived_list(const std::string& path, TomlTable& top, const toml::node& n, StudySpec& spec) {
  const toml::array* a = n.as_array();
  if (!a || !a->is_array_of_tables()) top.fail("derived", "expected an array of tables ([[derived]])");
  for (std::size_t k = 0; k < a->size(); ++k) {
    const std::string prefix = "derived." + std::to_string(k + 1);
    StudyDerived d = parse_derived(path, *a->get(k)->as_table(), prefix);
    for (const auto& o : spec.derived)
      if (o.name == d.name) throw ConfigError(path, prefix + ".name", "'" + d.name + "' given twice");
    spec.derived.push_back(std::move(d));
  }
}

void parse_checks(const std::string& path, TomlTable& top, const toml::node& n, StudySpec& spec) {
  const toml::array* a = n.as_array();
  if (!a || !a->is_array_of_tables()) top.fail("checks", "expected an array of tables ([[checks]])");
  for (std::size_t k = 0; k < a->size(); ++k)
    spec.checks.push_back(parse_check(path, *a->get(k)->as_table(), "checks." + std::to_string(k + 1), spec));
}

}  // namespace

const std::vector<std::string>& compare_fields() {
  static const std::vector<std::string> f = {"t_begin",    "t_end",
                                             "rms",        "max",           "peak",          "peak_time",
                                             "ref_peak",   "ref_peak_time", "peak_ratio",    "peak_delay",
                                             "band_fraction", "samples",    "arrival",       "ref_arrival",
                                             "arrival_delay", "contact",    "ref_contact",   "impact_peak",
                                             "impact_peak_time", "ref_impact_peak", "ref_impact_peak_time",
                                             "impact_peak_ratio", "dry_fraction"};
  return f;
}

double StudyDerived::reached() const {
  if (ratio) return std::max(ratio->first, ratio->second);
  // A final value needs the end of the window only if the window has one.
  return std::isfinite(t1) ? t1 : -HUGE_VAL;
}

std::string StudyRun::param(const std::string& key) const {
  for (const auto& [k, v] : params)
    if (k == key) return v;
  return "";
}

const SweepAxis* StudySpec::axis(const std::string& key) const {
  for (const auto& a : sweep)
    if (a.key == key) return &a;
  return nullptr;
}

std::vector<StudyRun> StudySpec::runs() const {
  std::vector<StudyRun> out;
  std::vector<std::size_t> idx(sweep.size(), 0);
  std::set<std::string> names;
  for (;;) {
    StudyRun r;
    for (const auto& [k, v] : set) r.overrides.push_back(k + "=" + v);
    std::string name;
    for (std::size_t a = 0; a < sweep.size(); ++a) {
      const SweepAxis& ax = sweep[a];
      r.overrides.push_back(ax.key + "=" + ax.values[idx[a]]);
      r.params.emplace_back(ax.key, ax.labels[idx[a]]);
      // Linked keys are overrides, not params: they do not name runs or form convergence groups.
      for (const auto& lk : linked)
        if (lk.with == ax.key) r.overrides.push_back(lk.key + "=" + lk.values[idx[a]]);
      const std::string shortkey = ax.key.substr(ax.key.rfind('.') + 1);
      const std::string part = ax.numeric ? shortkey + ax.labels[idx[a]] : ax.labels[idx[a]];
      if (!name.empty()) name += '_';
      name += safe_name(part);
    }
    if (name.empty()) name = "run";
    if (names.count(name)) {
      name += '_';
      name += std::to_string(out.size());
    }
    names.insert(name);
    r.name = name;
    out.push_back(std::move(r));
    // Odometer: the last axis varies fastest.
    std::size_t a = sweep.size();
    while (a > 0) {
      --a;
      if (++idx[a] < sweep[a].values.size()) break;
      idx[a] = 0;
      if (a == 0) return out;
    }
    if (sweep.empty()) return out;
  }
}

StudySpec parse_study_file(const std::string& path) {
  const toml::table doc = parse_toml_file(path);
  StudySpec spec;
  spec.file = path;
  TomlTable top(path, doc, "");
  const toml::table* study = top.table("study");
  if (!study) top.fail("study", "missing required table [study]");
  parse_study_table(path, *study, spec);
  if (const toml::table* set = top.table("set")) parse_set(path, *set, spec);
  if (const toml::table* sweep = top.table("sweep")) parse_sweep(path, *sweep, spec);
  if (const toml::table* l = top.table("linked")) parse_linked(path, *l, spec);
  if (const toml::table* m = top.table("metrics")) parse_metrics(path, *m, spec);
  if (const toml::table* c = top.table("convergence")) parse_convergence(path, *c, spec);
  if (const toml::node* n = top.get("compare")) parse_comparisons(path, top, *n, spec);
  if (const toml::node* n = top.get("derived")) parse_derived_list(path, top, *n, spec);
  if (const toml::node* n = top.get("checks")) parse_checks(path, top, *n, spec);
  top.check_all_used("study, set, sweep, linked, metrics, convergence, compare, derived, checks");
  return spec;
}

void validate_study_runs(const StudySpec& spec) {
  const auto runs = spec.runs();
  std::vector<std::string> names;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    try {
      Simulation sim = load_simulation(spec.case_file, runs[k].overrides);
      if (k == 0) {
        sim.solver->refresh();
        for (const auto& [name, v] : output_series(sim)) names.push_back(name);
      }
    } catch (const ConfigError& e) {
      std::string where = "study.case";
      for (const auto& [key, v] : spec.set)
        if (key == e.key()) where = "set." + key;
      for (const auto& ax : spec.sweep)
        if (ax.key == e.key()) where = "sweep." + ax.key;
      for (const auto& lk : spec.linked)
        if (lk.key == e.key()) where = "linked." + lk.key;
      throw ConfigError(spec.file, where, "run '" + runs[k].name + "': " + e.what());
    }
  }
  auto check = [&](const std::vector<std::string>& list, const std::string& key) {
    for (const auto& m : list)
      if (std::find(names.begin(), names.end(), m) == names.end())
        throw ConfigError(spec.file, key, "unknown series '" + m + "' (this case writes: " + join(names) + ")");
  };
  check(spec.final_metrics, "metrics.final");
  check(spec.max_metrics, "metrics.max");
  check(spec.min_metrics, "metrics.min");
  check(spec.mean_metrics, "metrics.mean");
  check(spec.histories, "metrics.histories");
  check(spec.convergence.errors, "convergence.errors");
  for (std::size_t k = 0; k < spec.comparisons.size(); ++k)
    check({spec.comparisons[k].series}, "compare." + std::to_string(k + 1) + ".series");
  for (std::size_t k = 0; k < spec.derived.size(); ++k)
    check({spec.derived[k].series}, "derived." + std::to_string(k + 1) + ".series");
  for (std::size_t k = 0; k < spec.checks.size(); ++k)
    if (!spec.checks[k].metric.empty() && spec.checks[k].quantity != "compare" && spec.checks[k].quantity != "derived")
      check({spec.checks[k].metric}, "checks." + std::to_string(k + 1) + ".metric");
}

}  // namespace fvpm
