// Numerical options of the flow solver (the [numerics] table of a case file).
#pragma once

namespace fvpm {

enum class Reconstruction { first_order, muscl };
enum class Limiter { unlimited, minmod, van_albada };
// low: Zhang, Hu & Adams (J. Comput. Phys. 2017) low-dissipation limiter, the acoustic
// dissipation rho c (du) in p* is replaced by rho beta (du), beta = min(eta max(du, 0), c).
// full: the plain linearised acoustic Riemann solver (about 25x too dissipative at M = 0.1).
enum class Dissipation { low, full };
// Body forces. well_balanced: the Gamma-moment form consistent with the pressure flux (a discrete
// hydrostatic state is in balance; solver/fluxes.hpp). plain: rho_i V_i g everywhere (cannot hold a
// tank at rest; for comparison only).
enum class BodyForceForm { well_balanced, plain };

struct SolverOptions {
  Reconstruction reconstruction = Reconstruction::muscl;
  Limiter limiter = Limiter::minmod;
  Dissipation dissipation = Dissipation::low;
  double eta = 3.0;              // low-dissipation limiter factor
  double gradient_guard = 0.2;   // fall back to Gamma/V when det M < guard (tr M / 2)^2
  bool viscous = true;
  double cfl = 0.5;              // dt = cfl dx / max(c + |u| + |delta|)
  double wall_distance_floor = 0.1;  // viscous wall distance floor, in dx
  double min_spacing_stop = 0.02;    // stop the run if two particles come closer (in dx)
  // Stop the run when a particle centre lies farther than this (in dx) outside the walls. A
  // Lagrangian particle can sit on a wall line, slightly outside, with a valid geometry (the
  // geometry keeps the part of its support inside the walls and the wall pressure pushes it back;
  // docs/numerics.md, "Sources"); at R outside its support loses the fluid.
  // Every centre outside is counted in the wall_crossings diagnostic.
  double wall_penetration_stop = 0.5;
  // Wall standoff (in dx): a particle centre closer than this to a wall does not move further
  // towards it; the wall-ward normal component of its transport velocity (relative to the wall) is
  // removed. A kinematic ALE constraint, conservative like any transport velocity: the fluid still
  // presses on the wall through the fluxes. Without it, slow wall-ward drift in thin layers (a
  // dam-break front, pressure ~ 0) carries centres through walls, because the top-hat volume and so
  // the pressure barely react to a centre approaching a wall (docs/numerics.md, "Sources").
  double wall_standoff = 0.25;
  // Pair standoff (in dx; 0 = off): for a pair closer than this whose transport velocities close,
  // the closing component along x_ij is removed, half from each (the pair's mean transport
  // velocity is kept); after the corrections and the wall standoff, which it respects
  // (solver/pair_standoff.hpp, docs/numerics.md §8a). Off by default (docs/results.md).
  double pair_standoff = 0.0;
  // In a case without a physical free surface, particles with a free-surface vector are the rim of a
  // numerical void. A few (a corner briefly uncovered) are logged as void events and tolerated;
  // more than this stops the run.
  int max_void_particles = 4;
  BodyForceForm body_force = BodyForceForm::well_balanced;
};

}  // namespace fvpm

namespace fvpm {
class Config;
// Reads the [numerics] table and time.cfl (all keys optional, defaults as above).
SolverOptions read_solver_options(const Config& cfg);
}  // namespace fvpm
