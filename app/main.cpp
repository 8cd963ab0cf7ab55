// fvpm: command-line front end. See `fvpm --help` and README.md.
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "app/run.hpp"
#include "app/simulation.hpp"
#include "app/study.hpp"
#include "cases/registry.hpp"
#include "methods/registry.hpp"

namespace {

const char* kUsage = R"(fvpm - finite volume particle method with particle transport velocity corrections

Usage:
  fvpm run CASE.toml [--set section.key=value ...] [--out FILE.h5] [--quiet]
      Run a case. --set overrides any key of the case file (repeatable), e.g.
        --set discretisation.nx=50 --set time.end=0.2 --set correction.type=none
      Output: one HDF5 file (default: CASE.h5 in the working directory).
  fvpm resume RUN.h5 [--set time.end=VALUE] [--quiet]
      Continue a run in its own file from its last snapshot: a completed run to a later
      time.end, or a run that was killed (outputs after its last snapshot are discarded).
      Bit-identical to an uninterrupted run. Only time.end may be changed.
  fvpm study STUDY.toml [--out DIR] [--jobs N] [--no-figures] [--dry-run] [--reuse]
      Run a study (a sweep of runs of one case, README.md "Studies"): each run is a separate
      `fvpm run` process (at most N at a time, default 1) writing DIR/runs/NAME.h5; then
      DIR/report.md, metrics.json, CSV tables and PNG figures. Default DIR: study_<name>.
      --dry-run validates the study file and lists the runs; --reuse keeps runs whose
      DIR/runs/NAME.h5 ended with the same case parameters (resume, or re-report new checks). Exit 0 if every tolerance
      check passed, 4 if one failed, 2 for a bad study file (nothing run).
  fvpm cases          List the case types.
  fvpm methods        List the transport velocity corrections (correction.type).
  fvpm bench [--sizes 50,100,200] [--steps N] [--correction TYPE]
      Taylor-Green throughput: seconds per step, particle-steps per second and the
      split between geometry, fluxes and correction. Threads: OMP_NUM_THREADS.
  fvpm --help | --version

Exit status: 0 success, 1 runtime error, 2 bad input (nothing written),
             3 run stopped by a breakdown (outputs so far kept), 4 a study check failed.
)";

int usage_error(const std::string& msg) {
  std::cerr << "fvpm: error: " << msg << "\n(see fvpm --help)\n";
  return fvpm::kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << kUsage;
    return fvpm::kExitBadInput;
  }
  const std::string cmd = args[0];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (cmd == "--version") {
    std::cout << "fvpm " << FVPM_VERSION << "\n";
    return 0;
  }
  if (cmd == "cases") {
    for (const auto& c : fvpm::cases().all()) std::printf("%-28s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  if (cmd == "methods") {
    for (const auto& c : fvpm::corrections().all()) std::printf("%-10s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  if (cmd == "run") {
    fvpm::RunCommand rc;
    for (std::size_t k = 1; k < args.size(); ++k) {
      const std::string& a = args[k];
      if (a == "--set") {
        if (++k >= args.size()) return usage_error("--set needs section.key=value");
        rc.overrides.push_back(args[k]);
      } else if (a.rfind("--set=", 0) == 0) {
        rc.overrides.push_back(a.substr(6));
      } else if (a == "--out") {
        if (++k >= args.size()) return usage_error("--out needs a file name");
        rc.out = args[k];
      } else if (a == "--quiet") {
        rc.quiet = true;
      } else if (!a.empty() && a[0] == '-') {
        return usage_error("unknown option '" + a + "'");
      } else if (rc.case_file.empty()) {
        rc.case_file = a;
      } else {
        return usage_error("more than one case file given ('" + rc.case_file + "', '" + a + "')");
      }
    }
    if (rc.case_file.empty()) return usage_error("run needs a case file");
    return fvpm::run_command(rc);
  }
  if (cmd == "resume") {
    fvpm::ResumeCommand rc;
    for (std::size_t k = 1; k < args.size(); ++k) {
      const std::string& a = args[k];
      if (a == "--set") {
        if (++k >= args.size()) return usage_error("--set needs time.end=value");
        rc.overrides.push_back(args[k]);
      } else if (a.rfind("--set=", 0) == 0) {
        rc.overrides.push_back(a.substr(6));
      } else if (a == "--quiet") {
        rc.quiet = true;
      } else if (!a.empty() && a[0] == '-') {
        return usage_error("unknown resume option '" + a + "'");
      } else if (rc.file.empty()) {
        rc.file = a;
      } else {
        return usage_error("more than one run file given ('" + rc.file + "', '" + a + "')");
      }
    }
    if (rc.file.empty()) return usage_error("resume needs a run file (.h5)");
    return fvpm::resume_command(rc);
  }
  if (cmd == "study") {
    fvpm::StudyCommand sc;
    for (std::size_t k = 1; k < args.size(); ++k) {
      const std::string& a = args[k];
      if (a == "--out") {
        if (++k >= args.size()) return usage_error("--out needs a folder name");
        sc.out = args[k];
      } else if (a == "--jobs") {
        if (++k >= args.size()) return usage_error("--jobs needs a positive integer");
        char* end = nullptr;
        const long n = std::strtol(args[k].c_str(), &end, 10);
        if (end == args[k].c_str() || *end != '\0' || n < 1 || n > 256)
          return usage_error("--jobs: '" + args[k] + "' is not an integer in [1, 256]");
        sc.jobs = static_cast<int>(n);
      } else if (a == "--no-figures") {
        sc.figures = false;
      } else if (a == "--dry-run") {
        sc.dry_run = true;
      } else if (a == "--reuse") {
        sc.reuse = true;
      } else if (!a.empty() && a[0] == '-') {
        return usage_error("unknown study option '" + a + "'");
      } else if (sc.file.empty()) {
        sc.file = a;
      } else {
        return usage_error("more than one study file given ('" + sc.file + "', '" + a + "')");
      }
    }
    if (sc.file.empty()) return usage_error("study needs a study file");
    return fvpm::study_command(sc);
  }
  if (cmd == "bench") {
    std::vector<int> sizes{50, 100, 200};
    int steps = 10;
    std::string corr = "none";
    for (std::size_t k = 1; k < args.size(); ++k) {
      const std::string& a = args[k];
      if (a == "--sizes" && k + 1 < args.size()) {
        sizes.clear();
        std::stringstream ss(args[++k]);
        std::string item;
        while (std::getline(ss, item, ',')) {
          const int n = std::atoi(item.c_str());
          if (n <= 0) return usage_error("--sizes: '" + item + "' is not a positive integer");
          sizes.push_back(n);
        }
      } else if (a == "--steps" && k + 1 < args.size()) {
        steps = std::atoi(args[++k].c_str());
        if (steps <= 0) return usage_error("--steps must be a positive integer");
      } else if (a == "--correction" && k + 1 < args.size()) {
        corr = args[++k];
      } else {
        return usage_error("unknown bench option '" + a + "'");
      }
    }
    std::printf("threads: %d\n", omp_get_max_threads());
    return fvpm::bench_command(sizes, steps, corr);
  }
  return usage_error("unknown command '" + cmd + "'");
}
