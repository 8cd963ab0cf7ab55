// The extension `fvpm._core` of the `fvpm` Python package (python/fvpm/): the solver, the case loader, the error norms and `fvpm run`, through
// the same wiring as the executable (app/simulation.hpp), so a run from Python gives the CLI's
// numbers. The API is documented in kModuleDocHead below, in the pybind11 doc arguments (help(fvpm)),
// in the stubs python/fvpm/_core.pyi (kept equal to this file by python/tests/test_docs_and_stubs.py)
// and in README.md ("Python module"). The run-file reader fvpm.open_run is Python (fvpm/_reader.py).
#include <pybind11/pybind11.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/run.hpp"
#include "app/run_file.hpp"
#include "app/simulation.hpp"
#include "cases/registry.hpp"
#include "methods/registry.hpp"
#include "solver/run_driver.hpp"
#include "solver/run_file_schema.hpp"
#include "verification/error_norms.hpp"
#include "verification/series_compare.hpp"

namespace py = pybind11;

namespace {

// The module docstring; the particle fields' lines are generated from the schema's field table
// (solver/run_file_schema.hpp), whose labels are the properties' and the datasets' names.
const char* kModuleDocHead = R"(fvpm._core: the compiled part of fvpm (the names are re-exported by fvpm).

Simulation(case_file, overrides=[])
Simulation.from_string(text, name="string", overrides=[])
    Load a TOML case (overrides as "table.key=value", like `fvpm run --set`). Bad input raises
    fvpm.ConfigError (a ValueError) with attributes file, key, reason.
  step(dt_max=inf) -> (ok, reason)   one step of min(stable dt, dt_max); a breakdown is undone
  run(until=None) -> {"ok", "reason", "time"}
      advance to solver time `until` (default: end_time) on the schedule of `fvpm run` (the same
      run driver): steps end exactly at the case's output and series times and the state is
      refreshed there, so the trajectory is the CLI's bit for bit; stops at a breakdown (the last
      good state, refreshed). Stopping at a time off the schedule, or step(), leaves it.
  refresh()          recompute geometry, primitives and transport velocity at the current state
                     (once: a state run() or series() has refreshed is not refreshed again)
  series() -> dict   refresh, then the /series/ scalars the CLI writes at an output
  time, steps, end_time, output_interval, time_scale, dx, size, case_type, correction_type,
  config_text (the resolved TOML)
  The particle fields, NumPy copies named as the snapshot datasets of a run file:
@FIELDS@  surface (N,) int flags, beta_fs and beta_wall (sum over wall entries) (N, 2), gamma_area
  (N,) = sum_j |Gamma_ij|: geometry of the last evaluation (diagnostics)
  transport_velocity and correction_velocity are from the last evaluation (the last stage of the
  last step, or refresh()); call refresh() first to get them at the current state.

flow_errors(u, u_exact, p, p_exact, amplitude) -> {"L1", "L2", "Linf", "decay", "pressure_L2"}
compare_series(t, v, ref_t, ref_v, t0=-inf, t1=inf, band_lo=None, band_hi=None)
    -> {"t_begin", "t_end", "samples", "rms", "max", "peak", "peak_time", "ref_peak",
        "ref_peak_time", "band_fraction"}: a simulated history against a reference one
    (verification/series_compare.hpp); band_lo/band_hi are (t, v) pairs of the band's curves
arrival_time(t, v, threshold) -> first time v reaches threshold (linear interpolation), NaN if never
cases(), methods() -> names of the case types and transport velocity corrections
run(case_file, overrides=[], out="", quiet=True) -> exit status of `fvpm run`
resume(path, end=None, quiet=True) -> exit status of `fvpm resume`
Run files (schema in README.md; versions 1 to 4 are read), through the code's own HDF5 reader; a
missing, damaged or foreign file raises fvpm.RunFileError (an OSError) naming the file:
  read_run(path) -> {"schema_version", "attributes", "series"}: root attributes, /series/ arrays
  read_snapshot(path, index=-1) -> {"index", "attributes", "fields"}: one snapshot (-1: the last)
  snapshot_fields() -> [(name, shape, description)]: the table of snapshot fields

All times are solver time (case time units times time_scale).
)";

std::string shape_of(const fvpm::SnapshotField& f) { return f.components == 2 ? "(N, 2)" : "(N,)"; }

std::string module_doc() {
  std::string fields;
  for (const fvpm::SnapshotField& f : fvpm::snapshot_fields())
    fields += "    " + std::string(f.name) + " " + shape_of(f) + ": " +
              std::string(f.description) + "\n";
  std::string doc = kModuleDocHead;
  doc.replace(doc.find("@FIELDS@"), 8, fields);
  return doc;
}

// Simulation.run()'s hooks: nothing is written; after each step a pending signal (Ctrl-C) stops the run.
class InterruptibleRun final : public fvpm::RunHooks {
 public:
  bool after_step() override {
    py::gil_scoped_acquire gil;
    return PyErr_CheckSignals() == 0;  // on a signal the Python error stays set for run() to raise
  }
};

// The Python-side simulation: the loaded Simulation and the run driver of `fvpm run`
// (solver/run_driver.hpp), kept across run() calls so that the schedule continues.
class PySimulation {
 public:
  explicit PySimulation(fvpm::Simulation sim)
      : sim_(std::move(sim)), driver_(std::make_unique<fvpm::RunDriver>(*sim_.solver, sim_.settings)) {}

  fvpm::Solver& solver() { return *sim_.solver; }
  fvpm::Simulation& sim() { return sim_; }

  py::tuple step(double dt_max) {
    fvpm::Health h;
    {
      py::gil_scoped_release release;
      h = driver_->step(dt_max);
    }
    return py::make_tuple(h.ok, h.reason);
  }

  py::dict run(std::optional<double> until) {
    fvpm::DriverResult r;
    {
      py::gil_scoped_release release;
      InterruptibleRun hooks;
      r = driver_->run(hooks, until.value_or(sim_.settings.end));
    }
    if (r.interrupted) throw py::error_already_set();
    py::dict d;
    d["ok"] = r.health.ok;
    d["reason"] = r.health.reason;
    d["time"] = solver().time();
    return d;
  }

  void refresh() {
    py::gil_scoped_release release;
    driver_->refresh();
  }

  py::dict series() {
    std::vector<std::pair<std::string, double>> v;
    {
      py::gil_scoped_release release;
      driver_->refresh();
      v = fvpm::output_series(sim_);
    }
    py::dict d;
    for (const auto& [k, x] : v) d[py::str(k)] = x;
    return d;
  }

 private:
  fvpm::Simulation sim_;
  std::unique_ptr<fvpm::RunDriver> driver_;
};

// Eigen's 2 x N column-major storage is exactly an N x 2 row-major array.
py::array_t<double> points_array(const fvpm::Points& p) {
  const py::ssize_t n = p.cols();
  py::array_t<double> a({n, py::ssize_t(2)});
  if (n > 0) std::memcpy(a.mutable_data(), p.data(), sizeof(double) * 2 * std::size_t(n));
  return a;
}

py::array_t<double> scalars_array(const fvpm::Scalars& s) {
  const py::ssize_t n = s.size();
  py::array_t<double> a(n);
  if (n > 0) std::memcpy(a.mutable_data(), s.data(), sizeof(double) * std::size_t(n));
  return a;
}

// A snapshot field of the solver's current state as a NumPy copy: (N, 2) or (N,) float64, or (N,) int64.
py::array field_array(const fvpm::SnapshotField& f, const fvpm::Solver& s) {
  const py::ssize_t n = s.size();
  if (f.integers != nullptr) {
    py::array_t<std::int64_t> a(n);
    if (n > 0) std::memcpy(a.mutable_data(), f.integers(s), sizeof(std::int64_t) * std::size_t(n));
    return a;
  }
  py::array_t<double> a = f.components == 2 ? py::array_t<double>({n, py::ssize_t(2)}) : py::array_t<double>(n);
  if (n > 0) std::memcpy(a.mutable_data(), f.real(s), sizeof(double) * std::size_t(n) * std::size_t(f.components));
  return a;
}

// A dataset read back by the run-file reader, as a NumPy array of its shape and kind.
py::array stored_array(const fvpm::Hdf5Array& d) {
  std::vector<py::ssize_t> shape{py::ssize_t(d.rows)};
  if (d.rank == 2) shape.push_back(py::ssize_t(d.cols));
  if (d.integer) {
    py::array_t<std::int64_t> a(shape);
    if (!d.integers.empty()) std::memcpy(a.mutable_data(), d.integers.data(), sizeof(std::int64_t) * d.integers.size());
    return a;
  }
  py::array_t<double> a(shape);
  if (!d.real.empty()) std::memcpy(a.mutable_data(), d.real.data(), sizeof(double) * d.real.size());
  return a;
}

py::dict read_run(const std::string& path) {
  fvpm::RunFile rf;
  {
    py::gil_scoped_release release;
    rf = fvpm::read_run_file(path);
  }
  py::dict attributes, series;
  for (const auto& [k, v] : rf.text) attributes[py::str(k)] = v;
  for (const auto& [k, v] : rf.number) attributes[py::str(k)] = v;
  for (const auto& [k, v] : rf.series) series[py::str(k)] = py::array_t<double>(py::ssize_t(v.size()), v.data());
  py::dict d;
  d["schema_version"] = rf.schema_version;
  d["attributes"] = attributes;
  d["series"] = series;
  return d;
}

py::dict read_snapshot(const std::string& path, int index) {
  fvpm::Snapshot snap;
  {
    py::gil_scoped_release release;
    const int i = index < 0 ? fvpm::last_snapshot_index(path) : index;
    if (i < 0) throw fvpm::Hdf5Error(path + ": no snapshot");
    snap = fvpm::read_snapshot(path, i);
  }
  py::dict attributes, fields;
  for (const auto& [k, v] : snap.attributes) attributes[py::str(k)] = v;
  for (const auto& [k, v] : snap.fields) fields[py::str(k)] = stored_array(v);
  py::dict d;
  d["index"] = snap.index;
  d["attributes"] = attributes;
  d["fields"] = fields;
  return d;
}

using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

fvpm::Points to_points(const InArray& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(std::string(name) + " must have shape (N, 2)");
  fvpm::Points p(2, a.shape(0));
  if (a.shape(0) > 0) std::memcpy(p.data(), a.data(), sizeof(double) * 2 * std::size_t(a.shape(0)));
  return p;
}

fvpm::Scalars to_scalars(const InArray& a, const char* name) {
  if (a.ndim() != 1) throw py::value_error(std::string(name) + " must have shape (N,)");
  fvpm::Scalars s(a.shape(0));
  if (a.shape(0) > 0) std::memcpy(s.data(), a.data(), sizeof(double) * std::size_t(a.shape(0)));
  return s;
}

py::dict flow_errors(const InArray& u, const InArray& ue, const InArray& p, const InArray& pe, double amplitude) {
  const fvpm::Points U = to_points(u, "u"), Ue = to_points(ue, "u_exact");
  const fvpm::Scalars P = to_scalars(p, "p"), Pe = to_scalars(pe, "p_exact");
  if (Ue.cols() != U.cols() || P.size() != U.cols() || Pe.size() != U.cols())
    throw py::value_error("u, u_exact, p and p_exact must have the same number of particles");
  const fvpm::FlowErrors e = fvpm::flow_errors(U, Ue, P, Pe, amplitude);
  py::dict d;
  d["L1"] = e.L1;
  d["L2"] = e.L2;
  d["Linf"] = e.Linf;
  d["decay"] = e.decay;
  d["pressure_L2"] = e.pressure_L2;
  return d;
}

// fvpm.ConfigError, created at import; the module keeps it alive for the life of the process.
PyObject* g_config_error = nullptr;


// Exceptions: fvpm.ConfigError (bad case input) and fvpm.RunFileError (an unreadable run file).
void bind_errors(py::module_& m) {
  g_config_error = py::exception<fvpm::ConfigError>(m, "ConfigError", PyExc_ValueError).release().ptr();
  py::setattr(g_config_error, "__doc__",
              py::str("Bad case input (file, key, reason); the message names all three."));
  py::register_exception_translator([](std::exception_ptr ep) {
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const fvpm::ConfigError& e) {
      py::object err = py::reinterpret_borrow<py::object>(g_config_error)(e.what());
      err.attr("file") = e.file();
      err.attr("key") = e.key();
      err.attr("reason") = e.reason();
      PyErr_SetObject(g_config_error, err.ptr());
    }
  });

  py::object run_file_error = py::register_exception<fvpm::Hdf5Error>(m, "RunFileError", PyExc_OSError);
  py::setattr(run_file_error, "__doc__",
              py::str("A run file that is missing, not HDF5, damaged or not an fvpm run file; the message names it."));
}

// fvpm.Simulation: the case, the solver and the run driver; one property per snapshot field.
void bind_simulation(py::module_& m) {
  py::class_<PySimulation> simulation(m, "Simulation", "A loaded case with its solver (see the module docstring).");
  // The particle fields: one property per entry of the schema's field table.
  for (const fvpm::SnapshotField& f : fvpm::snapshot_fields()) {
    const std::string name(f.name), doc = std::string(f.description) + ", " + shape_of(f);
    simulation.def_property_readonly(
        name.c_str(), [f](PySimulation& s) { return field_array(f, s.solver()); }, doc.c_str());
  }
  simulation
      .def(py::init([](const std::string& case_file, const std::vector<std::string>& overrides) {
             return PySimulation(fvpm::load_simulation(case_file, overrides));
           }),
           py::arg("case_file"), py::arg("overrides") = std::vector<std::string>{},
           "Load a TOML case file with overrides \"table.key=value\"; raises ConfigError on bad input.")
      .def_static(
          "from_string",
          [](const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
            return PySimulation(fvpm::load_simulation_from_string(text, name, overrides));
          },
          py::arg("text"), py::arg("name") = "string", py::arg("overrides") = std::vector<std::string>{},
          "Load a case from TOML text (`name` stands for the file in error messages).")
      .def("step", &PySimulation::step, py::arg("dt_max") = std::numeric_limits<double>::infinity(),
           "One step of min(stable dt, dt_max) -> (ok, reason); a breakdown leaves the last good state.")
      .def("run", &PySimulation::run, py::arg("until") = py::none(),
           "Advance to solver time `until` (default end_time) like `fvpm run` -> {ok, reason, time}.")
      .def("refresh", &PySimulation::refresh,
           "Recompute geometry, primitives and transport velocity at the current state (once per state).")
      .def("series", &PySimulation::series, "Refresh, then the /series/ scalars of an output -> dict.")
      .def_property_readonly("time", [](PySimulation& s) { return s.solver().time(); },
                             "Solver time of the current state.")
      .def_property_readonly("steps", [](PySimulation& s) { return s.solver().steps(); },
                             "Steps taken since the start.")
      .def_property_readonly("end_time", [](PySimulation& s) { return s.sim().settings.end; },
                             "The case's end time (solver time: time.end times time_scale).")
      .def_property_readonly("output_interval", [](PySimulation& s) { return s.sim().settings.output_interval; },
                             "Interval between outputs (solver time).")
      .def_property_readonly("time_scale", [](PySimulation& s) { return s.sim().flow_case->time_scale(); },
                             "Solver time per case time unit.")
      .def_property_readonly("dx", [](PySimulation& s) { return s.solver().dx(); },
                             "Initial particle spacing (solver length units).")
      .def_property_readonly("size", [](PySimulation& s) { return s.solver().size(); },
                             "Number of particles N.")
      .def_property_readonly("case_type", [](PySimulation& s) { return s.sim().flow_case->type(); },
                             "The case type (case.type, one of cases()).")
      .def_property_readonly("correction_type", [](PySimulation& s) { return s.sim().correction_type; },
                             "The transport velocity correction (correction.type, one of methods()).")
      .def_property_readonly("config_text", [](PySimulation& s) { return s.sim().config.resolved_text(); },
                             "The resolved TOML of the case (overrides applied), as stored in a run file.")
      .def_property_readonly("surface",
                             [](PySimulation& s) {
                               const auto& f = s.solver().surface_flags();
                               py::array_t<int> a(py::ssize_t(f.size()));
                               for (std::size_t i = 0; i < f.size(); ++i) a.mutable_data()[i] = f[i];
                               return a;
                             },
                             "Free-surface flags (N,) int of the last evaluation (geometry diagnostic).")
      .def_property_readonly("beta_fs",
                             [](PySimulation& s) {
                               const auto& g = s.solver().geometry();
                               fvpm::Points p(2, g.size());
                               for (int i = 0; i < g.size(); ++i) p.col(i) = g.free_surface_vector(i);
                               return points_array(p);
                             },
                             "Free-surface vectors beta_fs (N, 2) of the last evaluation (geometry diagnostic).")
      .def_property_readonly("beta_wall",
                             [](PySimulation& s) {
                               const auto& g = s.solver().geometry();
                               fvpm::Points p = fvpm::Points::Zero(2, g.size());
                               for (int i = 0; i < g.size(); ++i)
                                 for (const fvpm::WallEntry& we : g.wall_entries(i)) p.col(i) += we.beta;
                               return points_array(p);
                             },
                             "Wall vectors beta_wall (N, 2), summed over each particle's wall entries, of the last evaluation.")
      .def_property_readonly("gamma_area",
                             [](PySimulation& s) {
                               const auto& g = s.solver().geometry();
                               fvpm::Scalars a = fvpm::Scalars::Zero(g.size());
                               for (int i = 0; i < g.size(); ++i)
                                 for (int k = g.neighbours().start[i]; k < g.neighbours().start[i + 1]; ++k) a[i] += g.gamma(k).norm();
                               return scalars_array(a);
                             },
                             "sum_j |Gamma_ij| (N,) of the last evaluation (geometry diagnostic).")
      .def("__repr__", [](PySimulation& s) {
        return "<fvpm.Simulation " + s.sim().flow_case->type() + ", correction " + s.sim().correction_type + ", " +
               std::to_string(s.solver().size()) + " particles, t = " + std::to_string(s.solver().time()) + ">";
      }, "The case type, correction, particle count and time.");
}

// The harness's measures: error norms and time-series comparisons.
void bind_verification(py::module_& m) {
  m.def("flow_errors", &flow_errors, py::arg("u"), py::arg("u_exact"), py::arg("p"), py::arg("p_exact"),
        py::arg("amplitude"),
        "Error norms of (N, 2) velocities and (N,) pressures against an exact field (verification/error_norms.hpp)"
        " -> {L1, L2, Linf, decay, pressure_L2}.");
  m.def(
      "compare_series",
      [](std::vector<double> t, std::vector<double> v, std::vector<double> rt, std::vector<double> rv, double t0,
         double t1, std::optional<std::pair<std::vector<double>, std::vector<double>>> lo,
         std::optional<std::pair<std::vector<double>, std::vector<double>>> hi) {
        const fvpm::TimeSeries sim{std::move(t), std::move(v), "simulated series"};
        const fvpm::TimeSeries ref{std::move(rt), std::move(rv), "reference series"};
        if (lo.has_value() != hi.has_value()) throw py::value_error("compare_series: give both band_lo and band_hi");
        fvpm::SeriesComparison c;
        if (lo) {
          const fvpm::TimeSeries l{lo->first, lo->second, "band_lo"}, h{hi->first, hi->second, "band_hi"};
          c = fvpm::compare_series(sim, ref, t0, t1, l, h);
        } else {
          c = fvpm::compare_series(sim, ref, t0, t1);
        }
        py::dict d;
        d["t_begin"] = c.t_begin;
        d["t_end"] = c.t_end;
        d["samples"] = c.samples;
        d["rms"] = c.rms;
        d["max"] = c.max;
        d["peak"] = c.peak;
        d["peak_time"] = c.peak_time;
        d["ref_peak"] = c.ref_peak;
        d["ref_peak_time"] = c.ref_peak_time;
        d["band_fraction"] = c.band_fraction;
        return d;
      },
      py::arg("t"), py::arg("v"), py::arg("ref_t"), py::arg("ref_v"),
      py::arg("t0") = -std::numeric_limits<double>::infinity(),
      py::arg("t1") = std::numeric_limits<double>::infinity(), py::arg("band_lo") = py::none(),
      py::arg("band_hi") = py::none(),
      "A simulated time history against a reference (verification/series_compare.hpp): RMS and max of the"
      " difference at the simulated outputs (reference interpolated linearly), peaks and their times, the"
      " share of outputs inside an optional band. Malformed input raises ValueError.");
  m.def(
      "arrival_time",
      [](std::vector<double> t, std::vector<double> v, double threshold) {
        return fvpm::arrival_time(fvpm::TimeSeries{std::move(t), std::move(v), "series"}, threshold);
      },
      py::arg("t"), py::arg("v"), py::arg("threshold"),
      "First time v reaches threshold from below (linear interpolation between outputs); NaN if never.");
}

// The registries and the commands of the executable.
void bind_commands(py::module_& m) {
  m.def("cases", [] { return fvpm::cases().names(); }, "Names of the case types (case.type).");
  m.def("methods", [] { return fvpm::corrections().names(); },
        "Names of the transport velocity corrections (correction.type).");
  m.def(
      "run",
      [](const std::string& case_file, const std::vector<std::string>& overrides, const std::string& out,
         bool quiet) {
        const fvpm::RunCommand cmd{case_file, overrides, out, quiet};
        py::gil_scoped_release release;
        return fvpm::run_command(cmd);
      },
      py::arg("case_file"), py::arg("overrides") = std::vector<std::string>{}, py::arg("out") = "",
      py::arg("quiet") = true,
      "`fvpm run` -> exit status (0 ok, 1 runtime error, 2 bad input, 3 breakdown).");
  m.def(
      "resume",
      [](const std::string& path, std::optional<double> end, bool quiet) {
        fvpm::ResumeCommand cmd{path, {}, quiet};
        if (end) {
          std::ostringstream o;
          o.precision(17);
          o << "time.end=" << *end;
          cmd.overrides.push_back(o.str());
        }
        py::gil_scoped_release release;
        return fvpm::resume_command(cmd);
      },
      py::arg("path"), py::arg("end") = py::none(), py::arg("quiet") = true,
      "`fvpm resume` -> exit status: continue the run in `path` from its last snapshot, to `end` (case time "
      "units) if given.");
}

// Run files through the code's reader (app/run_file.hpp); fvpm.open_run (h5py) is fvpm/_reader.py.
void bind_run_files(py::module_& m) {
  m.def("read_run", &read_run, py::arg("path"),
        "A run file's root attributes and /series/ -> {schema_version, attributes, series} (RunFileError if unreadable).");
  m.def("read_snapshot", &read_snapshot, py::arg("path"), py::arg("index") = -1,
        "One snapshot of a run file (-1: the last) -> {index, attributes, fields} (RunFileError if unreadable).");
  m.def(
      "snapshot_fields",
      [] {
        py::list out;
        for (const fvpm::SnapshotField& f : fvpm::snapshot_fields())
          out.append(py::make_tuple(std::string(f.name), shape_of(f), std::string(f.description)));
        return out;
      },
      "The snapshot fields: (name, shape, description); name = dataset = Simulation property.");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = module_doc();
  m.attr("__version__") = FVPM_VERSION;
  bind_errors(m);
  bind_simulation(m);
  bind_verification(m);
  bind_commands(m);
  bind_run_files(m);
}
