// Building blocks of the free-surface cases (hydrostatic and oscillating tanks, dam breaks): closed
// rectangular wall loops, a liquid block filled with a lattice, and the compressible hydrostatic
// pressure.
//
// The tanks are closed boxes (with a ceiling well above the liquid): the geometry's inside test is
// a crossing parity against closed loops, and an open polyline whose end lies inside a particle's
// support would break the closure sum_j Gamma_ij + sum_b beta_ib + beta_fs = 0 (test_geometry,
// GeometryFreeSurface.DISABLED_WallEndsInsideSupports). A ceiling the liquid never reaches is
// invisible to it.
#pragma once

#include <vector>

#include "solver/case.hpp"
#include "solver/domain.hpp"
#include "solver/eos.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct Box {
  double x0, y0, x1, y1;
};

// Counter-clockwise loop around the box (the fluid inside), segments tagged with `wall`.
std::vector<WallSegment> box_loop(const Box& b, int wall);
// Clockwise loop around the box: an obstacle inside the fluid region (e.g. a gate).
std::vector<WallSegment> obstacle_loop(const Box& b, int wall);

// Lattice points (x0 + (a + 1/2) dx, y0 + (b + 1/2) dx) filling the block.
std::vector<Vec2> fill_block(const Box& block, double dx);

// Pressure of a liquid column at rest under gravity g (> 0, pointing to -y) with the Tait law,
// dp/dy = -rho(p) g and p = p_bg at y = surface:
//   p - p_bg = B [ (1 + (gamma-1)/gamma rho0 g (surface - y) / B)^(gamma/(gamma-1)) - 1 ].
// The density follows from the inverse Tait law (the solver applies it to the initial pressure).
double hydrostatic_pressure(const Tait& eos, double g, double surface, double y);

// Liquid at rest filling `block` on the lattice (fill_block), with the hydrostatic pressure above
// and the free surface at the block's top (the nominal surface, half a spacing above the top row).
InitialState hydrostatic_block(const Box& block, double dx, const Tait& eos, double g);

}  // namespace fvpm
