// How a transport velocity correction is restricted at free surfaces ([F] Sec. III.D, Eq. 8, after
// Jahanbakhsh et al.; [F] = the founding paper, docs/numerics.md "References"; the near-surface rule
// is the reference implementation's, docs/numerics.md "Sources").
//
// 1. Classification. A particle with a free-surface vector beta_fs (|beta_fs| large against its
//    interface area, flagged by the solver) lies on the edge of the union of supports. That edge is
//    a physical free surface, or the rim of a numerical void inside the fluid. The test is
//    geometric, not by graph connectivity (which misclassified most voids in the reference
//    implementation): the union of supports is painted on an occupancy grid (cell dx/4), the
//    uncovered cells are flood-filled from the grid border, and a surface particle whose outward
//    normal beta_fs/|beta_fs| points into an uncovered region that is NOT reached from the border
//    and is smaller than void_max_area (dx^2) is a void (each region met by a normal is filled from
//    there only until it reaches the border or outgrows void_max_area; the same decision as
//    filling the whole outside). In a case without a physical free surface
//    (periodic or closed) every surface particle is a void. On a distributed run's local set
//    (CorrectionContext::surface_grid) the grid is a window of the serial run's, and the probes
//    the local set cannot decide are counted for the caller (docs/parallel.md, "The free-surface
//    grid").
// 2. Physical surface particles keep only the tangential component of delta (Eq. 8 with the normal
//    beta_fs/|beta_fs|; sum_j Gamma_ij alone would include the wall part next to walls).
// 3. Particles within near_surface [dx] of a physical surface particle lose the outward normal
//    component (normal of the nearest surface particle); otherwise the second layer carries the
//    surface outward (a dam-break front 8 % too fast in the reference implementation).
// 4. Void particles keep the full correction, which closes the void.
#pragma once

#include <vector>

#include "solver/correction.hpp"

namespace fvpm {

struct SurfaceParams {
  double near_surface = 2.0;  // units of dx
  double void_max_area = 4.0;  // units of dx^2
  bool ghosts = false;         // correction.surface_ghosts: ghosts complete the sums instead of rule 3.
};

enum class SurfaceKind : char { interior = 0, physical = 1, void_rim = 2 };

void classify_surface(const CorrectionContext& in, const SurfaceParams& p, std::vector<SurfaceKind>& kind);

void apply_surface_rules(const CorrectionContext& in, const SurfaceParams& p, const std::vector<SurfaceKind>& kind,
                         Points& delta);

}  // namespace fvpm
