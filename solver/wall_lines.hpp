// The walls of a moment as line cells for the run file's /walls/NNNNNN/ (README.md, "Output") and
// the XDMF description: the segments' end points, each point once (segments of a polyline share
// their joints), and per segment its two point indices and its wall (the case's wall polyline).
#pragma once

#include <cstdint>
#include <vector>

#include "solver/domain.hpp"

namespace fvpm {

struct WallLines {
  std::vector<double> points;       // (M, 2) row-major
  std::vector<std::int64_t> lines;  // (K, 2) row-major, indices into points
  std::vector<std::int32_t> wall;   // (K)
  std::size_t point_count() const { return points.size() / 2; }
  std::size_t line_count() const { return wall.size(); }
};

// Points equal bit for bit are merged (a polyline's joint is the same Vec2 in both segments).
WallLines wall_lines(const std::vector<WallSegment>& segments);

}  // namespace fvpm
