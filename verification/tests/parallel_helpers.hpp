// Shared by the domain-decomposition tests (unit and MPI): the jittered lattice whose particles are
// a function of their id (so every rank can recompute any particle), and the brute-force ghost set.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "solver/domain.hpp"
#include "solver/parallel/bisection.hpp"
#include "solver/parallel/halo.hpp"
#include "solver/particles.hpp"

namespace fvpm::test {

inline Domain unit_square(bool px, bool py) {
  Domain d;
  d.periodic[0] = px;
  d.periodic[1] = py;
  return d;
}

// Particle id of an n x n lattice on [0, 1)^2, jittered by up to +-jitter * dx (a per-id seed).
inline Vec2 lattice_point(std::int64_t id, int n, double jitter) {
  const double dx = 1.0 / n;
  std::mt19937_64 rng(static_cast<std::uint64_t>(id) * 7919u + 17u);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const double jx = u(rng), jy = u(rng);
  return {(static_cast<double>(id % n) + 0.5 + jx) * dx, (static_cast<double>(id / n) + 0.5 + jy) * dx};
}

// The whole n x n jittered lattice, particle id = column.
inline Points lattice(int n, double jitter) {
  Points x(2, n * n);
  for (int id = 0; id < n * n; ++id) x.col(id) = lattice_point(id, n, jitter);
  return x;
}

// A displacement of up to +-amplitude per component (the "random motion" before a migration).
inline Vec2 displacement(std::int64_t id, double amplitude, unsigned salt) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(id) * 104729u + salt);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  const double a = u(rng), b = u(rng);
  return {a, b};
}

// Field values as functions of the id, to check that migration and exchanges carry them.
inline double mass_of(std::int64_t id) { return 1.0 + 1e-3 * static_cast<double>(id); }
inline Vec2 momentum_of(std::int64_t id) { return {0.5 * static_cast<double>(id), -0.25 * static_cast<double>(id) - 1.0}; }
inline double volume_of(std::int64_t id) { return 2.0 + 1e-4 * static_cast<double>(id); }

// The state of the given ids at the given positions, fields from the functions above.
inline ParticleState state_of(const std::vector<std::int64_t>& ids, const Points& x) {
  ParticleState s;
  s.resize(static_cast<int>(ids.size()));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    s.x.col(k) = x.col(static_cast<int>(k));
    s.mass[k] = mass_of(ids[k]);
    s.momentum.col(k) = momentum_of(ids[k]);
    s.volume[k] = volume_of(ids[k]);
  }
  return s;
}

// (rank, id, image) of every ghost, found the slow way: every particle, every image, every box.
using GhostKey = std::tuple<int, std::int64_t, int, int>;
inline std::multiset<GhostKey> brute_force_ghosts(const parallel::Decomposition& dec, const Points& x_all,
                                                  const Domain& domain, double w) {
  std::multiset<GhostKey> out;
  for (int j = 0; j < static_cast<int>(x_all.cols()); ++j) {
    const int owner = dec.owner(x_all.col(j));
    for (int kx = -1; kx <= 1; ++kx)
      for (int ky = -1; ky <= 1; ++ky) {
        if ((kx && !domain.periodic[0]) || (ky && !domain.periodic[1])) continue;
        const parallel::Image k{kx, ky};
        const Vec2 p = x_all.col(j) + parallel::image_shift(k, domain);
        for (int r = 0; r < dec.ranks(); ++r) {
          if (r == owner && kx == 0 && ky == 0) continue;
          if (dec.box(r).distance(p) < w) out.insert({r, j, kx, ky});
        }
      }
  }
  return out;
}

}  // namespace fvpm::test
