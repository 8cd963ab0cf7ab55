// `fvpm run`: run a case to its end time, writing one HDF5 file (schema in README.md); `fvpm resume`.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace fvpm {

struct RunCommand {
  std::string case_file;
  std::vector<std::string> overrides;
  std::string out;  // default: <case file stem>.h5 in the working directory
  bool quiet = false;
  // Print the particle count, the memory estimate, the steps and the outputs; run and write nothing.
  bool dry_run = false;
};

// Returns the process exit status (app/simulation.hpp, ExitStatus). Under mpirun with more than one
// rank: run_distributed() (app/run_distributed.hpp).
int run_command(const RunCommand& cmd);

struct Simulation;
// The part of run_command after the case is loaded: the dry run, or the output lock, the run file
// and the run. ready(status) is called once the run file exists (kExitOk) or with the status of
// the failure to create it; the run goes on only if it returns true (a distributed run agrees
// there on whether every rank can start).
int run_loaded(Simulation& sim, const RunCommand& cmd, const std::function<bool(int)>& ready);

// `fvpm resume FILE.h5`: continue a run in its own file from its last snapshot (a completed run to
// a later time.end, or a run that was killed). Only time.end may be overridden. Outputs written
// after the last snapshot are discarded; the continuation is bit-identical to an uninterrupted
// run when the file has schema version 2 or 3 and the resume point is an output time.
struct ResumeCommand {
  std::string file;
  std::vector<std::string> overrides;
  bool quiet = false;
};
// Under mpirun with more than one rank: resume_distributed() (app/run_distributed.hpp).
int resume_command(const ResumeCommand& cmd);

// What differs between the ranks of a resume (the defaults: a serial resume). Every rank reads the
// file and restores the whole state (replicated); the root takes the lock, prints and writes.
struct ResumeRanks {
  bool root = true;
  // Collective: the largest of the ranks' statuses (each rank learns whether all can go on).
  std::function<int(int)> agree = [](int status) { return status; };
  // After restore(): why the run cannot go on on these ranks ("" if it can; exit 2).
  std::function<std::string(Simulation&)> refusal = [](Simulation&) { return std::string(); };
  // Collective, once every rank passed refusal(): spread the restored solver over the ranks.
  std::function<void(Simulation&)> distribute = [](Simulation&) {};
  // A runtime error on the root while the others run (they wait in a collective): end them all.
  std::function<void(int)> abort = [](int) {};
  // Collective, on every rank after the run (also a breakdown): the run took `wall` seconds.
  std::function<void(const Simulation&, double)> ran = [](const Simulation&, double) {};
};
int resume_on_ranks(const ResumeCommand& cmd, const ResumeRanks& ranks);

// Seconds as HH:MM:SS ("--:--:--" if unknown): the progress lines of fvpm run and fvpm study.
std::string hms(double seconds);

// `fvpm bench`: Taylor-Green throughput at the given resolutions.
int bench_command(const std::vector<int>& sizes, int steps, const std::string& correction);

}  // namespace fvpm
