#include "app/study.hpp"

#include "app/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include <sys/wait.h>

#include <fmt/format.h>

#include "app/rank_launcher.hpp"
#include "app/run_file.hpp"
#include "app/simulation.hpp"
#include "app/study_report.hpp"
#include "app/study_results.hpp"
#include "app/study_runner.hpp"
#include "app/study_spec.hpp"
#include "solver/config.hpp"
#include "solver/data_dir.hpp"
#include "verification/reference_data.hpp"

namespace fs = std::filesystem;

namespace fvpm {

namespace {

std::string now_iso() {
  const std::time_t t = std::time(nullptr);
  char b[40];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return b;
}

// Ghia et al. 1982 centre lines for cavity runs that wrote /profiles (Re from the run's case text).
std::vector<ReferenceProfile> reference_profiles(const std::vector<RunResult>& runs) {
  std::vector<ReferenceProfile> refs;
  for (const auto& r : runs) {
    if (!r.has_profiles || r.case_type != "lid_driven_cavity" || r.case_text.empty()) continue;
    double re = 0;
    try {
      const Config c = Config::from_string(r.case_text, r.h5);
      re = c.get_double("physics.reynolds", 1000.0);
    } catch (const std::exception&) {
      continue;
    }
    const std::string tag = "ghia1982_Re" + std::to_string(std::lround(re));
    for (const char* line : {"u_vertical", "v_horizontal"}) {
      ReferenceProfile p;
      p.line = line;
      p.source = "Ghia, Ghia & Shin 1982, Re = " + std::to_string(std::lround(re));
      try {
        if (ghia_profile(line, tag, p.coordinate, p.value)) refs.push_back(p);
      } catch (const std::exception&) {
        // No column for this Reynolds number: no reference curve.
      }
    }
    break;
  }
  return refs;
}

// study_figures.py in the data folder (solver/data_dir.hpp; in the source tree scripts/).
std::string figure_script() { return data_path("study_figures.py"); }

// Runs scripts/study_figures.py; it writes DIR/figures/*.png and DIR/figures/figures.tsv
// (file, section, caption per line). Returns a note for the report if something went wrong.
std::string make_figures(const std::string& dir, std::vector<StudyFigure>& figures) {
  const std::string py = std::getenv("FVPM_PYTHON") ? std::getenv("FVPM_PYTHON") : "/usr/bin/python3";
  const std::string script = figure_script();
  const std::string log = dir + "/figures.log";
  std::fprintf(stderr, "figures: %s %s %s\n", py.c_str(), script.c_str(), dir.c_str());
  ProcessJob job{"figures", {py, script, dir}, log};
  const auto o = run_processes({job}, 1);
  std::ifstream in(dir + "/figures/figures.tsv");
  std::string line;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    StudyFigure f;
    if (std::getline(ss, f.file, '\t') && std::getline(ss, f.section, '\t') && std::getline(ss, f.caption))
      if (fs::exists(dir + "/" + f.file)) figures.push_back(f);
  }
  if (!o[0].error.empty()) return "Figures not made: cannot start " + py + ": " + o[0].error + ".";
  if (o[0].exit_code != 0)
    return "The figure script (`" + script + "`) exited with status " + std::to_string(o[0].exit_code) +
           "; see [figures.log](figures.log). Figures listed below are those it made.";
  return "";
}

// --reuse: what to do with an existing DIR/runs/NAME.h5 made from the same case parameters.
enum class Reuse { rerun, keep, resume };

// keep: the run ended (completed or failed); resume: it was killed (status still 'running') after
// at least one snapshot, and `fvpm resume` continues it; rerun: anything else.
Reuse reusable(const std::string& h5, const StudySpec& spec, const StudyRun& run, ProcessOutcome& o) {
  std::error_code ec;
  if (!fs::exists(h5, ec)) return Reuse::rerun;
  try {
    const RunFile f = read_run_file(h5);
    const std::string st = f.text_or("status", "");
    // Same parameters, not the same text: `time.end = 50` in a case file and `--set time.end=50.0`
    // are the same run.
    const Config stored = Config::from_string(f.text_or("case_file", ""), h5 + ": case_file");
    if (!stored.same_values(Config::from_file(spec.case_file, run.overrides))) return Reuse::rerun;
    if (st == "running") return last_snapshot_index(h5) >= 0 ? Reuse::resume : Reuse::rerun;
    if (st != "completed" && st != "failed") return Reuse::rerun;
    o.exit_code = st == "completed" ? kExitOk : kExitBreakdown;
    o.wall_time = f.number_or("wall_time", NAN);
    return Reuse::keep;
  } catch (const std::exception&) {
    return Reuse::rerun;
  }
}

}  // namespace

namespace {

// --dry-run: the runs and their overrides.
void list_runs(const StudySpec& spec, const std::vector<StudyRun>& runs) {
  std::printf("study %s: %zu runs of %s (file valid; --dry-run: nothing run)\n", spec.name.c_str(), runs.size(),
              spec.case_file.c_str());
  for (const auto& r : runs) {
    std::printf("  %-28s", r.name.c_str());
    for (const auto& o : r.overrides) std::printf(" --set %s", o.c_str());
    std::printf("\n");
  }
}

// The processes to start: a run (or a resume of a killed one) per run that is not kept as it is.
struct RunPlan {
  std::vector<ProcessJob> jobs;
  std::vector<std::size_t> to_run, resumed;  // run indices of jobs[], and those that are resumes
  std::vector<ProcessOutcome> outcomes;      // per run; filled for kept runs here, for the others after
};

// launcher: the argv prefix of a run on several MPI ranks (empty for one); a killed run is resumed
// on them too (`fvpm resume` under mpirun continues a run of any rank count bit for bit).
RunPlan plan_runs(const StudyCommand& cmd, const StudySpec& spec, const std::vector<StudyRun>& runs,
                  const std::string& dir, const std::string& exe, const std::vector<std::string>& launcher) {
  RunPlan plan;
  plan.outcomes.resize(runs.size());
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const StudyRun& r = runs[k];
    const std::string h5 = dir + "/runs/" + r.name + ".h5";
    const Reuse reuse = cmd.reuse ? reusable(h5, spec, r, plan.outcomes[k]) : Reuse::rerun;
    if (reuse == Reuse::keep) {
      std::fprintf(stderr, "reusing %s\n", h5.c_str());
      continue;
    }
    plan.to_run.push_back(k);
    ProcessJob j;
    j.name = r.name;
    j.log = dir + "/runs/" + r.name + ".log";
    if (reuse == Reuse::resume) {
      std::fprintf(stderr, "resuming %s (killed before its end)\n", h5.c_str());
      j.argv = launcher;
      j.argv.insert(j.argv.end(), {exe, "resume", h5, "--quiet"});
      j.append_log = true;
      plan.resumed.push_back(k);
    } else {
      j.argv = launcher;
      j.argv.insert(j.argv.end(), {exe, "run", spec.case_file});
      for (const auto& o : r.overrides) {
        j.argv.push_back("--set");
        j.argv.push_back(o);
      }
      j.argv.insert(j.argv.end(), {"--out", h5, "--quiet"});
      fs::remove(h5);
    }
    plan.jobs.push_back(std::move(j));
  }
  return plan;
}

// Runs side by side must not each start one OpenMP thread per core: oversubscribed, libgomp's
// spinning threads slowed a 200-particle run 30-fold on a busy 2-core machine. Unless the user
// chose, each run (each of its MPI ranks) gets cores / (jobs x ranks) threads (at least one).
void share_cores(const StudyCommand& cmd, const StudySpec& spec, unsigned cores) {
  if (std::getenv("OMP_NUM_THREADS")) return;
  const unsigned per = std::max(1u, cores / static_cast<unsigned>(std::max(1, cmd.jobs) * std::max(1, cmd.ranks)));
  ::setenv("OMP_NUM_THREADS", std::to_string(per).c_str(), 1);
  std::fprintf(stderr, "study %s: OMP_NUM_THREADS unset; each run%s uses %u thread(s) (%u cores, %d at a time)\n",
               spec.name.c_str(), cmd.ranks > 1 ? " rank" : "", per, cores, cmd.jobs);
}

// Starts the planned processes and completes plan.outcomes (a resumed run's wall time is that of
// all its parts, from its file).
void run_planned(const StudyCommand& cmd, const std::vector<StudyRun>& runs, const std::string& dir, RunPlan& plan) {
  const auto ran = run_processes(plan.jobs, cmd.jobs);
  for (std::size_t j = 0; j < plan.to_run.size(); ++j) plan.outcomes[plan.to_run[j]] = ran[j];
  for (std::size_t k : plan.resumed) {
    try {
      plan.outcomes[k].wall_time = read_run_file(dir + "/runs/" + runs[k].name + ".h5").number_or("wall_time", NAN);
    } catch (const std::exception&) {
    }
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// metrics.json (before the figure script, which reads it, and again with the figures), the CSV
// tables and report.md.
void write_study_outputs(const StudyCommand& cmd, const std::string& dir, std::chrono::steady_clock::time_point t0,
                         StudyResults& R) {
  const auto refs = reference_profiles(R.runs);
  R.wall_time = seconds_since(t0);
  std::vector<StudyFigure> figures;
  std::string note = "Figures were not requested (--no-figures).";
  write_metrics_json(R, refs, figures, dir + "/metrics.json");
  if (cmd.figures) {
    fs::remove_all(fs::path(dir) / "figures");
    note = make_figures(dir, figures);
    if (!note.empty()) std::fprintf(stderr, "fvpm: warning: %s\n", note.c_str());
  }
  R.wall_time = seconds_since(t0);
  write_metrics_json(R, refs, figures, dir + "/metrics.json");
  write_csv_tables(R, dir);
  write_report(R, figures, note, dir + "/report.md");
}

// The summary line and every failed check; the exit status.
int summarise(const StudyResults& R, const std::string& dir) {
  int completed = 0;
  for (const auto& r : R.runs) completed += r.status == "completed";
  std::printf("study %s: %d of %zu runs completed, %d of %zu checks passed, %s; report: %s/report.md\n",
              R.spec.name.c_str(), completed, R.runs.size(), R.checks_passed(), R.checks.size(),
              hms(R.wall_time).c_str(), dir.c_str());
  for (const auto& c : R.checks)
    if (!c.pass)
      std::printf("  FAIL %s [%s]: %s, band %s%s\n", c.check.c_str(), c.subject.c_str(), c.display.c_str(),
                  c.band.c_str(), c.note.empty() ? "" : (" (" + c.note + ")").c_str());
  return R.checks_passed() == static_cast<int>(R.checks.size()) ? kExitOk : kExitCheckFailed;
}

}  // namespace

int study_command(const StudyCommand& cmd) {
  const auto t0 = std::chrono::steady_clock::now();
  StudySpec spec;
  try {
    spec = parse_study_file(cmd.file);
    validate_study_runs(spec);
  } catch (const ConfigError& e) {
    std::cerr << "fvpm: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {  // a defect (a check missing): exit 1, no abort
    std::cerr << "fvpm: error: " << cmd.file << ": cannot set up the study: " << e.what() << "\n";
    return kExitError;
  }
  const std::vector<StudyRun> runs = spec.runs();
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::string> launcher;
  try {
    launcher = rank_launcher({cmd.ranks, cmd.oversubscribe}, cmd.jobs, cores);
  } catch (const std::invalid_argument& e) {
    std::cerr << "fvpm: error: " << cmd.file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  if (cmd.dry_run) {
    list_runs(spec, runs);
    return kExitOk;
  }
  const std::string dir = cmd.out.empty() ? "study_" + spec.name : cmd.out;
  const std::string exe = self_executable();
  if (exe.empty()) {
    std::cerr << "fvpm: error: cannot find the fvpm executable (/proc/self/exe)\n";
    return kExitError;
  }
  StudyResults R;
  R.spec = spec;
  R.out_dir = dir;
  R.jobs = cmd.jobs;
  R.ranks = cmd.ranks;
  R.code_version = FVPM_VERSION;
  R.started = now_iso();
  try {
    fs::create_directories(fs::path(dir) / "runs");
    RunPlan plan = plan_runs(cmd, spec, runs, dir, exe, launcher);
    if (!plan.jobs.empty()) share_cores(cmd, spec, cores);
    std::fprintf(stderr, "study %s: %zu runs of %s (%zu to run), %d at a time%s, output in %s\n", spec.name.c_str(),
                 runs.size(), spec.case_file.c_str(), plan.jobs.size(), cmd.jobs,
                 cmd.ranks > 1 ? fmt::format(" on {} MPI ranks each", cmd.ranks).c_str() : "", dir.c_str());
    run_planned(cmd, runs, dir, plan);
    for (std::size_t k = 0; k < runs.size(); ++k)
      R.runs.push_back(collect_run(spec, runs[k], dir, plan.outcomes[k].exit_code, plan.outcomes[k].signal,
                                   plan.outcomes[k].error, plan.outcomes[k].wall_time));
    R.convergence = convergence_results(spec, R.runs);
    R.checks = evaluate_checks(spec, R.runs, R.convergence);
    write_study_outputs(cmd, dir, t0, R);
  } catch (const std::exception& e) {
    std::cerr << "fvpm: error: " << e.what() << "\n";
    return kExitError;
  }
  return summarise(R, dir);
}

}  // namespace fvpm
