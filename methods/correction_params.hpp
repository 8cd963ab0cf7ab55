// Parameters shared by the corrections, read from the [correction] table (units in brackets):
//   cap            largest |delta| as a fraction of the reference velocity U       [U]   0.25
//   kernel_h       smoothing length of the cubic spline W~                          [dx]  1.0 (support 2 dx)
//   wall_term      founding-paper wall term on/off (must be on when there are walls) bool true
//   wall_offset    virtual row offset beyond the wall                               [dx]  0.5
//   wall_radius    radius of the disk that clips L_b                                [dx]  2.0
//   near_surface   distance within which the outward normal part is removed         [dx]  2.0
//   void_max_area  largest enclosed hole treated as a numerical void                [dx^2] 4.0
//   wall_filter    within this distance of a wall the wall-ward component of delta is removed
//                  (shared/notes/verified-free-surface.md §3: without it a correction pushed a
//                  floor particle through the wall in a dam break; within dx it is a one-way
//                  ratchet that disturbs a tank at rest, within 0.25 dx it does not)    [dx]  0.25
//   pair_floor     the kernel-gradient methods (oger, lind) evaluate W~'(r) at max(r, pair_floor):
//                  the cubic spline's gradient vanishes as r -> 0, and so does the top-hat pair force
//                  of FVPM, so nothing resists pairing; with the floor at the gradient's peak
//                  (2/3 h~) a close pair repels at full strength. No effect on pairs farther apart
//                  (a lattice is unchanged). Measured: the Koshizuka dam break with oger ran to
//                  T = 3.06 without it, 4.56 with it; the oscillating tank 30.8 periods / past 60.
//                  A deviation from the published methods; 0 restores them.         [dx]  2/3
//   pair_unprojected  close pairs (r < this) keep their repulsion through the surface rules and the
//                  first cap: the fraction s(r) (1 below half this distance, 0 at it) of a pair's
//                  gradient term is added after the cap and the surface projections, then the total
//                  is capped again. At a free surface the tangential/near-surface projections remove
//                  the pair repulsion of a pair aligned with the surface normal, and the cap (applied
//                  to a raw delta of ~2U at a front tip) scales what remains; such pairs then collapsed
//                  at the front of the Lobovsky dam break (docs/results.md). A pair's repulsion is
//                  equal and opposite, so it does not move the pair's centroid. 0 = off.   [dx]  0
#pragma once

#include "methods/free_surface_rules.hpp"
#include "methods/kernel_sums.hpp"
#include "methods/registry.hpp"

namespace fvpm {

struct CommonParams {
  double cap = 0.25;
  double kernel_h = 1.0;
  WallTermParams wall;
  SurfaceParams surface;
  double wall_filter = 0.25;
  double pair_floor = 2.0 / 3.0;
  double pair_unprojected = 0.5;
};

// `uses_wall_term`: the method has the founding paper's wall term (oger, lind); it may then not be
// switched off in a domain with walls (Oger without it pushes the first row into the wall and blew
// up at t = 0.24 in the reference implementation).
CommonParams read_common_params(const Config& cfg, const CorrectionScales& scales, bool uses_wall_term);

// Scales every delta_i with |delta_i| > cap down to |delta_i| = cap.
void apply_cap(Points& delta, double cap);

// Removes the wall-ward normal component of delta_i for particles closer than `distance` (units of
// dx) to a wall segment (the normal of that segment).
void apply_wall_filter(const CorrectionInput& in, double distance, Points& delta);

}  // namespace fvpm
