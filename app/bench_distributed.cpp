#include "app/bench_distributed.hpp"

#include <omp.h>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>

#include "app/rank_launcher.hpp"
#include "app/run_distributed.hpp"
#include "app/simulation.hpp"
#include "solver/parallel/rank_limits.hpp"
#if FVPM_MPI
#include "solver/parallel/mpi_communicator.hpp"
#endif

namespace fvpm {

namespace {

constexpr int kWarmUpSteps = 2;  // as the serial bench: neighbour lists and caches settle first

#if FVPM_MPI
using Clock = std::chrono::steady_clock;

// What one rank measured over the timed steps (gathered to rank 0).
enum Field { kOwned, kGhosts, kCompute, kHalo, kRebuild, kWall, kOneSided, kTransport, kFields };

struct Spread {
  double max = 0.0, mean = 0.0;
};
Spread spread(const std::vector<double>& all, int field, double scale = 1.0) {
  Spread s;
  const int R = static_cast<int>(all.size()) / kFields;
  for (int r = 0; r < R; ++r) {
    const double v = all[std::size_t(r) * kFields + field] * scale;
    s.max = std::max(s.max, v);
    s.mean += v / R;
  }
  return s;
}

// Ghosts / owned of each rank, max and mean.
Spread ghost_fraction(const std::vector<double>& all) {
  Spread s;
  const int R = static_cast<int>(all.size()) / kFields;
  for (int r = 0; r < R; ++r) {
    const double f = all[std::size_t(r) * kFields + kGhosts] / all[std::size_t(r) * kFields + kOwned];
    s.max = std::max(s.max, f);
    s.mean += f / R;
  }
  return s;
}

// One size (collective); the exit status, rank 0 printing the message of a failure.
int bench_size(int n, int steps, const std::string& correction, const std::string& halo_name,
               parallel::Communicator& comm) {
  const bool root = comm.rank() == 0;
  std::optional<Simulation> loaded;
  try {
    loaded = load_simulation_from_string("[case]\ntype = \"taylor_green\"\n", "bench",
                                         {"discretisation.nx=" + std::to_string(n), "correction.type=" + correction});
  } catch (const ConfigError& e) {
    if (root) std::fprintf(stderr, "fvpm: error: %s\n", e.what());
    return kExitBadInput;
  }
  Solver& s = *loaded->solver;
  // The wide halo's width (3 rings: bit for bit), 2 rings (equal to round-off; docs/parallel.md),
  // or the narrow halo's.
  const HaloMode mode =
      halo_name == "auto" ? run_halo_mode(s) : halo_name == "narrow" ? HaloMode::narrow : HaloMode::wide;
  const double rings = halo_name == "2" ? 2.0 : 3.0;
  const double width = mode == HaloMode::narrow ? s.halo_width(HaloMode::narrow)
                                                : (rings + Solver::kHaloSkin) * 2.0 * (2.0 * s.smoothing_length());
  const parallel::RankCheck check = parallel::check_ranks(s.state().x, s.domain(), width, comm.size());
  if (!check.ok) {
    if (root)
      std::fprintf(stderr, "fvpm: error: bench: --sizes %d cannot run on %d MPI ranks: %s\n", n, comm.size(),
                   check.reason.c_str());
    return kExitBadInput;
  }
  s.distribute(comm, width, mode);
  for (int k = 0; k < kWarmUpSteps; ++k) s.step(1.0);
  const Timers t0 = s.timers();
  const long rebuilds0 = s.halo_rebuilds();
  double sync = 0.0;
  comm.max(std::span<double>(&sync, 1));  // start together
  const auto w0 = Clock::now();
  for (int k = 0; k < steps; ++k) {
    const Health h = s.step(1.0);  // agreed over the ranks: every rank stops at the same step
    if (!h.ok) {
      if (root) std::fprintf(stderr, "benchmark run broke down: %s\n", h.reason.c_str());
      return kExitBreakdown;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - w0).count();
  const Timers t1 = s.timers();
  const double compute = (t1.geometry + t1.correction + t1.fluxes + t1.update) -
                         (t0.geometry + t0.correction + t0.fluxes + t0.update);
  const double mine[kFields] = {double(s.owned()), double(s.ghosts()), compute, t1.halo - t0.halo,
                                t1.rebuild - t0.rebuild, wall, t1.halo_one_sided - t0.halo_one_sided,
                                t1.halo_transport - t0.halo_transport};
  const std::vector<double> all = comm.gather(mine);
  if (!root) return kExitOk;
  const int R = comm.size();
  const double per_step = 1.0 / steps;
  const Spread owned = spread(all, kOwned), gf = ghost_fraction(all), w = spread(all, kWall, per_step);
  const Spread cpu = spread(all, kCompute, per_step), halo = spread(all, kHalo, per_step),
               rebuild = spread(all, kRebuild, per_step);
  std::printf("nx %d: %d particles on %d ranks x %d threads: %.4e s/step, %.4e particle-steps/s\n", n, s.size(), R,
              omp_get_max_threads(), w.max, double(s.size()) / w.max);
  std::printf("  owned per rank: mean %.1f, max %.0f; load imbalance %.4f (max owned / mean owned - 1)\n", owned.mean,
              owned.max, owned.max / owned.mean - 1.0);
  std::printf("  ghost fraction (ghosts / owned): mean %.4f, max %.4f\n", gf.mean, gf.max);
  std::printf("  compute s/step: max %.4e, mean %.4e (geometry, correction, fluxes, update)\n", cpu.max, cpu.mean);
  std::printf("  halo exchange s/step: max %.4e, mean %.4e (%s halo)\n", halo.max, halo.mean,
              mode == HaloMode::narrow ? "narrow" : "wide");
  if (mode == HaloMode::narrow) {
    const Spread a = spread(all, kOneSided, per_step), tr = spread(all, kTransport, per_step);
    std::printf("  of which A_ji exchange s/step: max %.4e, mean %.4e; xdot + gradients: max %.4e, mean %.4e "
                "(the rest: the state)\n",
                a.max, a.mean, tr.max, tr.mean);
  }
  std::printf("  rebuild s/step: max %.4e, mean %.4e (%ld halo rebuilds in the timed steps)\n", rebuild.max,
              rebuild.mean, s.halo_rebuilds() - rebuilds0);
  return kExitOk;
}
#endif

}  // namespace

int bench_distributed(const std::vector<int>& sizes, int steps, const std::string& correction, const std::string& halo,
                      int ranks) {
#if !FVPM_MPI
  (void)sizes;
  (void)steps;
  (void)correction;
  (void)halo;
  return refuse_under_mpirun("bench", ranks);  // this build has no MPI
#else
  (void)ranks;  // the environment's count; MPI's is authoritative
  int argc = 0;
  char** argv = nullptr;
  parallel::MpiSession session(argc, argv);
  parallel::MpiCommunicator comm;
  if (comm.rank() == 0)
    std::printf("Taylor-Green benchmark on %d MPI ranks, correction '%s', %d steps per size "
                "(after %d warm-up steps)%s\n",
                comm.size(), correction.c_str(), steps, kWarmUpSteps,
                halo == "2" ? ", halo of 2 neighbour radii + skin (not bit for bit)" : "");
  try {
    for (int n : sizes)
      if (const int status = bench_size(n, steps, correction, halo, comm); status != kExitOk) return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nfvpm: error (rank %d): %s\n", comm.rank(), e.what());
    comm.abort(kExitError);
    return kExitError;
  }
  return kExitOk;
#endif
}

int bench_under_mpirun(const std::vector<int>& sizes, int steps, const std::string& correction, const std::string& halo,
                       int ranks) {
#if !FVPM_MPI
  (void)sizes;
  (void)steps;
  (void)correction;
  (void)halo;
  std::fprintf(stderr, "fvpm: error: bench --ranks %d: this fvpm was built without MPI (FVPM_MPI=OFF)\n", ranks);
  return kExitBadInput;
#else
  // Under `mpirun -np 1` (main dispatches larger jobs to bench_distributed): no mpirun inside mpirun.
  if (std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr) {
    std::fprintf(stderr, "fvpm: error: bench --ranks %d under mpirun with 1 rank (omit --ranks there)\n", ranks);
    return kExitBadInput;
  }
  const std::string self = self_executable();
  if (self.empty()) {
    std::fprintf(stderr, "fvpm: error: bench --ranks: cannot find this executable (/proc/self/exe)\n");
    return kExitError;
  }
  std::vector<std::string> args;
  try {
    args = rank_launcher({ranks, false}, 1, std::max(1u, std::thread::hardware_concurrency()));
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "fvpm: error: bench: %s\n", e.what());
    return kExitBadInput;
  }
  std::string size_list;
  for (int n : sizes) {
    if (!size_list.empty()) size_list += ',';
    size_list += std::to_string(n);
  }
  args.insert(args.end(), {self, "bench", "--sizes", size_list, "--steps", std::to_string(steps), "--correction",
                           correction, "--halo", halo});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  setenv("OMP_NUM_THREADS", "1", 0);  // keeps a value that is set
  std::fflush(stdout);
  execvp(argv[0], argv.data());
  std::fprintf(stderr, "fvpm: error: bench --ranks %d: cannot run %s: %s\n", ranks, args[0].c_str(),
               std::strerror(errno));
  return kExitError;
#endif
}

}  // namespace fvpm
