// The case's derived scales must be representable: each key passes its own range check, but a
// value such as physics.gravity = 1e308 still makes c0^2 overflow, and a length of 1e300 makes the
// particle volume dx^2 overflow; the run would then crash, hang (a schedule finer than its own
// tolerance) or produce nan at once. Checked before anything is allocated or written.
#pragma once

#include "solver/case.hpp"
#include "solver/config.hpp"
#include "solver/run_driver.hpp"

namespace fvpm {

// Throws ConfigError naming the most extreme number among the keys read (the likely culprit; the
// reason names the derived quantity) if a scale is not finite, not positive, or under- or
// overflows when squared; and naming time.output_interval or time.series_interval if the
// schedule cannot resolve the interval (shorter than its time tolerance).
void check_scales(const Config& cfg, const Case& c, const RunSchedule& schedule);

}  // namespace fvpm
