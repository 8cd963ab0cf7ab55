#include "methods/free_surface_rules.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <omp.h>

namespace fvpm {

namespace {

double distance_to_box(const Vec2& p, const Vec2& lo, const Vec2& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()}), dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return std::hypot(dx, dy);
}

// Whether the serial answer for the uncovered cell (x, y) of a window is the window's: its
// component among the cells whose coverage is certain (certain(x, y): every particle within R of
// the cell is in the local set) is larger than `max_cells` (then serially and locally larger than
// void_max_area: not a void either way), or reaches the serial grid's border (outside either way),
// or is closed, touching no uncertain uncovered cell (then it is the serial component itself).
// Cells are window indices; a certain cell beyond the window is uncovered (the local set has no
// particle within R of it, and it holds every one there is). in_serial(x, y): inside the serial
// grid. Breadth first (seen is the queue): a large component is known to be large before a path of
// it reaches the uncertain cells. Visits at most max_cells + 1 cells.
template <class Certain, class InSerial>
bool decided_locally(const std::vector<int>& cell, int nx, int ny, int x0, int y0, Certain certain, InSerial in_serial,
                     double max_cells) {
  if (!certain(x0, y0)) return false;
  std::vector<std::array<int, 2>> seen{{x0, y0}};
  for (std::size_t head = 0; head < seen.size(); ++head) {
    const int x = seen[head][0], y = seen[head][1];
    const std::array<int, 2> nb[4] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& q : nb) {
      if (!in_serial(q[0], q[1])) return true;  // the serial border: outside
      const bool inside = q[0] >= 0 && q[0] < nx && q[1] >= 0 && q[1] < ny;
      if (inside && cell[static_cast<std::size_t>(q[1]) * nx + q[0]] == 1) continue;
      if (std::find(seen.begin(), seen.end(), q) != seen.end()) continue;
      if (!certain(q[0], q[1])) return false;
      seen.push_back(q);
      if (static_cast<double>(seen.size()) > max_cells) return true;
    }
  }
  return true;
}

}  // namespace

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

  // Occupancy grid of the union of supports over the particles' bounding box plus a margin. A
  // distributed run's local set paints the window of the serial run's grid that covers it: the
  // cells are placed from the lower corner of all particles (SurfaceGrid::corner), so each cell is
  // the serial run's, at the integer offset (ox, oy), and its coverage the serial one wherever the
  // local set holds every particle within R of it. With SurfaceGrid::all, the whole serial grid.
  const Geometry& g = in.geometry;
  SurfaceGrid* const sg = in.surface_grid;
  const bool window = sg != nullptr && sg->all == nullptr;
  const Points& painted = sg != nullptr && sg->all != nullptr ? *sg->all : in.x;
  const int M = static_cast<int>(painted.cols());
  const double R = 2.0 * in.h;  // top-hat support radius
  const double c = 0.25 * in.dx;
  Vec2 lo = window ? sg->corner : Vec2(painted.rowwise().minCoeff()), hi = painted.rowwise().maxCoeff();
  lo.array() -= R + 3 * c;
  hi.array() += R + 3 * c;
  int ox = 0, oy = 0;  // the window's first cell in the grid from lo
  if (window) {
    const Vec2 own = in.x.rowwise().minCoeff().array() - (R + 3 * c);
    ox = std::max(0, static_cast<int>(std::floor((own.x() - lo.x()) / c)));
    oy = std::max(0, static_cast<int>(std::floor((own.y() - lo.y()) / c)));
  }
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / c)) - ox,
            ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / c)) - oy;
  std::vector<int> cell(static_cast<std::size_t>(nx) * ny, 0);  // 0 uncovered, 1 covered, >= 2 filled (below)
  const int rc = static_cast<int>(std::ceil(R / c));
  // Painted in parallel by strips of rows: each thread paints only its own rows, of every disc that
  // reaches them, so no cell is written by two threads. (x, y): the cell in the grid from lo.
#pragma omp parallel
  {
    const int T = omp_get_num_threads(), t = omp_get_thread_num();
    const int y0 = oy + static_cast<int>(static_cast<long>(ny) * t / T),
              y1 = oy + static_cast<int>(static_cast<long>(ny) * (t + 1) / T);
    for (int i = 0; i < M; ++i) {
      const double px = (painted(0, i) - lo.x()) / c - 0.5, py = (painted(1, i) - lo.y()) / c - 0.5;
      const int cx = static_cast<int>(std::lround(px)), cy = static_cast<int>(std::lround(py));
      const int xa = std::max(ox, cx - rc), xb = std::min(ox + nx - 1, cx + rc);
      for (int y = std::max(y0, cy - rc); y <= std::min(y1 - 1, cy + rc); ++y) {
        const double ddy = (y - py) * c;
        int* row = cell.data() + static_cast<std::ptrdiff_t>(y - oy) * nx;  // row[x - ox]: the cell (x, y)
        // Without a branch, so that the compiler vectorises the row (the same operations per cell).
        for (int x = xa; x <= xb; ++x) {
          const double ddx = (x - px) * c;
          row[x - ox] |= static_cast<int>(ddx * ddx + ddy * ddy < R * R);
        }
      }
    }
  }
  // Each surface particle looks along its outward normal, just beyond its support, for the first
  // uncovered cell; its 4-connected uncovered component is a void when it does not reach the grid
  // (or window) border and its area is at most void_max_area. Each component is filled once, from
  // the first probe that meets it, and only until it proves not to be a void (it reaches the
  // border, or outgrows the area): the whole outside is never filled. Cells filled get 2 + the
  // fill's index; a fill that meets an earlier one's cells is that (open) component again: a
  // closed fill would have taken every cell connected to them.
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
  if (sg) sg->undecided = 0;
  // The serial grid's extent, in the window's cell indices.
  int sx = nx + ox, sy = ny + oy;
  if (window) {
    sx = static_cast<int>(std::ceil((sg->upper.x() + R + 3 * c - lo.x()) / c));
    sy = static_cast<int>(std::ceil((sg->upper.y() + R + 3 * c - lo.y()) / c));
  }
  auto in_serial = [&](int x, int y) { return x + ox >= 0 && x + ox < sx && y + oy >= 0 && y + oy < sy; };
  for (int i = 0; i < N; ++i) {
    if (!in.surface[i]) continue;
    const Vec2 b = g.free_surface_vector(i);
    if (b.norm() == 0.0) continue;
    const Vec2 n = b.normalized();
    const bool relevant = window && distance_to_box(in.x.col(i), sg->box_lo, sg->box_hi) < sg->relevant;
    for (double s = R + 0.5 * c; s <= R + 4.0 * c; s += 0.5 * c) {
      const Vec2 q = Vec2(in.x.col(i)) + s * n;
      const int x = static_cast<int>(std::floor((q.x() - lo.x()) / c)) - ox,
                y = static_cast<int>(std::floor((q.y() - lo.y()) / c)) - oy;
      auto certain = [&](int cx, int cy) {
        const Vec2 centre = lo + c * Vec2(cx + ox + 0.5, cy + oy + 0.5);
        return distance_to_box(centre, sg->box_lo, sg->box_hi) + R < sg->complete;
      };
      if (x < 0 || x >= nx || y < 0 || y >= ny) {  // (serially: the border, or beyond the window)
        if (relevant && in_serial(x, y) && !decided_locally(cell, nx, ny, x, y, certain, in_serial, amax / (c * c)))
          ++sg->undecided;
        break;
      }
      const std::size_t k = static_cast<std::size_t>(y) * nx + x;
      if (cell[k] == 1) continue;  // still covered (grid resolution): look further out
      if (relevant && !decided_locally(cell, nx, ny, x, y, certain, in_serial, amax / (c * c))) ++sg->undecided;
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
