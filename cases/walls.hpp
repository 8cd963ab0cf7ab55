// Walls from a case file: polylines of segments with a type, read from the [[walls]] array.
//
//   [[walls]]
//   vertices = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]   # polyline, case length units
//   type = "no_slip"             # "no_slip" or "free_slip"
//   velocity = [0.0, 0.0]        # sliding velocity of the surface (moving lid); the wall stays put
//   translation_velocity = [0.0, 0.0]  # prescribed rigid motion of the wall (e.g. a gate) ...
//   motion_start = 0.0           # ... between these times (case time units)
//   motion_end = 0.0
//
// Orientation: list the vertices with the fluid on the LEFT of each segment (counter-clockwise
// around the fluid for an outer boundary, clockwise around an obstacle); the outward normal is
// then the tangent rotated by -90 degrees. For closed domains check_orientation() verifies this
// and reports the offending wall and segment.
#pragma once

#include <vector>

#include "solver/case.hpp"
#include "solver/config.hpp"
#include "solver/domain.hpp"

namespace fvpm {

struct WallSet {
  std::vector<WallSegment> segments;
  std::vector<WallProperties> properties;  // indexed by WallSegment::wall
};

// Vertices are read in units of `length`, velocities of `velocity_scale`, times of `time_scale`.
WallSet read_walls(const Config& cfg, double length, double velocity_scale, double time_scale);

// Even-odd inside test against all segments (closed wall loops).
bool inside_walls(const Vec2& p, const std::vector<WallSegment>& segments);

// For closed domains: the fluid must be on the left of every segment.
void check_orientation(const Config& cfg, const WallSet& walls);

// For closed domains, before check_orientation (whose inside test assumes simple closed loops):
// every end of a wall's polyline meets an end of another wall (or its own other end): the
// polylines chain into closed loops; and no two segments meet except consecutive ones at their shared vertex (no
// crossing, touching or folding back). `length` scales the coincidence tolerance.
void check_closed_simple_loops(const Config& cfg, const WallSet& walls, double length);

double distance_to_walls(const Vec2& p, const std::vector<WallSegment>& segments);

}  // namespace fvpm
