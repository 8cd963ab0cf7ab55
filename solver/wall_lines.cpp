#include "solver/wall_lines.hpp"

#include <map>
#include <utility>

namespace fvpm {

WallLines wall_lines(const std::vector<WallSegment>& segments) {
  WallLines out;
  std::map<std::pair<double, double>, std::int64_t> index;
  auto point = [&](const Vec2& p) {
    const auto [it, added] = index.try_emplace({p.x(), p.y()}, static_cast<std::int64_t>(out.point_count()));
    if (added) {
      out.points.push_back(p.x());
      out.points.push_back(p.y());
    }
    return it->second;
  };
  for (const WallSegment& s : segments) {
    out.lines.push_back(point(s.a));
    out.lines.push_back(point(s.b));
    out.wall.push_back(static_cast<std::int32_t>(s.wall));
  }
  return out;
}

}  // namespace fvpm
