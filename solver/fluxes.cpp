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
  evaluate_rates(in, out);
}

void FluxEvaluator::evaluate_rates(const FluxInput& in, Rates& out) {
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
  guarded_.resize(static_cast<std::size_t>(N));
  int guards = 0;
  const bool need_grad = opt_.reconstruction == Reconstruction::muscl || (opt_.viscous && in.mu > 0.0);
#pragma omp parallel for schedule(static) reduction(+ : guards)
  for (int i = 0; i < N; ++i) {
    guarded_[static_cast<std::size_t>(i)] = 0;
    if (!need_grad || (in.active && !(*in.active)[i])) {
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
      guarded_[static_cast<std::size_t>(i)] = 1;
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
    if (in.active && !(*in.active)[i]) {
      out.dmass[i] = 0.0;
      out.dmomentum.col(i).setZero();
      out.dvolume[i] = 0.0;
      continue;
    }
    gather_pairs(in, i, a);
    gather_free_surface(in, i, a);
    gather_walls(in, i, a);
    gather_body_force(in, i, a);
    out.dmass[i] = a.dm;
    out.dmomentum.col(i) = a.dp;
    out.dvolume[i] = a.dv;
  }
}

// Written on plain doubles instead of Eigen's 2-vectors: Eigen packs and unpacks SSE registers
// for every small product here (about half of the instructions of this loop). Every value is
// formed with the same operations in the same order as the vector expressions in the comments,
// so the results are the same to the bit.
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
  const double two_thirds_mu = (2.0 / 3.0) * mu;
  const int* __restrict start = nl.start.data();
  const int* __restrict jj = nl.j.data();
  const int* __restrict rev = g.reverse().data();
  const double* __restrict xij = nl.xij.data()->data();    // (x, y) per entry
  const double* __restrict Aij = g.one_sided().data()->data();
  const double* __restrict Aji = g.other_sides().data()->data();
  const double* __restrict rho = pr.rho.data();
  const double* __restrict u = pr.u.data();                // (x, y) per particle
  const double* __restrict xd = in.xdot.data();
  const double* __restrict grho = grad_rho_.data()->data();  // (x, y) per particle
  const double* __restrict gu = grad_u_.data()->data();      // column-major 2x2 per particle
  double* __restrict fmass = fmass_.data();
  double* __restrict fmom = fmom_.data()->data();
  const char* act = in.active ? in.active->data() : nullptr;

#pragma omp parallel
  {
    std::vector<double> geo;  // per pair of particle i: |Gamma|, 1/|Gamma|, 1/|x_ij|
#pragma omp for schedule(dynamic, 64)
    for (int i = 0; i < N; ++i) {
      // Each pair once, from its lower index: the entries with j > i, a suffix of i's list (sorted
      // by j); the reverse entry gets the negative.
      const int k2 = start[i + 1];
      int k1 = start[i];
      while (k1 < k2 && jj[k1] < i) ++k1;
      // First the pairs' square roots and divisions, in a loop of independent iterations (they
      // overlap there, while inside the long dependency chain of a pair's flux they stall it). The
      // reverse entries lie in other particles' lists: start the loads of their flux slots too, so
      // that the misses overlap instead of stalling one pair each.
      if (geo.size() < 3 * static_cast<std::size_t>(k2 - k1)) geo.resize(3 * static_cast<std::size_t>(k2 - k1));
      for (int k = k1; k < k2; ++k) {
        const int r = rev[k];
        __builtin_prefetch(&fmom[2 * r], 1);
        __builtin_prefetch(&fmass[r], 1);
        const double G0 = Aij[2 * k] - Aji[2 * k], G1 = Aij[2 * k + 1] - Aji[2 * k + 1];
        const double area = std::sqrt(G0 * G0 + G1 * G1);
        double* gq = geo.data() + 3 * (k - k1);
        gq[0] = area;
        gq[1] = 1.0 / area;  // not used where area = 0
        if (viscous) {
          const double x0 = xij[2 * k], x1 = xij[2 * k + 1];
          gq[2] = 1.0 / std::sqrt(x0 * x0 + x1 * x1);
        }
      }
      const double xdi0 = xd[2 * i], xdi1 = xd[2 * i + 1];
      const double rhoi = rho[i], ui0 = u[2 * i], ui1 = u[2 * i + 1];
      const double* Gi = gu + 4 * i;  // (0,0), (1,0), (0,1), (1,1)
      const bool i_active = act == nullptr || act[i];
      for (int k = k1; k < k2; ++k) {
        const int j = jj[k];
        if (!i_active && !act[j]) continue;  // a pair of two inactive particles: not needed
        const int r = rev[k];
        const double* gq = geo.data() + 3 * (k - k1);
        const double a0 = Aij[2 * k], a1 = Aij[2 * k + 1], b0 = Aji[2 * k], b1 = Aji[2 * k + 1];
        const double G0 = a0 - b0, G1 = a1 - b1;  // Gamma = A_ij - A_ji
        const double area = gq[0];
        if (area == 0.0) {
          fmass[k] = fmass[r] = 0.0;
          fmom[2 * k] = fmom[2 * k + 1] = fmom[2 * r] = fmom[2 * r + 1] = 0.0;
          continue;
        }
        const double inv_area = gq[1];
        const double n0 = G0 * inv_area, n1 = G1 * inv_area;
        const double x0 = xij[2 * k], x1 = xij[2 * k + 1];
        const double wA = (a0 * xdi0 + a1 * xdi1) - (b0 * xd[2 * j] + b1 * xd[2 * j + 1]);  // w |Gamma|
        const double uj0 = u[2 * j], uj1 = u[2 * j + 1];
        const double* Gj = gu + 4 * j;

        double rhoL = rhoi, rhoR = rho[j];
        double uL0 = ui0, uL1 = ui1, uR0 = uj0, uR1 = uj1;
        if constexpr (!std::is_same_v<Limit, FirstOrder>) {
          const double drho = rhoR - rhoL;
          rhoL += 0.5 * limit(x0 * grho[2 * i] + x1 * grho[2 * i + 1], drho);
          rhoR -= 0.5 * limit(x0 * grho[2 * j] + x1 * grho[2 * j + 1], drho);
          const double du0 = uR0 - uL0, du1 = uR1 - uL1;
          // s = grad_u x_ij on both sides
          const double si0 = Gi[0] * x0 + Gi[2] * x1, si1 = Gi[1] * x0 + Gi[3] * x1;
          const double sj0 = Gj[0] * x0 + Gj[2] * x1, sj1 = Gj[1] * x0 + Gj[3] * x1;
          uL0 += 0.5 * limit(si0, du0);
          uR0 -= 0.5 * limit(sj0, du0);
          uL1 += 0.5 * limit(si1, du1);
          uR1 -= 0.5 * limit(sj1, du1);
        }
        double pL, pR, cL, cR;
        eos.state(rhoL, pL, cL);
        eos.state(rhoR, pR, cR);
        const double rhob = 0.5 * (rhoL + rhoR), cb = 0.5 * (cL + cR);
        const double q = 1.0 / (2.0 * rhob * cb * cb);  // one division for 1/(2 rho c) and 1/c^2
        const double unL = uL0 * n0 + uL1 * n1, unR = uR0 * n0 + uR1 * n1;
        const double dun = unL - unR;
        const double un_star = 0.5 * (unL + unR) + (pL - pR) * (q * cb);
        const double diss = low ? std::min(eta * std::max(dun, 0.0), cb) : cb;
        const double pbar = 0.5 * (pL + pR);
        const double p_star = pbar + 0.5 * rhob * diss * dun;
        const double rho_star = rhob + (p_star - pbar) * (2.0 * rhob * q);
        const double rel = un_star - wA * inv_area;
        // u* = un* n + the upwind side's tangential velocity
        const bool up = rel >= 0.0;
        const double t0 = up ? uL0 - unL * n0 : uR0 - unR * n0;
        const double t1 = up ? uL1 - unL * n1 : uR1 - unR * n1;
        const double us0 = un_star * n0 + t0, us1 = un_star * n1 + t1;
        const double fm = rho_star * rel * area;
        double fp0 = fm * us0 + p_star * G0, fp1 = fm * us1 + p_star * G1;
        if (viscous) {
          const double inv_dist = gq[2];
          const double e0 = x0 * inv_dist, e1 = x1 * inv_dist;
          // G = (grad_u_i + grad_u_j)/2, column-major
          double g00 = 0.5 * (Gi[0] + Gj[0]), g10 = 0.5 * (Gi[1] + Gj[1]);
          double g01 = 0.5 * (Gi[2] + Gj[2]), g11 = 0.5 * (Gi[3] + Gj[3]);
          // Divergence from the averaged gradient: the face-normal correction below puts the jump
          // along e into the diagonal and would create a spurious divergence in a shear flow
          // (Couette L2 0.0176 instead of 0.0107 at ny = 20, t = 0.2).
          const double div = g00 + g11;
          // G += ((u_j - u_i)/|x_ij| - G e) e^T
          const double c0 = (uj0 - ui0) * inv_dist - (g00 * e0 + g01 * e1);
          const double c1 = (uj1 - ui1) * inv_dist - (g10 * e0 + g11 * e1);
          g00 += c0 * e0;
          g01 += c0 * e1;
          g10 += c1 * e0;
          g11 += c1 * e1;
          // tau = mu (G + G^T) - (2/3) mu div I;  fp -= tau Gamma
          const double md = two_thirds_mu * div;
          const double t00 = mu * (g00 + g00) - md, t01 = mu * (g01 + g10);
          const double t10 = mu * (g10 + g01), t11 = mu * (g11 + g11) - md;
          fp0 -= t00 * G0 + t01 * G1;
          fp1 -= t10 * G0 + t11 * G1;
        }
        fmass[k] = fm;
        fmom[2 * k] = fp0;
        fmom[2 * k + 1] = fp1;
        fmass[r] = -fm;
        fmom[2 * r] = -fp0;
        fmom[2 * r + 1] = -fp1;
      }
    }
  }
}

}  // namespace fvpm
