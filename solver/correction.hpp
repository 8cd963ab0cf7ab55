// The particle transport velocity correction interface.
//
// Particles move with  xdot_i = u_i + delta_i  (Quinlan, Lobovsky & Nestor 2014, Eq. 1; docs/numerics.md
// §1); the ALE fluxes account for delta_i exactly, so any delta_i keeps the scheme conservative.
// Implementations live in methods/ and are chosen at run time by correction.type
// (methods/registry.hpp, which also supplies the name).
//
// Contract of compute():
//  - called at both Runge-Kutta stages of every step (context.t the stage time: t^n, then t^n + dt)
//    and by Solver::refresh() at the current state (outputs, the start, a resume);
//  - input: the CorrectionContext below, nothing else;
//  - output: delta (2 x N), overwritten completely, finite, and |delta_i| <= cap() U for every i;
//  - deterministic and independent of the thread count; no state that makes the result depend on
//    how often it was called with the same input.
// verification/tests/test_corrections.cpp runs every registered correction through this contract.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "solver/domain.hpp"
#include "solver/geometry.hpp"
#include "solver/types.hpp"

namespace fvpm {

// Everything a correction sees at one evaluation: the stage and the case's fixed scales.
struct SurfaceGrid;

struct CorrectionContext {
  const Points& x;            // positions (2 x N)
  const Points& u;            // fluid velocity
  const Scalars& volume;      // particle volumes (integrated with the GCL)
  const Geometry& geometry;   // exact geometry at x: neighbours within 2R, wall entries, free-surface vectors
  const Domain& domain;       // walls at the stage time
  const std::vector<char>& surface;  // 1 where the particle has a free-surface vector (free_surface_flags)
  double t;                   // stage time
  double dt;                  // the stable (CFL) step of the current step (not shortened to hit an output)
  double dx;                  // nominal spacing
  double h;                   // FVPM smoothing length (top-hat radius R = 2h)
  double U;                   // reference velocity
  bool free_surface_case;     // false: every free-surface vector is the rim of a numerical void
  // Distributed runs: how the free-surface classification answers on a local set as the serial
  // run does (SurfaceGrid below; methods/free_surface_rules.cpp); nullptr: serially, from x.
  SurfaceGrid* surface_grid = nullptr;
};

// The free-surface classification of a distributed run's local set (docs/parallel.md, "The
// free-surface grid"). Its occupancy grid is the serial run's, started at the lower corner of all
// particles. A particle's classification is exact when its probe's uncovered component is decided
// by cells whose coverage the local set knows; the relevant probes that are not are counted in
// `undecided`, and the caller then classifies again with every particle's position in `all`.
struct SurfaceGrid {
  Vec2 corner = Vec2::Zero(), upper = Vec2::Zero();  // lower and upper corner of all particles (every rank's)
  // The subdomain's box; the particles closer to it than `relevant` have classifications that
  // matter (an owned particle's and its neighbours'); the local set holds every particle closer
  // to it than `complete`.
  Vec2 box_lo = Vec2::Zero(), box_hi = Vec2::Zero();
  double relevant = 0.0, complete = 0.0;
  const Points* all = nullptr;  // every particle's position: the whole serial grid is painted
  int undecided = 0;            // out: relevant probes the local set could not decide
};

class TransportCorrection {
 public:
  explicit TransportCorrection(std::string name) : name_(std::move(name)) {}
  virtual ~TransportCorrection() = default;
  // The registry key (correction.type) it was made under.
  const std::string& name() const { return name_; }
  // Largest |delta| it may return, in units of the reference velocity U (0: delta = 0).
  virtual double cap() const = 0;
  virtual void compute(const CorrectionContext& context, Points& delta) = 0;

 private:
  std::string name_;
};

}  // namespace fvpm
