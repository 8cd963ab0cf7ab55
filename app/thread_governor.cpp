#include "app/thread_governor.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

namespace fvpm {

namespace {
constexpr double kIntervalSeconds = 1.0;  // measuring interval
constexpr double kProbeSeconds = 30.0;    // time between tries of the full thread count
// Lower the count when the cores used fall this far below it: a lone two-thread run uses about
// 1.9 cores (its serial parts), two two-thread runs on two cores about 1.0 each.
constexpr double kShortfall = 0.5;

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
}  // namespace

ThreadGovernor::ThreadGovernor() {
  const char* env = std::getenv("OMP_NUM_THREADS");
  if (env && *env) return;  // the user's count is kept
  max_ = current_ = omp_get_max_threads();
  last_probe_ = Clock::now();
  start_interval();
}

void ThreadGovernor::start_interval() {
  wall0_ = Clock::now();
  cpu0_ = process_cpu_seconds();
}

void ThreadGovernor::tick() {
  if (!enabled()) return;
  const Clock::time_point now = Clock::now();
  const double wall = std::chrono::duration<double>(now - wall0_).count();
  if (wall < kIntervalSeconds) return;
  const double used = (process_cpu_seconds() - cpu0_) / wall;  // cores used in the interval
  int next = current_;
  if (used < current_ - kShortfall) next = std::clamp(static_cast<int>(std::lround(used)), 1, max_);
  else if (current_ < max_ && std::chrono::duration<double>(now - last_probe_).count() > kProbeSeconds) {
    next = max_;  // try the full count for one interval
    last_probe_ = now;
  }
  if (std::getenv("FVPM_TRACE_THREADS")) std::fprintf(stderr, "governor: used %.2f of %d\n", used, current_);
  if (next != current_) {
    current_ = next;
    omp_set_num_threads(current_);
  }
  start_interval();
}

}  // namespace fvpm
