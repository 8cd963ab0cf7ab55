#include "solver/fluxes.hpp"

#include <algorithm>
#include <cmath>
#include <Eigen/Dense>

namespace fvpm {

namespace {

// Limited increment for the half-step extrapolation: a = slope along x_ij, b = phi_j - phi_i.
struct Unlimited {
  double operator()(double a, double) const { return a; }
};
struct Minmod {  // written for selects, not branches: the sign test is unpredictable
  double operator()(double a, double b) const {
    const double m = std::min(std::abs(a), std::abs(b));
    return a * b > 0.0 ? std::copysign(m, a) : 0.0;
  }
};
struct VanAlbada {
  double operator()(double a, double b) const {
    const double ab = a * b;
    if (ab <= 0.0) return 0.0;
    return ab * (a + b) / (a * a + b * b);
  }
};
struct FirstOrder {};

}  // namespace

// What one particle gathers: the rates and the Gamma-moment body force (added last).
struct FluxEvaluator::Gathered {
  double dm = 0.0, dv = 0.0;
  Vec2 dp = Vec2::Zero();
  Vec2 sg = Vec2::Zero();  // Gamma-moment body force
};

void FluxEvaluator::evaluate(const FluxInput& in, Rates& out) {
  gradients(in);
  const int M = static_cast<int>(in.geometry.neighbours().j.size());
  fmass_.resize(M);  // every entry is written by its pair (zero for a pair without a face)
  fmom_.resize(M);
  if (opt_.reconstruction == Reconstruction::first_order) {
    pair_fluxes(in, FirstOrder{});
  } else {
    switch (opt_.limiter) {
      case Limiter::unlimited: pair_fluxes(in, Unlimited{}); break;
      case Limiter::minmod: pair_fluxes(in, Minmod{}); break;
      case Limiter::van_albada: pair_fluxes(in, VanAlbada{}); break;
    }
  }
  gather(in, out);
}

// Renormalised gradients of rho and u, falling back to Gamma/V where M_i is badly conditioned.
void FluxEvaluator::gradients(const FluxInput& in) {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const int N = g.size();
  const Primitives& pr = in.prim;
  grad_rho_.resize(N);
  grad_u_.resize(N);
  int guards = 0;
  const bool need_grad = opt_.reconstruction == Reconstruction::muscl || (opt_.viscous && in.mu > 0.0);
#pragma omp parallel for schedule(static) reduction(+ : guards)
  for (int i = 0; i < N; ++i) {
    if (!need_grad) {
      grad_rho_[i].setZero();
      grad_u_[i].setZero();
      continue;
    }
    Mat2 Mi = Mat2::Zero(), Gu = Mat2::Zero();
    Vec2 gr = Vec2::Zero();
    const double rhoi = pr.rho[i];
    const Vec2 ui = pr.u.col(i);
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const int j = nl.j[k];
      const Vec2 G = 0.5 * g.gamma(k);
      Mi += G * nl.xij[k].transpose();
      gr += (pr.rho[j] - rhoi) * G;
      Gu += (Vec2(pr.u.col(j)) - ui) * G.transpose();
    }
    const double tr = 0.5 * Mi.trace();
    const double det = Mi.determinant();
    if (det > opt_.gradient_guard * tr * tr && det > 0.0) {
      const Mat2 Minv = Mi.inverse();
      grad_rho_[i] = Minv * gr;
      grad_u_[i] = Gu * Minv.transpose();
    } else {
      ++guards;
      const double iv = 1.0 / in.volume[i];
      grad_rho_[i] = gr * iv;
      grad_u_[i] = Gu * iv;
    }
  }
  guard_count_ = guards;
}

// The pair fluxes of i's entries (each pair computed once by pair_fluxes), the GCL of the split
// faces and the pair part of the Gamma-moment body force.
void FluxEvaluator::gather_pairs(const FluxInput& in, int i, Gathered& a) const {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const Primitives& pr = in.prim;
  const Vec2 xdi = in.xdot.col(i);
  const double rhoi = pr.rho[i];
  const Vec2 gvec = in.body_force;
  const bool gravity = gvec.squaredNorm() > 0.0;
  for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
    a.dm -= fmass_[k];
    a.dp -= fmom_[k];
    a.dv += g.one_sided(k).dot(xdi) - g.other_side(k).dot(Vec2(in.xdot.col(nl.j[k])));
    if (gravity) {
      a.sg += (0.5 * (rhoi + pr.rho[nl.j[k]]) * 0.5 * gvec.dot(nl.xij[k])) * g.gamma(k);
    }
  }
}

// Free surface: ambient pressure p_bg (the Tait background, 0 by default) and no mass flux; the
// surface moves with the particle. With p_bg the closure keeps a uniform state in balance.
void FluxEvaluator::gather_free_surface(const FluxInput& in, int i, Gathered& a) const {
  const Vec2& bfs = in.geometry.free_surface_vector(i);
  a.dv += bfs.dot(Vec2(in.xdot.col(i)));
  a.dp -= in.eos.p_background * bfs;
}

// Walls: no mass flux; pressure from a half Riemann problem against the wall's mirror state with the
// interior's dissipation; viscous traction from the actual wall distance; the GCL of moving walls.
void FluxEvaluator::gather_walls(const FluxInput& in, int i, Gathered& a) const {
  const Primitives& pr = in.prim;
  const double rhoi = pr.rho[i], ci = pr.c[i], pi = pr.p[i];
  const Vec2 ui = pr.u.col(i);
  const Vec2 xi = in.x.col(i);
  const Vec2 gvec = in.body_force;
  const bool gravity = gvec.squaredNorm() > 0.0;
  const double floor_d = opt_.wall_distance_floor * in.dx;
  for (const WallEntry& we : in.geometry.wall_entries(i)) {
    const WallSegment& seg = in.domain.segments[we.segment];
    const WallProperties& wp = in.walls[seg.wall];
    const Vec2 n = seg.normal();
    const Vec2 xb = wp.motion_velocity(in.t);  // the wall's own motion (gate); 0 for fixed walls
    const Vec2 uw = wp.velocity + xb;
    a.dv += we.beta.dot(xb);
    const double un = (ui - uw).dot(n);
    const double diss = opt_.dissipation == Dissipation::low ? std::min(opt_.eta * std::max(2.0 * un, 0.0), ci) : ci;
    double pb = pi + rhoi * diss * un;
    if (gravity) {
      const double gh = rhoi * gvec.dot(in.domain.min_image(we.centroid - xi));  // hydrostatic part to the wall
      pb += gh;
      a.sg += gh * we.beta;
    }
    a.dp -= pb * we.beta;
    if (opt_.viscous && in.mu > 0.0 && wp.kind == WallProperties::Kind::no_slip) {
      // Distance to the segment itself: equals d_ib where the foot of the perpendicular lies on
      // the segment, and stays positive for the other flank of a convex corner.
      const double d = std::max(we.distance, floor_d);
      const Vec2 gw = (uw - ui) / d;
      a.dp += we.beta.norm() * in.mu * (gw + n * gw.dot(n));
    }
  }
}

// The body force, last: plain rho_i V_i g, or the Gamma-moment sum with the free surface's part,
// the exact integral of the potential over i's free arcs, rho_i int_fs g.(x - x_i) n ds = rho_i T_i g.
// With it the moments sum to the liquid area for any cloud, so an isolated particle gets its full
// weight (docs/numerics.md §8a).
void FluxEvaluator::gather_body_force(const FluxInput& in, int i, Gathered& a) const {
  const Vec2 gvec = in.body_force;
  if (!(gvec.squaredNorm() > 0.0)) return;
  const double rhoi = in.prim.rho[i];
  if (opt_.body_force == BodyForceForm::plain) {
    a.dp += rhoi * in.volume[i] * gvec;
  } else {
    a.sg += rhoi * (in.geometry.free_surface_moment(i) * gvec);
    a.dp += a.sg;
  }
}

void FluxEvaluator::gather(const FluxInput& in, Rates& out) const {
  const int N = in.geometry.size();
  out.dmass.resize(N);
  out.dmomentum.resize(kDim, N);
  out.dvolume.resize(N);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    Gathered a;
    gather_pairs(in, i, a);
    gather_free_surface(in, i, a);
    gather_walls(in, i, a);
    gather_body_force(in, i, a);
    out.dmass[i] = a.dm;
    out.dmomentum.col(i) = a.dp;
    out.dvolume[i] = a.dv;
  }
}

template <class Limit>
void FluxEvaluator::pair_fluxes(const FluxInput& in, Limit limit) {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const int N = g.size();
  const Primitives& pr = in.prim;
  const TaitEval eos(in.eos);  // a local: the stores into the flux arrays cannot alias it
  const bool low = opt_.dissipation == Dissipation::low;
  const double eta = opt_.eta;
  const bool viscous = opt_.viscous && in.mu > 0.0;
  const double mu = in.mu;

#pragma omp parallel for schedule(dynamic, 64)
  for (int i = 0; i < N; ++i) {
    const Vec2 xdi = in.xdot.col(i);
    // The reverse entries lie in other particles' lists: start the loads of their flux slots for
    // the whole list at once, so that the misses overlap instead of stalling one pair each.
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      if (nl.j[k] < i) continue;
      const int r = g.reverse(k);
      __builtin_prefetch(&fmom_[r], 1);
      __builtin_prefetch(&fmass_[r], 1);
    }
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const int j = nl.j[k];
      if (j < i) continue;  // each pair once; the reverse entry gets the negative
      const int r = g.reverse(k);
      const Vec2 Gam = g.one_sided(k) - g.other_side(k);
      const double area = Gam.norm();
      if (area == 0.0) {
        fmass_[k] = fmass_[r] = 0.0;
        fmom_[k] = fmom_[r] = Vec2::Zero();
        continue;
      }
      const double inv_area = 1.0 / area;
      const Vec2 n = Gam * inv_area;
      const Vec2 xij = nl.xij[k];
      const double wA = g.one_sided(k).dot(xdi) - g.other_side(k).dot(Vec2(in.xdot.col(j)));  // w |Gamma|

      double rhoL = pr.rho[i], rhoR = pr.rho[j];
      Vec2 uL = pr.u.col(i), uR = pr.u.col(j);
      if constexpr (!std::is_same_v<Limit, FirstOrder>) {
        const double drho = rhoR - rhoL;
        rhoL += 0.5 * limit(xij.dot(grad_rho_[i]), drho);
        rhoR -= 0.5 * limit(xij.dot(grad_rho_[j]), drho);
        const Vec2 du = uR - uL;
        const Vec2 si = grad_u_[i] * xij, sj = grad_u_[j] * xij;
        for (int c = 0; c < kDim; ++c) {
          uL[c] += 0.5 * limit(si[c], du[c]);
          uR[c] -= 0.5 * limit(sj[c], du[c]);
        }
      }
      double pL, pR, cL, cR;
      eos.state(rhoL, pL, cL);
      eos.state(rhoR, pR, cR);
      const double rhob = 0.5 * (rhoL + rhoR), cb = 0.5 * (cL + cR);
      const double q = 1.0 / (2.0 * rhob * cb * cb);  // one division for 1/(2 rho c) and 1/c^2
      const double unL = uL.dot(n), unR = uR.dot(n);
      const double dun = unL - unR;
      const double un_star = 0.5 * (unL + unR) + (pL - pR) * (q * cb);
      const double diss = low ? std::min(eta * std::max(dun, 0.0), cb) : cb;
      const double pbar = 0.5 * (pL + pR);
      const double p_star = pbar + 0.5 * rhob * diss * dun;
      const double rho_star = rhob + (p_star - pbar) * (2.0 * rhob * q);
      const double rel = un_star - wA * inv_area;
      const Vec2 ut = rel >= 0.0 ? Vec2(uL - unL * n) : Vec2(uR - unR * n);
      const Vec2 u_star = un_star * n + ut;
      const double fm = rho_star * rel * area;
      Vec2 fp = fm * u_star + p_star * Gam;
      if (viscous) {
        const double inv_dist = 1.0 / xij.norm();
        const Vec2 e = xij * inv_dist;
        Mat2 G = 0.5 * (grad_u_[i] + grad_u_[j]);
        // Divergence from the averaged gradient: the face-normal correction below puts the jump
        // along e into the diagonal and would create a spurious divergence in a shear flow
        // (Couette L2 0.0176 instead of 0.0107 at ny = 20, t = 0.2).
        const double div = G.trace();
        G += (Vec2((Vec2(pr.u.col(j)) - Vec2(pr.u.col(i))) * inv_dist) - G * e) * e.transpose();
        Mat2 tau = mu * (G + G.transpose());
        tau.diagonal().array() -= (2.0 / 3.0) * mu * div;
        fp -= tau * Gam;
      }
      fmass_[k] = fm;
      fmom_[k] = fp;
      fmass_[r] = -fm;
      fmom_[r] = -fp;
    }
  }
}

}  // namespace fvpm
