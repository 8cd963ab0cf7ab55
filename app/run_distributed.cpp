#include "app/run_distributed.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <span>
#include <string>

#include "app/simulation.hpp"
#include "solver/parallel/rank_limits.hpp"
#if FVPM_MPI
#include "solver/parallel/mpi_communicator.hpp"
#endif

namespace fvpm {

namespace {

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return *end == '\0' && n > 0 && n < (1L << 30) ? static_cast<int>(n) : fallback;
}

int refuse(bool root, const std::string& message) {
  if (root) std::cerr << "fvpm: error: " << message << "\n";
  return kExitBadInput;
}

std::string halo_env() {
  const char* v = std::getenv("FVPM_HALO");
  return v == nullptr ? "" : v;
}

#if FVPM_MPI
// Why this case cannot run on `ranks` ranks ("" if it can).
std::string distribution_refusal(const Simulation& sim, int ranks) {
  const Solver& s = *sim.solver;
  const parallel::RankCheck check =
      parallel::check_ranks(s.state().x, s.domain(), s.halo_width(run_halo_mode(s)), ranks);
  if (!check.ok) return check.reason;
  return "";
}
// The decomposition's cost at the end of the run (collective): ghosts per owned particle (the
// redundant part of every stage's kernels) and the halo rebuilds (each one a migration).
// Also the kernel time (geometry, correction, fluxes, update: Solver::timers(), including rank 0's
// serial refreshes) of the busiest rank and the mean, the halo exchanges and rebuilds (each
// including the wait for the other ranks), against the wall time of the run.
void report_distribution(const Solver& s, parallel::Communicator& comm, bool quiet, double wall) {
  const Timers& t = s.timers();
  const double kernels = t.geometry + t.correction + t.fluxes + t.update;
  double v[5] = {double(s.owned()), double(s.ghosts()), kernels, t.halo, t.rebuild};
  comm.sum(v);
  double busiest = kernels;
  comm.max(std::span<double>(&busiest, 1));
  if (quiet || comm.rank() != 0) return;
  const int R = comm.size();
  if (s.surface_fallbacks() > 0)
    std::printf("fvpm: %ld stages classified the free surface with every particle's position (a void at a halo's edge)\n",
                s.surface_fallbacks());
  if (s.halo_mode() == HaloMode::narrow)
    std::printf("fvpm: narrow halo (2R + skin; the ghosts' A_ji, transport velocity and gradients exchanged)\n");
  else
    std::printf("fvpm: wide halo (3 x 2R + skin, redundant kernels on the ghosts%s)\n",
                s.narrow_halo_possible() ? ""
                                         : "; the narrow halo classifies no free surfaces and applies no pair standoff");
  std::printf("fvpm: %d MPI ranks: %.0f owned + %.0f ghosts per rank on average (ghost fraction %.2f), %ld halo rebuilds; "
              "kernels %.3g s on the busiest rank, %.3g s on average, halo exchanges %.3g s and rebuilds %.3g s "
              "on average, of %.3g s\n",
              R, v[0] / R, v[1] / R, v[1] / v[0], s.halo_rebuilds(), busiest, v[2] / R, v[3] / R, v[4] / R, wall);
}
#endif

}  // namespace

HaloMode run_halo_mode(const Solver& s) {
  if (!s.narrow_halo_possible() || halo_env() == "wide") return HaloMode::wide;
  return HaloMode::narrow;
}

std::string halo_env_error() {
  const std::string v = halo_env();
  if (v.empty() || v == "wide" || v == "narrow") return "";
  return "FVPM_HALO: '" + v + "' is not a halo (wide or narrow)";
}

int launched_rank() {
  const char* v = std::getenv("OMPI_COMM_WORLD_RANK");
  if (v == nullptr) v = std::getenv("PMI_RANK");
  return v != nullptr && std::string(v) != "0" ? 1 : 0;
}

int launched_ranks() {
  const int n = env_int("OMPI_COMM_WORLD_SIZE", 0);
  return n > 0 ? n : env_int("PMI_SIZE", 1);
}

int resume_distributed(const ResumeCommand& cmd, int ranks) {
#if !FVPM_MPI
  return refuse(launched_rank() == 0, cmd.file + ": started on " + std::to_string(ranks) +
                                          " MPI ranks, but this fvpm was built without MPI (FVPM_MPI=OFF); resume it without mpirun");
#else
  (void)ranks;  // the environment's count; MPI's is authoritative
  int argc = 0;
  char** argv = nullptr;
  parallel::MpiSession session(argc, argv);
  parallel::MpiCommunicator comm;
  ResumeRanks on;
  on.root = comm.rank() == 0;
  on.agree = [&](int status) {
    double v = status;
    comm.max(std::span<double>(&v, 1));
    return static_cast<int>(v);
  };
  on.refusal = [&](Simulation& sim) {
    if (std::string why = halo_env_error(); !why.empty()) return why;
    const std::string why = distribution_refusal(sim, comm.size());
    return why.empty() ? why : cmd.file + ": cannot resume on " + std::to_string(comm.size()) + " MPI ranks: " + why;
  };
  on.distribute = [&](Simulation& sim) {
    const HaloMode mode = run_halo_mode(*sim.solver);
    sim.solver->distribute(comm, sim.solver->halo_width(mode), mode);
  };
  on.abort = [&](int status) { comm.abort(status); };
  on.ran = [&](const Simulation& sim, double wall) { report_distribution(*sim.solver, comm, cmd.quiet, wall); };
  try {
    return resume_on_ranks(cmd, on);
  } catch (const std::exception& e) {
    std::cerr << "\nfvpm: error (rank " << comm.rank() << "): " << e.what() << "\n";
    comm.abort(kExitError);
    return kExitError;
  }
#endif
}

int refuse_under_mpirun(const std::string& command, int ranks) {
  return refuse(launched_rank() == 0, "fvpm " + command + " is not distributed (started on " + std::to_string(ranks) +
                                          " MPI ranks, each would do all of it); only fvpm run is, run it without mpirun");
}

int run_distributed(const RunCommand& cmd, int ranks) {
#if !FVPM_MPI
  (void)cmd;
  return refuse(launched_rank() == 0, "started on " + std::to_string(ranks) +
                                          " MPI ranks, but this fvpm was built without MPI (FVPM_MPI=OFF); run it without mpirun");
#else
  int argc = 0;
  char** argv = nullptr;
  parallel::MpiSession session(argc, argv);
  parallel::MpiCommunicator comm;
  const bool root = comm.rank() == 0;
  // Every rank loads the same case (the same input: the same outcome on every rank).
  std::optional<Simulation> loaded;
  try {
    loaded = load_simulation(cmd.case_file, cmd.overrides);
  } catch (const ConfigError& e) {
    return refuse(root, e.what());
  } catch (const std::exception& e) {
    if (root) std::cerr << "fvpm: error: " << cmd.case_file << ": cannot set up the case: " << e.what() << "\n";
    return kExitError;
  }
  Simulation& sim = *loaded;
  if (const std::string why = halo_env_error(); !why.empty()) return refuse(root, why);
  (void)ranks;  // the environment's count; MPI's is authoritative
  if (const std::string why = distribution_refusal(sim, comm.size()); !why.empty())
    return refuse(root, cmd.case_file + ": cannot run on " + std::to_string(comm.size()) + " MPI ranks: " + why);
  if (cmd.dry_run) {
    if (!root) return kExitOk;
    return run_loaded(sim, cmd, [](int status) { return status == kExitOk; });
  }
  try {
    const HaloMode mode = run_halo_mode(*sim.solver);
    sim.solver->distribute(comm, sim.solver->halo_width(mode), mode);
    // Rank 0 creates the run file; every rank learns whether it could (the largest status).
    auto agree = [&](int status) {
      double v = status;
      comm.max(std::span<double>(&v, 1));
      return static_cast<int>(v);
    };
    const auto start = std::chrono::steady_clock::now();
    int status = kExitOk;
    if (root) {
      int agreed = kExitOk;
      status = run_loaded(sim, cmd, [&](int s) {
        agreed = agree(s);
        return agreed == kExitOk;
      });
      if (agreed != kExitOk) return status;
      // A runtime error during the run: the other ranks wait in a collective.
      if (status == kExitError) comm.abort(kExitError);
    } else {
      const int started = agree(kExitOk);
      if (started != kExitOk) return started;
      RunHooks quiet;  // rank 0 writes the outputs and prints the progress
      RunDriver driver(*sim.solver, sim.settings);
      status = driver.run(quiet).health.ok ? kExitOk : kExitBreakdown;
    }
    report_distribution(*sim.solver, comm, cmd.quiet,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    return status;
  } catch (const std::exception& e) {
    std::cerr << "\nfvpm: error (rank " << comm.rank() << "): " << e.what() << "\n";
    comm.abort(kExitError);
    return kExitError;
  }
#endif
}

}  // namespace fvpm
