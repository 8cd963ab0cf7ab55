#include "solver/options.hpp"

#include "solver/config.hpp"

namespace fvpm {

// Every default is the member's initial value in options.hpp (written once).
SolverOptions read_solver_options(const Config& cfg) {
  SolverOptions o;
  o.reconstruction = cfg.get_enum("numerics.reconstruction",
                                  {{"muscl", Reconstruction::muscl}, {"first_order", Reconstruction::first_order}},
                                  o.reconstruction);
  o.limiter = cfg.get_enum(
      "numerics.limiter",
      {{"minmod", Limiter::minmod}, {"van_albada", Limiter::van_albada}, {"unlimited", Limiter::unlimited}}, o.limiter);
  o.dissipation = cfg.get_enum("numerics.dissipation", {{"low", Dissipation::low}, {"full", Dissipation::full}},
                               o.dissipation);
  o.eta = cfg.get_double_in("numerics.eta", 0.0, 1e6, o.eta, true);
  o.gradient_guard = cfg.get_double_in("numerics.gradient_guard", 0.0, 1.0, o.gradient_guard);
  o.viscous = cfg.get_bool("numerics.viscous", o.viscous);
  o.cfl = cfg.get_double_in("time.cfl", 0.0, 1.0, o.cfl, true);
  o.wall_distance_floor = cfg.get_double_in("numerics.wall_distance_floor", 0.0, 1.0, o.wall_distance_floor);
  o.max_void_particles =
      static_cast<int>(cfg.get_int_in("numerics.max_void_particles", 0, 1000000, o.max_void_particles));
  o.min_spacing_stop = cfg.get_double_in("numerics.min_spacing_stop", 0.0, 1.0, o.min_spacing_stop);
  o.wall_penetration_stop = cfg.get_double_in("numerics.wall_penetration_stop", 0.0, 10.0, o.wall_penetration_stop);
  o.wall_standoff = cfg.get_double_in("numerics.wall_standoff", 0.0, 2.0, o.wall_standoff);
  o.pair_standoff = cfg.get_double_in("numerics.pair_standoff", 0.0, 1.0, o.pair_standoff);
  o.body_force = cfg.get_enum("numerics.body_force",
                              {{"well_balanced", BodyForceForm::well_balanced}, {"plain", BodyForceForm::plain}},
                              o.body_force);
  return o;
}

}  // namespace fvpm
