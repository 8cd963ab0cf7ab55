// Threads from the free cores: the OpenMP thread count of a run adapts to the cores it gets.
//
// Two runs that share the cores with two threads each are slow even with passive waiting
// (app/omp_wait_policy.cpp): every barrier waits for a thread that is descheduled in favour of
// the other run's, and a stage has several barriers. The governor measures, over intervals of
// about a second, how many cores the process actually used (process CPU time / wall time): when
// that falls well below the thread count, it lowers the count to the cores it got; now and then it
// tries the full count again and keeps it if the cores were there. The results do not depend on
// the thread count (bit for bit, tested), so this changes only the speed.
//
// It acts only when the user has not set OMP_NUM_THREADS (an explicit count is kept as given).
// FVPM_TRACE_THREADS=1 prints every interval's measurement to stderr. docs/results.md, "Sharing
// the cores", has the measurements.
#pragma once

#include <chrono>

namespace fvpm {

class ThreadGovernor {
 public:
  // Reads OMP_NUM_THREADS and the current thread count; enabled() is false when the variable is
  // set or only one thread is available.
  ThreadGovernor();
  bool enabled() const { return max_ > 1; }
  // Call after every step: cheap (a clock read) except at the end of an interval.
  void tick();
  int threads() const { return current_; }

 private:
  using Clock = std::chrono::steady_clock;
  void start_interval();
  int max_ = 1, current_ = 1;
  Clock::time_point wall0_, last_probe_;
  double cpu0_ = 0.0;
};

}  // namespace fvpm
