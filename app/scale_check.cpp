#include "app/scale_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace fvpm {

namespace {

// Products of a few scales (rho c0^2 dx, m u^2, ...) must stay finite: a scale whose square
// leaves [kTiny, kHuge] is refused.
constexpr double kHuge = 1e100;
constexpr double kTiny = 1e-100;

// The number among the keys read that lies farthest from 1 (in decades): the likely cause of a
// bad derived scale. "physics" if no number was read.
std::string most_extreme_key(const Config& cfg) {
  std::string best = "physics";
  double decades = -1.0;
  for (const std::string& key : cfg.used_keys("")) {
    if (!cfg.has(key)) continue;
    std::vector<double> values;
    try {  // a number, an array of numbers (a velocity) or of arrays of numbers (vertices)
      values = {cfg.get_double(key)};
    } catch (const ConfigError&) {
      try {
        values = cfg.get_double_array(key);
      } catch (const ConfigError&) {
        try {
          for (const auto& row : cfg.get_double_matrix(key)) values.insert(values.end(), row.begin(), row.end());
        } catch (const ConfigError&) {
          continue;  // a string, a boolean, ...
        }
      }
    }
    for (double v : values) {
      if (v == 0.0) continue;
      const double d = std::abs(std::log10(std::abs(v)));
      if (d > decades) {
        decades = d;
        best = key;
      }
    }
  }
  return best;
}

}  // namespace

void check_scales(const Config& cfg, const Case& c, const RunSchedule& schedule) {
  const Tait eos = c.eos();
  const double dx = c.dx();
  // (name, value, may be zero)
  std::vector<std::pair<std::string, double>> positive = {
      {"particle spacing dx", dx},          {"smoothing length h", c.smoothing_length()},
      {"particle volume dx^2", dx * dx},    {"reference length", c.reference_length()},
      {"reference velocity", c.reference_velocity()}, {"time scale", c.time_scale()},
      {"density rho0", eos.rho0},           {"sound speed c0", eos.c0},
      {"pressure scale rho0 c0^2", eos.B()}, {"particle mass rho0 dx^2", eos.rho0 * dx * dx},
      {"time step scale dx / c0", dx / eos.c0}};
  std::vector<std::pair<std::string, double>> finite = {
      {"viscosity", c.viscosity()},
      {"body force", c.max_body_force()},
      {"background pressure", eos.p_background},
      {"end time", schedule.end}};
  const Domain d = c.domain();
  for (int k = 0; k < 2; ++k)
    if (d.periodic[k]) positive.push_back({"periodic length", d.period(k)});
  for (const WallSegment& s : d.segments) {
    const WallProperties w = c.wall(s.wall);
    for (const Vec2& v : {w.velocity, w.translation_velocity}) {
      finite.push_back({"wall velocity", v.x()});
      finite.push_back({"wall velocity", v.y()});
    }
    finite.push_back({"wall vertex coordinate", s.a.x()});
    finite.push_back({"wall vertex coordinate", s.a.y()});
    finite.push_back({"wall vertex coordinate", s.b.x()});
    finite.push_back({"wall vertex coordinate", s.b.y()});
  }
  auto fail = [&](const std::string& what, double v) {
    cfg.fail(most_extreme_key(cfg), fmt::format("gives a {} of {:g}: the case's scales are out of the range of "
                                                "double precision (every derived scale must lie within a factor 1e100 of 1)",
                                                what, v));
  };
  for (const auto& [what, v] : positive)
    if (!std::isfinite(v) || !(v > 0.0) || v * v > kHuge * kHuge || v * v < kTiny * kTiny) fail(what, v);
  for (const auto& [what, v] : finite)
    if (!std::isfinite(v) || v * v > kHuge * kHuge) fail(what, v);

  // The run driver counts times within kScheduleTolerance max(1, end) of a scheduled time as that
  // time; an interval below it could never be passed (RunDriver::catch_up would loop forever).
  const double eps = kScheduleTolerance * std::max(1.0, schedule.end);
  const double ts = c.time_scale();
  if (!(schedule.output_interval > 1e3 * eps))
    cfg.fail("time.output_interval", fmt::format("is {:g} in solver time (time unit {:g}), below the schedule's "
                                                 "resolution {:g}",
                                                 schedule.output_interval, ts, 1e3 * eps));
  if (!(schedule.series_interval > 1e3 * eps))
    cfg.fail("time.series_interval", fmt::format("is {:g} in solver time (time unit {:g}), below the schedule's "
                                                 "resolution {:g}",
                                                 schedule.series_interval, ts, 1e3 * eps));
}

}  // namespace fvpm
