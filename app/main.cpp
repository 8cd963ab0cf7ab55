// fvpm: command-line front end (CLI11). See `fvpm --help`, `fvpm COMMAND --help` and README.md.
#include <omp.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "app/bench_distributed.hpp"
#include "app/case_files.hpp"
#include "app/export_command.hpp"
#include "app/run.hpp"
#include "app/run_distributed.hpp"
#include "app/simulation.hpp"
#include "app/study.hpp"
#include "cases/registry.hpp"
#include "methods/registry.hpp"

namespace {

constexpr int kMaxStudyJobs = 256;  // --jobs upper bound (runs at a time)
constexpr int kMaxStudyRanks = 65536;  // --ranks upper bound (MPI ranks per run)

const char* const kDescription =
    "fvpm - finite volume particle method with particle transport velocity corrections";

const char* const kExitStatus =
    "Exit status: 0 success, 1 runtime error, 2 bad input (nothing written),\n"
    "             3 run stopped by a breakdown (outputs so far kept), 4 a study check failed.";

const char* const kUsage = R"(Usage:
  fvpm run CASE.toml [--set section.key=value ...] [--out FILE.h5] [--quiet] [--dry-run]
  fvpm resume RUN.h5 [--set time.end=VALUE] [--quiet]
  fvpm export RUN.h5 [--out FILE.xdmf] [--quiet]
  fvpm study STUDY.toml [--out DIR] [--jobs N] [--ranks R [--oversubscribe]] [--no-figures] [--dry-run] [--reuse]
  fvpm cases [--files] | methods
  fvpm bench [--sizes 50,100,200] [--steps N] [--correction TYPE] [--ranks R [--halo auto|wide|narrow|2]]
  fvpm COMMAND --help
)";

// What a command line asks for: the selected command and its options.
struct Request {
  fvpm::RunCommand run;
  fvpm::ResumeCommand resume;
  fvpm::StudyCommand study;
  fvpm::ExportCommand export_xdmf;
  std::vector<std::string> files;  // positional arguments of run, resume or study
  std::vector<int> bench_sizes{50, 100, 200};
  int bench_steps = 10;
  std::string bench_correction = "none";
  int bench_ranks = 0;  // --ranks (0: not given)
  std::string bench_halo = "auto";  // --halo
  bool case_files = false;  // fvpm cases --files
};

int usage_error(const std::string& msg, const std::string& command = "") {
  std::cerr << "fvpm: error: " << msg << "\n(see fvpm " << (command.empty() ? "" : command + " ") << "--help)\n";
  return fvpm::kExitBadInput;
}

// A subcommand: one line for the list of `fvpm --help`, the details and the exit statuses in its own.
CLI::App* subcommand(CLI::App& app, const std::string& name, const std::string& summary,
                     const std::string& details = "") {
  CLI::App* c = app.add_subcommand(name, summary);
  c->footer((details.empty() ? "" : details + "\n\n") + kExitStatus);
  return c;
}

// --set section.key=value, once per occurrence (repeatable, one value each).
void add_overrides(CLI::App& cmd, std::vector<std::string>& overrides, const std::string& what) {
  cmd.add_option("--set", overrides, what)->allow_extra_args(false)->type_name("KEY=VALUE");
}

void add_run(CLI::App& app, Request& r) {
  CLI::App* c = subcommand(app, "run", "Run a case to its end time, writing one HDF5 file.",
                           "--set overrides any key of the case file (repeatable), e.g.\n"
                           "  --set discretisation.nx=50 --set time.end=0.2 --set correction.type=none\n"
                           "Output: one HDF5 file (default: CASE.h5 in the working directory) and its XDMF\n"
                           "description for ParaView beside it (CASE.xdmf).");
  c->add_option("CASE", r.files, "the case file (TOML)")->type_name("CASE.toml");
  add_overrides(*c, r.run.overrides, "override a key of the case file");
  c->add_option("--out", r.run.out, "output file")->type_name("FILE.h5");
  c->add_flag("--quiet", r.run.quiet, "no progress lines");
  c->add_flag("--dry-run", r.run.dry_run,
              "check the case and print the particle count, memory estimate, steps and outputs; run nothing");
}

void add_resume(CLI::App& app, Request& r) {
  CLI::App* c = subcommand(app, "resume", "Continue a run in its own file from its last snapshot.",
                           "A completed run continues to a later time.end, a run that was killed from its last\n"
                           "snapshot (outputs after it are discarded). Bit-identical to an uninterrupted run.\n"
                           "Only time.end may be changed.");
  c->add_option("RUN", r.files, "the run file")->type_name("RUN.h5");
  add_overrides(*c, r.resume.overrides, "a later end time: time.end=VALUE");
  c->add_flag("--quiet", r.resume.quiet, "no progress lines");
}

void add_export(CLI::App& app, Request& r) {
  CLI::App* c = subcommand(app, "export", "Write the XDMF file that opens a run in ParaView.",
                           "Every run writes RUN.xdmf beside RUN.h5; this writes it for an existing file (e.g.\n"
                           "one of an older schema: particles only, no walls). It refers to RUN.h5 by a relative\n"
                           "path, so keep the two files together.");
  c->add_option("RUN", r.files, "the run file")->type_name("RUN.h5");
  c->add_option("--out", r.export_xdmf.out, "output file (default: RUN.xdmf beside RUN.h5)")->type_name("FILE.xdmf");
  c->add_flag("--quiet", r.export_xdmf.quiet, "no message");
}

void add_study(CLI::App& app, Request& r) {
  CLI::App* c = subcommand(app, "study", "Run a study: a sweep of runs of one case, a report and checks.",
                           "Each run is a separate `fvpm run` process (at most N at a time) writing\n"
                           "DIR/runs/NAME.h5; then DIR/report.md, metrics.json, CSV tables and PNG figures\n"
                           "(README.md, \"Studies\"). Exit 0 if every tolerance check passed, 4 if one failed,\n"
                           "2 for a bad study file (nothing run).");
  c->add_option("STUDY", r.files, "the study file (TOML)")->type_name("STUDY.toml");
  c->add_option("--out", r.study.out, "output folder (default: study_<name>)")->type_name("DIR");
  c->add_option("--jobs", r.study.jobs, "runs at a time")
      ->type_name("N")
      ->check(CLI::Range(1, kMaxStudyJobs))
      ->capture_default_str();
  c->add_option("--ranks", r.study.ranks,
                "MPI ranks per run: each run as `mpirun -np R fvpm run` (needs FVPM_MPI; jobs x ranks <= cores)")
      ->type_name("R")
      ->check(CLI::Range(1, kMaxStudyRanks))
      ->capture_default_str();
  c->add_flag("--oversubscribe", r.study.oversubscribe, "allow jobs x ranks above the core count (OpenMPI --oversubscribe)");
  c->add_flag_callback("--no-figures", [&r] { r.study.figures = false; }, "no PNG figures");
  c->add_flag("--dry-run", r.study.dry_run, "validate the study file and list the runs; run nothing");
  c->add_flag("--reuse", r.study.reuse,
              "keep runs whose DIR/runs/NAME.h5 ended with the same case parameters (resume killed ones, "
              "re-report new checks)");
}

// An integer >= 1 (CLI11's PositiveNumber accepts any positive double and names the double range).
CLI::Validator positive_integer() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        int n = 0;
        if (!CLI::detail::lexical_cast(s, n) || n < 1) return "'" + s + "' is not a positive integer";
        return "";
      },
      "POSITIVE");
}

void add_bench(CLI::App& app, Request& r) {
  CLI::App* c = subcommand(app, "bench", "Taylor-Green throughput at a few resolutions.",
                           "Seconds per step, particle-steps per second and the split between geometry, fluxes\n"
                           "and correction. Threads: OMP_NUM_THREADS. --ranks R (or under mpirun -np R):\n"
                           "distributed over R ranks, with the ghost fraction, load imbalance and compute, halo\n"
                           "and rebuild time per step (docs/parallel.md).");
  c->add_option("--sizes", r.bench_sizes, "lattice sizes n (n x n particles), comma separated")
      ->delimiter(',')
      ->check(positive_integer())
      ->type_name("N,N,...")
      ->capture_default_str();
  c->add_option("--steps", r.bench_steps, "steps per size")
      ->type_name("N")
      ->check(positive_integer())
      ->capture_default_str();
  c->add_option("--correction", r.bench_correction, "transport velocity correction")
      ->check(CLI::IsMember(fvpm::corrections().names()))
      ->capture_default_str();
  c->add_option("--ranks", r.bench_ranks, "MPI ranks: runs itself under mpirun -np R, one thread per rank")
      ->type_name("R")
      ->check(positive_integer());
  c->add_option("--halo", r.bench_halo,
                "distributed: auto (fvpm run's choice), wide (3 neighbour radii 2R + skin, redundant kernels), narrow "
                "(2R + skin, exchanged dependencies; both bit for bit), 2 (2 x 2R + skin, redundant: equal to "
                "round-off only); 3 = wide")
      ->check(CLI::IsMember(fvpm::kBenchHalos))
      ->capture_default_str();
}

// The one file a command needs: its positional argument (messages as before CLI11).
bool one_file(const std::vector<std::string>& files, const std::string& command, const std::string& missing,
              const std::string& noun, std::string& file, int& status) {
  if (files.empty()) {
    status = usage_error(missing, command);
    return false;
  }
  if (files.size() > 1) {
    status = usage_error("more than one " + noun + " given ('" + files[0] + "', '" + files[1] + "')", command);
    return false;
  }
  file = files[0];
  return true;
}

int dispatch(const CLI::App& app, const std::string& overview, Request& r) {
  int status = 0;
  if (app.got_subcommand("help")) {
    std::cout << overview;
    return 0;
  }
  if (app.got_subcommand("cases")) {
    if (r.case_files) return fvpm::case_files_command();
    for (const auto& c : fvpm::cases().all()) std::printf("%-28s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  if (app.got_subcommand("methods")) {
    for (const auto& c : fvpm::corrections().all()) std::printf("%-10s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  }
  if (app.got_subcommand("run")) {
    if (!one_file(r.files, "run", "run needs a case file", "case file", r.run.case_file, status)) return status;
    return fvpm::run_command(r.run);
  }
  if (app.got_subcommand("resume")) {
    if (!one_file(r.files, "resume", "resume needs a run file (.h5)", "run file", r.resume.file, status)) return status;
    return fvpm::resume_command(r.resume);
  }
  // Under mpirun only `run` and `bench` are distributed: every rank would do the whole export or study.
  const bool bench = app.got_subcommand("bench");
  if (const int ranks = fvpm::launched_ranks(); ranks > 1) {
    if (bench && r.bench_ranks != 0 && r.bench_ranks != ranks) {
      if (fvpm::launched_rank() != 0) return fvpm::kExitBadInput;
      return usage_error("--ranks " + std::to_string(r.bench_ranks) + " under mpirun with " + std::to_string(ranks) +
                             " ranks (omit --ranks there)",
                         "bench");
    }
    if (bench)
      return fvpm::bench_distributed(r.bench_sizes, r.bench_steps, r.bench_correction, r.bench_halo, ranks);
    return fvpm::refuse_under_mpirun(app.get_subcommands().front()->get_name(), ranks);
  }
  if (app.got_subcommand("export")) {
    if (!one_file(r.files, "export", "export needs a run file (.h5)", "run file", r.export_xdmf.file, status))
      return status;
    return fvpm::export_command(r.export_xdmf);
  }
  if (app.got_subcommand("study")) {
    if (!one_file(r.files, "study", "study needs a study file", "study file", r.study.file, status)) return status;
    return fvpm::study_command(r.study);
  }
  if (r.bench_ranks > 1)
    return fvpm::bench_under_mpirun(r.bench_sizes, r.bench_steps, r.bench_correction, r.bench_halo, r.bench_ranks);
  if (app.get_subcommand("bench")->count("--halo") > 0)
    return usage_error("--halo is the halo of a distributed bench: give --ranks R > 1 (or run under mpirun)", "bench");
  std::printf("threads: %d\n", omp_get_max_threads());
  return fvpm::bench_command(r.bench_sizes, r.bench_steps, r.bench_correction);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(kDescription, "fvpm");
  app.footer(std::string(kUsage) + "\n" + kExitStatus);
  app.set_version_flag("--version", std::string("fvpm ") + FVPM_VERSION);
  app.require_subcommand(1);
  Request r;
  subcommand(app, "help", "Show this help.");
  add_run(app, r);
  add_resume(app, r);
  add_export(app, r);
  add_study(app, r);
  subcommand(app, "cases", "List the case types (case.type).",
             "--files: print the folder of the shipped case files, then each file (copy one to edit it).")
      ->add_flag("--files", r.case_files, "the shipped case files instead of the case types");
  subcommand(app, "methods", "List the transport velocity corrections (correction.type).");
  add_bench(app, r);
  const std::string overview = app.help();  // before parsing: help() then describes the chosen command
  if (argc < 2) {
    std::cerr << overview;
    return fvpm::kExitBadInput;
  }
  const std::string first = argv[1];
  const auto named = [&first](const CLI::App* c) { return c->get_name() == first; };
  if (!first.empty() && first[0] != '-' && std::as_const(app).get_subcommands(named).empty())
    return usage_error("unknown command '" + first + "'");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const CLI::App* sub = app.get_subcommands().empty() ? nullptr : app.get_subcommands().front();
    return usage_error(e.what(), sub ? sub->get_name() : "");
  }
  return dispatch(app, overview, r);
}
