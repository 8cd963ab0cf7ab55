// Threads from the free cores (app/thread_governor.hpp): the decision of one measuring interval and
// the governor's hands-off rule for an explicit OMP_NUM_THREADS.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "app/thread_governor.hpp"

TEST(ThreadGovernor, LowersTheCountToTheCoresARunGets) {
  // Two 2-thread runs on 2 cores use about 1.0 core each; a lone run about 1.9 (its serial parts).
  EXPECT_EQ(fvpm::governed_threads(1.02, 2, 2, false), 1);
  EXPECT_EQ(fvpm::governed_threads(1.45, 2, 2, false), 1);
  EXPECT_EQ(fvpm::governed_threads(1.90, 2, 2, false), 2);
  EXPECT_EQ(fvpm::governed_threads(1.55, 2, 2, false), 2);  // within half a core of the count
  EXPECT_EQ(fvpm::governed_threads(2.6, 8, 8, false), 3);
  EXPECT_EQ(fvpm::governed_threads(0.1, 4, 4, false), 1);   // never below one thread
}

TEST(ThreadGovernor, ProbesTheFullCountOnlyWhenDue) {
  EXPECT_EQ(fvpm::governed_threads(0.98, 1, 2, false), 1);
  EXPECT_EQ(fvpm::governed_threads(0.98, 1, 2, true), 2);
  EXPECT_EQ(fvpm::governed_threads(1.9, 2, 2, true), 2);  // already at the full count
  // The probe's interval: if the cores are still taken, the count goes down again.
  EXPECT_EQ(fvpm::governed_threads(1.05, 2, 2, false), 1);
}

TEST(ThreadGovernor, KeepsAnExplicitThreadCount) {
  const char* old = std::getenv("OMP_NUM_THREADS");
  const std::string saved = old ? old : "";
  setenv("OMP_NUM_THREADS", "2", 1);
  EXPECT_FALSE(fvpm::ThreadGovernor().enabled());
  if (old) setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else unsetenv("OMP_NUM_THREADS");
}
