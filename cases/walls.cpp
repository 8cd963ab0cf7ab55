#include "cases/walls.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace fvpm {

namespace {

Vec2 read_vec2(const Config& cfg, const std::string& key, Vec2 def) {
  const auto v = cfg.get_double_array(key, std::vector<double>{def.x(), def.y()});
  if (v.size() != 2) cfg.fail(key, "expected two numbers [x, y]");
  return {v[0], v[1]};
}

}  // namespace

WallSet read_walls(const Config& cfg, double length, double velocity_scale, double time_scale) {
  WallSet ws;
  const std::size_t n = cfg.table_array_size("walls");
  for (std::size_t w = 0; w < n; ++w) {
    const std::string k = "walls." + std::to_string(w) + ".";
    const auto verts = cfg.get_double_matrix(k + "vertices");
    if (verts.size() < 2) cfg.fail(k + "vertices", "a wall needs at least two vertices");
    std::vector<Vec2> pts;
    for (std::size_t v = 0; v < verts.size(); ++v) {
      if (verts[v].size() != 2) cfg.fail(k + "vertices", "vertex " + std::to_string(v) + " is not a pair [x, y]");
      pts.emplace_back(verts[v][0] * length, verts[v][1] * length);
    }
    WallProperties p;
    const std::string type = cfg.get_choice(k + "type", {"no_slip", "free_slip"}, std::string("no_slip"));
    p.kind = type == "no_slip" ? WallProperties::Kind::no_slip : WallProperties::Kind::free_slip;
    p.velocity = velocity_scale * read_vec2(cfg, k + "velocity", Vec2::Zero());
    p.translation_velocity = velocity_scale * read_vec2(cfg, k + "translation_velocity", Vec2::Zero());
    p.motion_start = time_scale * cfg.get_double(k + "motion_start", 0.0);
    p.motion_end = time_scale * cfg.get_double(k + "motion_end", 0.0);
    if (p.motion_end < p.motion_start) cfg.fail(k + "motion_end", "must not be earlier than motion_start");
    for (std::size_t v = 0; v + 1 < pts.size(); ++v) {
      if ((pts[v + 1] - pts[v]).norm() <= 1e-12 * length)
        cfg.fail(k + "vertices", "vertices " + std::to_string(v) + " and " + std::to_string(v + 1) + " coincide");
      ws.segments.push_back({pts[v], pts[v + 1], static_cast<int>(w)});
    }
    ws.properties.push_back(p);
  }
  return ws;
}

bool inside_walls(const Vec2& p, const std::vector<WallSegment>& segs) { return inside_closed_walls(p, segs); }

void check_orientation(const Config& cfg, const WallSet& ws) {
  for (std::size_t k = 0; k < ws.segments.size(); ++k) {
    const WallSegment& s = ws.segments[k];
    const Vec2 mid = 0.5 * (s.a + s.b);
    const double eps = 1e-6 * s.length();
    const bool left_in = inside_walls(mid - eps * s.normal(), ws.segments);
    const bool right_in = inside_walls(mid + eps * s.normal(), ws.segments);
    if (left_in && !right_in) continue;
    int index = 0;  // segment index within its wall
    for (std::size_t q = 0; q < k; ++q)
      if (ws.segments[q].wall == s.wall) ++index;
    const std::string key = "walls." + std::to_string(s.wall) + ".vertices";
    if (!left_in && !right_in)
      cfg.fail(key, "segment " + std::to_string(index) + " does not bound the fluid (the walls must form closed loops)");
    cfg.fail(key, "segment " + std::to_string(index) +
                      " has the fluid on its right; list vertices with the fluid on the left (counter-clockwise "
                      "around the fluid, clockwise around obstacles)");
  }
}

namespace {

// The index of segment k within its wall (error messages count segments per wall).
int index_in_wall(const WallSet& ws, std::size_t k) {
  int index = 0;
  for (std::size_t q = 0; q < k; ++q)
    if (ws.segments[q].wall == ws.segments[k].wall) ++index;
  return index;
}

std::string vertex_text(const Vec2& p, double length) {
  char b[64];
  std::snprintf(b, sizeof b, "(%.6g, %.6g)", p.x() / length, p.y() / length);
  return b;
}

// p on the closed segment [a, b], to within the area tolerance `tol` (|cross| <= tol |b - a|).
bool on_segment(const Vec2& p, const Vec2& a, const Vec2& b, double tol) {
  const Vec2 d = b - a;
  const double len = d.norm();
  if (std::abs(cross(d, p - a)) > tol * len) return false;
  const double s = d.dot(p - a);
  return s >= -tol * len && s <= len * len + tol * len;
}

// The closed segments [a, b] and [c, d] have a point in common (within tol).
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double tol) {
  const double o1 = cross(b - a, c - a), o2 = cross(b - a, d - a);
  const double o3 = cross(d - c, a - c), o4 = cross(d - c, b - c);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return on_segment(c, a, b, tol) || on_segment(d, a, b, tol) || on_segment(a, c, d, tol) || on_segment(b, c, d, tol);
}

}  // namespace

void check_closed_simple_loops(const Config& cfg, const WallSet& ws, double length) {
  const double tol = 1e-9 * length;
  // Each wall's first and last vertex (segments of one wall are consecutive in ws.segments).
  std::vector<Vec2> first(ws.properties.size()), last(ws.properties.size());
  std::vector<bool> seen(ws.properties.size(), false);
  for (const WallSegment& s : ws.segments) {
    const auto w = static_cast<std::size_t>(s.wall);
    if (!seen[w]) first[w] = s.a;
    seen[w] = true;
    last[w] = s.b;
  }
  // Every polyline end meets another end (of any wall, first or last: a reversed wall closes
  // the loop too, and check_orientation then names it).
  for (std::size_t w = 0; w < first.size(); ++w) {
    if (!seen[w]) continue;
    for (const bool at_last : {false, true}) {
      const Vec2& p = at_last ? last[w] : first[w];
      bool meets = false;
      for (std::size_t v = 0; v < first.size() && !meets; ++v) {
        if (!seen[v]) continue;
        meets = (v != w || at_last) && (p - first[v]).norm() <= tol;  // not the end itself
        meets = meets || ((v != w || !at_last) && (p - last[v]).norm() <= tol);
      }
      if (!meets)
        cfg.fail("walls." + std::to_string(w) + ".vertices",
                 std::string(at_last ? "the last" : "the first") + " vertex " + vertex_text(p, length) +
                     " meets no other wall end: the walls must form closed loops around the fluid");
    }
  }
  auto fail_pair = [&](std::size_t i, std::size_t j, const std::string& how) {
    const WallSegment &p = ws.segments[i], &q = ws.segments[j];
    cfg.fail("walls." + std::to_string(q.wall) + ".vertices",
             "segment " + std::to_string(index_in_wall(ws, i)) + " of wall " + std::to_string(p.wall) + " and segment " +
                 std::to_string(index_in_wall(ws, j)) + " of wall " + std::to_string(q.wall) + " " + how +
                 ": the walls must be simple closed loops");
  };
  for (std::size_t i = 0; i < ws.segments.size(); ++i) {
    const WallSegment& p = ws.segments[i];
    int at_a = 0, at_b = 0;  // other segments ending at p.a, at p.b
    for (std::size_t j = 0; j < ws.segments.size(); ++j) {
      if (j == i) continue;
      const WallSegment& q = ws.segments[j];
      const bool qa_pa = (q.a - p.a).norm() <= tol, qb_pa = (q.b - p.a).norm() <= tol;
      const bool qa_pb = (q.a - p.b).norm() <= tol, qb_pb = (q.b - p.b).norm() <= tol;
      at_a += qa_pa || qb_pa;
      at_b += qa_pb || qb_pb;
      if (j < i) continue;  // each pair once below
      if ((qa_pa || qb_pa) && (qa_pb || qb_pb)) fail_pair(i, j, "join the same two vertices");
      if (qa_pa || qb_pa || qa_pb || qb_pb) {
        // Neighbours at a shared vertex S: they overlap if they leave S in the same direction.
        const Vec2 S = (qa_pa || qb_pa) ? p.a : p.b;
        const Vec2 dp = ((p.a - S).norm() <= tol ? p.b : p.a) - S, dq = ((q.a - S).norm() <= tol ? q.b : q.a) - S;
        if (std::abs(cross(dp, dq)) <= tol * (dp.norm() + dq.norm()) && dp.dot(dq) > 0) fail_pair(i, j, "overlap");
      } else if (segments_meet(p.a, p.b, q.a, q.b, tol)) {
        fail_pair(i, j, "cross or touch");
      }
    }
    if (at_a > 1 || at_b > 1)
      cfg.fail("walls." + std::to_string(p.wall) + ".vertices",
               "the vertex " + vertex_text(at_a > 1 ? p.a : p.b, length) + " of segment " +
                   std::to_string(index_in_wall(ws, i)) + " is shared by more than two segments: the walls must be "
                   "simple closed loops");
  }
}

double distance_to_walls(const Vec2& p, const std::vector<WallSegment>& segs) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& s : segs) best = std::min(best, distance_to_segment(p, s));
  return best;
}

}  // namespace fvpm
