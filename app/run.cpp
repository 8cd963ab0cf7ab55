#include "app/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "app/simulation.hpp"
#include "solver/hdf5_writer.hpp"
#include "verification/profiles.hpp"

namespace fvpm {

namespace {

using Clock = std::chrono::steady_clock;

void write_snapshot(RunWriter& w, int index, Simulation& sim) {
  const Solver& s = *sim.solver;
  const auto& st = s.state();
  const auto& pr = s.primitives();
  const std::size_t N = static_cast<std::size_t>(s.size());
  const Points& xd = s.transport_velocity();
  const Points& dl = s.correction();
  // Eigen's 2 x N column-major storage is exactly an N x 2 row-major array.
  w.write_snapshot(index, s.time(),
                   {{"position", st.x.data(), N, 2},
                    {"velocity", pr.u.data(), N, 2},
                    {"transport_velocity", xd.data(), N, 2},
                    {"correction_velocity", dl.data(), N, 2},
                    {"pressure", pr.p.data(), N, 1},
                    {"density", pr.rho.data(), N, 1},
                    {"volume", st.volume.data(), N, 1},
                    {"mass", st.mass.data(), N, 1}});
}

// /profiles/NNNNNN/<line>/coordinate and /value: the case's probe lines (e.g. cavity centre lines),
// in units of the reference length and velocity.
void write_profiles(RunWriter& w, int index, Simulation& sim) {
  const Solver& s = *sim.solver;
  const double L = sim.flow_case->reference_length(), U = sim.flow_case->reference_velocity();
  char grp[32];
  std::snprintf(grp, sizeof grp, "/profiles/%06d/", index);
  for (const ProbeLine& line : sim.flow_case->probe_lines()) {
    std::vector<double> v = sample_velocity(s.state().x, s.primitives().u, s.state().volume, s.domain(), s.dx(),
                                            line.points, line.component);
    std::vector<double> c(line.points.cols());
    for (int k = 0; k < line.points.cols(); ++k) c[k] = line.points(line.coordinate, k) / L;
    for (double& x : v) x /= U;
    w.write_dataset(grp + line.name + "/coordinate", {"coordinate", c.data(), c.size(), 1});
    w.write_dataset(grp + line.name + "/value", {"value", v.data(), v.size(), 1});
  }
}

// /events/void_*: tolerated numerical voids (time, particle count, position of the first particle).
void write_events(RunWriter& w, const Solver& s) {
  const auto& ev = s.void_events();
  std::vector<double> t, n, xy;
  for (const auto& e : ev) {
    t.push_back(e.t);
    n.push_back(e.particles);
    xy.push_back(e.position.x());
    xy.push_back(e.position.y());
  }
  w.write_dataset("/events/void_time", {"void_time", t.data(), t.size(), 1});
  w.write_dataset("/events/void_particles", {"void_particles", n.data(), n.size(), 1});
  w.write_dataset("/events/void_position", {"void_position", xy.data(), ev.size(), 2});
}

}  // namespace

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--:--";
  const long t = std::lround(s);
  char b[32];
  std::snprintf(b, sizeof b, "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}

int run_command(const RunCommand& cmd) {
  std::optional<Simulation> loaded;
  try {
    loaded.emplace(load_simulation(cmd.case_file, cmd.overrides));
  } catch (const ConfigError& e) {
    std::cerr << "fvpm: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  Simulation& sim = *loaded;

  std::string out = cmd.out;
  if (out.empty()) out = std::filesystem::path(cmd.case_file).stem().string() + ".h5";

  Solver& s = *sim.solver;
  const RunSettings& rs = sim.settings;
  const auto wall0 = Clock::now();
  try {
    RunWriter writer(out, {{"schema_version", "1"},
                           {"code_version", FVPM_VERSION},
                           {"case_type", sim.flow_case->type()},
                           {"correction_type", sim.correction_type},
                           {"case_file", sim.config.resolved_text()},
                           {"case_path", cmd.case_file},
                           {"status", "running"}});
    writer.set_root_attribute("time_scale", sim.flow_case->time_scale());
    writer.set_root_attribute("dx", s.dx());
    writer.set_root_attribute("reference_velocity", s.reference_velocity());
    writer.set_root_attribute("particles", double(s.size()));
    writer.set_root_attribute("reference_length", sim.flow_case->reference_length());
    writer.set_root_attribute("density", s.eos().rho0);
    writer.set_root_attribute("gravity", sim.flow_case->body_force(0.0).norm());

    int out_index = 0;
    auto do_output = [&](bool snapshot) {
      s.refresh();
      writer.append_series(output_series(sim));
      if (snapshot) write_snapshot(writer, out_index, sim);
      write_profiles(writer, out_index, sim);
      ++out_index;
    };
    do_output(true);
    double next_series = rs.series_interval;

    const bool tty = isatty(fileno(stderr));
    auto last_print = Clock::now();
    double next_out = rs.output_interval;
    const double eps = 1e-12 * std::max(1.0, rs.end);
    Health health;
    while (s.time() < rs.end - eps) {
      const double target = std::min({next_out, next_series, rs.end});
      health = s.step(target - s.time());
      if (!health.ok) break;
      const bool last = s.time() >= rs.end - eps;
      if (s.time() >= next_out - eps || last) {
        do_output(rs.snapshots || last);
        next_out += rs.output_interval;
      } else if (s.time() >= next_series - eps) {
        s.refresh();
        writer.append_series(output_series(sim));
      }
      while (next_series <= s.time() + eps) next_series += rs.series_interval;
      const auto now = Clock::now();
      if (!cmd.quiet && std::chrono::duration<double>(now - last_print).count() > (tty ? 0.5 : 30.0)) {
        last_print = now;
        const double el = std::chrono::duration<double>(now - wall0).count();
        const double eta = el / std::max(s.time(), 1e-300) * (rs.end - s.time());
        char line[256];
        std::snprintf(line, sizeof line, "step %ld  t %.5g / %.5g  dt %.3e  N %d  wall %s  ETA %s", s.steps(),
                      s.time() / sim.flow_case->time_scale(), rs.end / sim.flow_case->time_scale(), s.last_dt(),
                      s.size(), hms(el).c_str(), hms(eta).c_str());
        if (tty) std::fprintf(stderr, "\r%-100s", line);
        else std::fprintf(stderr, "%s\n", line);
      }
    }
    if (!cmd.quiet && tty) std::fprintf(stderr, "\r%-100s\r", "");
    const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
    writer.set_root_attribute("wall_time", wall);
    write_events(writer, s);
    if (!cmd.quiet && !s.void_events().empty()) {
      const auto& e = s.void_events().front();
      std::fprintf(stderr, "fvpm: %zu steps with a tolerated numerical void; first at t = %.5g, (%.4g, %.4g)\n",
                   s.void_events().size(), e.t / sim.flow_case->time_scale(), e.position.x(), e.position.y());
    }
    writer.set_root_attribute("steps", double(s.steps()));

    if (!health.ok) {
      // The solver kept the last good state: store it, then record why the run stopped.
      do_output(true);
      writer.set_root_attribute("status", "failed");
      writer.set_root_attribute("failure_reason", health.reason);
      writer.set_root_attribute("failure_time", s.time() / sim.flow_case->time_scale());
      writer.set_root_attribute("failure_step", double(s.steps()));
      std::fprintf(stderr,
                   "fvpm: run stopped at t = %.6g (step %ld): %s\n"
                   "fvpm: %d outputs kept in %s (the last is the last good state)\n",
                   s.time() / sim.flow_case->time_scale(), s.steps(), health.reason.c_str(), out_index,
                   out.c_str());
      return kExitBreakdown;
    }
    writer.set_root_attribute("status", "completed");
    if (!cmd.quiet) {
      const auto series = output_series(sim);
      std::printf("fvpm: %s with correction '%s': %d particles, %ld steps to t = %.6g in %s (%.3g particle-steps/s)\n",
                  sim.flow_case->type().c_str(), sim.correction_type.c_str(), s.size(), s.steps(),
                  s.time() / sim.flow_case->time_scale(), hms(wall).c_str(),
                  wall > 0 ? double(s.size()) * s.steps() / wall : 0.0);
      for (const auto& [k, v] : series)
        if (k.rfind("error_", 0) == 0 || k == "kinetic_energy" || k == "max_speed" || k == "min_spacing" ||
            k == "total_mass")
          std::printf("  %-20s %.6g\n", k.c_str(), v);
      std::printf("fvpm: output written to %s\n", out.c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "\nfvpm: error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitOk;
}

int bench_command(const std::vector<int>& sizes, int steps, const std::string& correction) {
  std::printf("Taylor-Green benchmark, correction '%s', %d steps per size (after 2 warm-up steps)\n",
              correction.c_str(), steps);
  std::printf("%6s %9s %12s %12s %10s %10s %10s\n", "nx", "particles", "s/step", "p-steps/s", "geometry", "fluxes",
              "correction");
  for (int n : sizes) {
    std::optional<Simulation> loaded;
    try {
      loaded.emplace(load_simulation_from_string("[case]\ntype = \"taylor_green\"\n", "bench",
                                        {"discretisation.nx=" + std::to_string(n), "correction.type=" + correction}));
    } catch (const ConfigError& e) {
      std::cerr << "fvpm: error: " << e.what() << "\n";
      return kExitBadInput;
    }
    Solver& s = *loaded->solver;
    for (int k = 0; k < 2; ++k) s.step(1.0);
    const Timers t0 = s.timers();
    const auto w0 = Clock::now();
    for (int k = 0; k < steps; ++k) {
      const Health h = s.step(1.0);
      if (!h.ok) {
        std::fprintf(stderr, "benchmark run broke down: %s\n", h.reason.c_str());
        return kExitBreakdown;
      }
    }
    const double wall = std::chrono::duration<double>(Clock::now() - w0).count();
    const Timers t1 = s.timers();
    const double geo = t1.geometry - t0.geometry, flx = t1.fluxes - t0.fluxes, cor = t1.correction - t0.correction;
    std::printf("%6d %9d %12.4e %12.4e %9.1f%% %9.1f%% %9.1f%%\n", n, s.size(), wall / steps,
                double(s.size()) * steps / wall, 100 * geo / wall, 100 * flx / wall, 100 * cor / wall);
  }
  return kExitOk;
}

}  // namespace fvpm
