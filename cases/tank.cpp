#include "cases/tank.hpp"

#include <cmath>

namespace fvpm {

std::vector<WallSegment> box_loop(const Box& b, int wall) {
  const Vec2 p0(b.x0, b.y0), p1(b.x1, b.y0), p2(b.x1, b.y1), p3(b.x0, b.y1);
  return {{p0, p1, wall}, {p1, p2, wall}, {p2, p3, wall}, {p3, p0, wall}};
}

std::vector<WallSegment> obstacle_loop(const Box& b, int wall) {
  const Vec2 p0(b.x0, b.y0), p1(b.x1, b.y0), p2(b.x1, b.y1), p3(b.x0, b.y1);
  return {{p0, p3, wall}, {p3, p2, wall}, {p2, p1, wall}, {p1, p0, wall}};
}

std::vector<Vec2> fill_block(const Box& block, double dx) {
  const int na = static_cast<int>(std::lround((block.x1 - block.x0) / dx));
  const int nb = static_cast<int>(std::lround((block.y1 - block.y0) / dx));
  std::vector<Vec2> pts;
  pts.reserve(static_cast<std::size_t>(na) * nb);
  for (int a = 0; a < na; ++a)
    for (int b = 0; b < nb; ++b) pts.emplace_back(block.x0 + (a + 0.5) * dx, block.y0 + (b + 0.5) * dx);
  return pts;
}

double hydrostatic_pressure(const Tait& eos, double g, double surface, double y) {
  const double gam = eos.gamma, B = eos.B();
  const double q = 1.0 + (gam - 1.0) / gam * eos.rho0 * g * (surface - y) / B;
  return eos.p_background + B * (std::pow(q, gam / (gam - 1.0)) - 1.0);
}

InitialState hydrostatic_block(const Box& block, double dx, const Tait& eos, double g) {
  const std::vector<Vec2> pts = fill_block(block, dx);
  InitialState s;
  const int n = static_cast<int>(pts.size());
  s.x.resize(2, n);
  s.p.resize(n);
  for (int i = 0; i < n; ++i) {
    s.x.col(i) = pts[i];
    s.p[i] = hydrostatic_pressure(eos, g, block.y1, pts[i].y());
  }
  s.u = Points::Zero(2, n);
  return s;
}

}  // namespace fvpm
