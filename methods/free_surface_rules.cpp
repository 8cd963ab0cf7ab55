#include "methods/free_surface_rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

namespace fvpm {

void classify_surface(const CorrectionContext& in, const SurfaceParams& p, std::vector<SurfaceKind>& kind) {
  const int N = static_cast<int>(in.x.cols());
  kind.assign(N, SurfaceKind::interior);
  bool any = false;
  for (int i = 0; i < N; ++i)
    if (in.surface[i]) {
      kind[i] = in.free_surface_case ? SurfaceKind::physical : SurfaceKind::void_rim;
      any = true;
    }
  if (!any || !in.free_surface_case) return;

  // Occupancy grid of the union of supports over the particles' bounding box plus a margin.
  const Geometry& g = in.geometry;
  const double R = 2.0 * in.h;  // top-hat support radius
  const double c = 0.25 * in.dx;
  Vec2 lo = in.x.rowwise().minCoeff(), hi = in.x.rowwise().maxCoeff();
  lo.array() -= R + 3 * c;
  hi.array() += R + 3 * c;
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / c)), ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / c));
  std::vector<int> cell(static_cast<std::size_t>(nx) * ny, 0);  // 0 uncovered, 1 covered, >= 2 filled (below)
  const int rc = static_cast<int>(std::ceil(R / c));
  // Painted in parallel by strips of rows: each thread paints only its own rows, of every disc that
  // reaches them, so no cell is written by two threads.
#pragma omp parallel
  {
    const int T = omp_get_num_threads(), t = omp_get_thread_num();
    const int y0 = static_cast<int>(static_cast<long>(ny) * t / T), y1 = static_cast<int>(static_cast<long>(ny) * (t + 1) / T);
    for (int i = 0; i < N; ++i) {
      const double px = (in.x(0, i) - lo.x()) / c - 0.5, py = (in.x(1, i) - lo.y()) / c - 0.5;
      const int cx = static_cast<int>(std::lround(px)), cy = static_cast<int>(std::lround(py));
      const int xa = std::max(0, cx - rc), xb = std::min(nx - 1, cx + rc);
      for (int y = std::max(y0, cy - rc); y <= std::min(y1 - 1, cy + rc); ++y) {
        const double ddy = (y - py) * c;
        int* row = cell.data() + static_cast<std::ptrdiff_t>(y) * nx;
        // Without a branch, so that the compiler vectorises the row (the same operations per cell).
        for (int x = xa; x <= xb; ++x) {
          const double ddx = (x - px) * c;
          row[x] |= static_cast<int>(ddx * ddx + ddy * ddy < R * R);
        }
      }
    }
  }
  // Each surface particle looks along its outward normal, just beyond its support, for the first
  // uncovered cell; its 4-connected uncovered component is a void when it does not reach the grid
  // border and its area is at most void_max_area. Each component is filled once, from the first
  // probe that meets it, and only until it proves not to be a void (it reaches the border, or
  // outgrows the area): the whole outside is never filled. Cells filled get 2 + the fill's index;
  // a fill that meets an earlier one's cells is that (open) component again: a closed fill would
  // have taken every cell connected to them.
  const double amax = p.void_max_area * in.dx * in.dx;
  std::vector<char> is_void;  // per fill
  std::vector<int> stack;
  auto fill = [&](std::size_t k0) {
    const int id = static_cast<int>(is_void.size());
    const int mark = 2 + id;
    double area = 0.0;  // c^2 added once per cell, as a whole-grid labelling would
    bool open = false;  // reaches the border or outgrows amax
    cell[k0] = mark;
    stack.assign(1, static_cast<int>(k0));
    while (!stack.empty() && !open) {
      const int k = stack.back();
      stack.pop_back();
      area += c * c;
      const int x = k % nx, y = k / nx;
      if (x == 0 || x == nx - 1 || y == 0 || y == ny - 1 || area > amax) {
        open = true;
        break;
      }
      const int nb[4] = {k - 1, k + 1, k - nx, k + nx};  // all inside: k is not on the border
      for (const int kk : nb) {
        int& v = cell[static_cast<std::size_t>(kk)];
        if (v == 0) {
          v = mark;
          stack.push_back(kk);
        } else if (v >= 2 && v != mark) {
          open = true;  // an earlier fill's cell: the same component, which that fill found open
        }
      }
    }
    is_void.push_back(open ? 0 : 1);
    return id;
  };
  for (int i = 0; i < N; ++i) {
    if (!in.surface[i]) continue;
    const Vec2 b = g.free_surface_vector(i);
    if (b.norm() == 0.0) continue;
    const Vec2 n = b.normalized();
    for (double s = R + 0.5 * c; s <= R + 4.0 * c; s += 0.5 * c) {
      const Vec2 q = Vec2(in.x.col(i)) + s * n;
      const int x = static_cast<int>(std::floor((q.x() - lo.x()) / c)), y = static_cast<int>(std::floor((q.y() - lo.y()) / c));
      if (x < 0 || x >= nx || y < 0 || y >= ny) break;
      const std::size_t k = static_cast<std::size_t>(y) * nx + x;
      if (cell[k] == 1) continue;  // still covered (grid resolution): look further out
      const int id = cell[k] == 0 ? fill(k) : cell[k] - 2;
      if (is_void[static_cast<std::size_t>(id)]) kind[i] = SurfaceKind::void_rim;
      break;
    }
  }
}

void apply_surface_rules(const CorrectionContext& in, const SurfaceParams& p, const std::vector<SurfaceKind>& kind,
                         Points& delta) {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const int N = g.size();
  bool any = false;
  for (int i = 0; i < N; ++i) any = any || kind[i] == SurfaceKind::physical;
  if (!any) return;
  const double near2 = std::pow(p.near_surface * in.dx, 2);
  Points out = delta;
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    if (kind[i] == SurfaceKind::void_rim) continue;
    if (kind[i] == SurfaceKind::physical) {
      const Vec2 n = g.free_surface_vector(i).normalized();
      const Vec2 d = delta.col(i);
      out.col(i) = d - d.dot(n) * n;
      continue;
    }
    if (p.ghosts) continue;  // the ghosts complete the sums instead (surface_ghosts.hpp)
    // Interior particle: nearest physical surface particle within near_surface.
    double best = std::numeric_limits<double>::infinity();
    int js = -1;
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const int j = nl.j[k];
      if (kind[j] != SurfaceKind::physical) continue;
      const double r2 = nl.xij[k].squaredNorm();
      if (r2 < near2 && r2 < best) {
        best = r2;
        js = j;
      }
    }
    if (js < 0) continue;
    const Vec2 n = g.free_surface_vector(js).normalized();
    const Vec2 d = delta.col(i);
    const double dn = d.dot(n);
    if (dn > 0.0) out.col(i) = d - dn * n;
  }
  delta = out;
}

}  // namespace fvpm
