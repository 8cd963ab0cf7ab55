#include "solver/fluxes.hpp"

#include <algorithm>
#include <cmath>
#include <Eigen/Dense>
#include <emmintrin.h>
#include <type_traits>

#include "solver/double2.hpp"

namespace fvpm {

namespace {

// Limited increment for the half-step extrapolation: a = slope along x_ij, b = phi_j - phi_i; for
// one pair (double) or two (Double2), written with selects, not branches (the sign tests are
// unpredictable).
struct Unlimited {
  template <class T>
  T operator()(T a, T) const { return a; }
};
struct Minmod {
  template <class T>
  T operator()(T a, T b) const {
    const T m = min_of(abs_of(a), abs_of(b));
    return select(a * b > 0.0, copysign_of(m, a), T(0.0));
  }
};
struct VanAlbada {
  template <class T>
  T operator()(T a, T b) const {
    const T ab = a * b;
    return select(ab <= 0.0, T(0.0), ab * (a + b) / (a * a + b * b));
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
  number_pairs(in);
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
  pairs_.reset();  // not kept across the geometry phase (where a Verlet rebuild sets the peak)
}

// The pairs of every particle i, its entries with j > i (a suffix of its list, sorted by j), are
// numbered consecutively: pair k + pair_offset_[i] for entry k >= split_[i].
void FluxEvaluator::number_pairs(const FluxInput& in) {
  const NeighbourList& nl = in.geometry.neighbours();
  const int N = in.geometry.size();
  split_.resize(static_cast<std::size_t>(N));
  pair_offset_.resize(static_cast<std::size_t>(N));
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    int k = nl.start[i];
    while (k < nl.start[i + 1] && nl.j[k] < i) ++k;
    split_[i] = k;
  }
  int p = 0;
  for (int i = 0; i < N; ++i) {
    pair_offset_[i] = p - split_[i];
    p += nl.start[i + 1] - split_[i];
  }
  // Every pair is written by pair_fluxes (or not read): no fill.
  pairs_.reset(new PairFlux[static_cast<std::size_t>(p)]);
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
  const int* __restrict jj = nl.j.data();
  const int* __restrict rev = g.reverse().data();
  const int* __restrict offset = pair_offset_.data();
  const PairFlux* __restrict pf = pairs_.get();
  const int split = split_[i], end = nl.start[i + 1];
  // Two packed sums, (dm, dp_x) and (dp_y, dv), matching the record's halves (mass, mom0) and
  // (mom1, volume): one addition per half and entry, in registers (through `a` every addition
  // waited for the previous store). A sign flip (xor) turns a subtraction into the addition of the
  // negative, which is the same IEEE operation.
  __m128d s1 = _mm_set_pd(a.dp[0], a.dm), s2 = _mm_set_pd(a.dv, a.dp[1]);
  // j < i: the pair (j, i), stored by j, with the signs of j's side: dm, dp += ; dv -= (a - (-m) is
  // a + m; the sums start at +0 and never become -0, so a zero flux adds the same either way).
  const __m128d minus_volume = _mm_set_pd(-0.0, 0.0);
  for (int k = nl.start[i]; k < split; ++k) {
    const double* f = &pf[rev[k] + offset[jj[k]]].mass;
    s1 = _mm_add_pd(s1, _mm_loadu_pd(f));
    s2 = _mm_add_pd(s2, _mm_xor_pd(_mm_loadu_pd(f + 2), minus_volume));
  }
  // j > i: i's own pairs: dm, dp -= ; dv +=.
  const __m128d minus_mom1 = _mm_set_pd(0.0, -0.0);
  const int own = offset[i];
  for (int k = split; k < end; ++k) {
    const double* f = &pf[k + own].mass;
    s1 = _mm_sub_pd(s1, _mm_loadu_pd(f));
    s2 = _mm_add_pd(s2, _mm_xor_pd(_mm_loadu_pd(f + 2), minus_mom1));
  }
  a.dm = _mm_cvtsd_f64(s1);
  a.dp = Vec2(_mm_cvtsd_f64(_mm_unpackhi_pd(s1, s1)), _mm_cvtsd_f64(s2));
  a.dv = _mm_cvtsd_f64(_mm_unpackhi_pd(s2, s2));
  const Vec2 gvec = in.body_force;
  if (gvec.squaredNorm() > 0.0) {
    const double rhoi = in.prim.rho[i];
    Vec2 sg = a.sg;
    for (int k = nl.start[i]; k < end; ++k)
      sg += (0.5 * (rhoi + in.prim.rho[jj[k]]) * 0.5 * gvec.dot(nl.xij[k])) * g.gamma(k);
    a.sg = sg;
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

// The pair kernel and the gather move a record's halves (mass, mom0) and (mom1, volume) as packed
// pairs of doubles.
static_assert(sizeof(PairFlux) == 4 * sizeof(double) && std::is_standard_layout_v<PairFlux>);

namespace {

// The pair flux, two pairs (two lanes of SSE2 registers) at a time. A pair's flux is one long
// dependency chain (two square roots, three divisions, the limiters), so one pair at a time left
// the divider and the other units idle; two independent pairs share every packed operation. Each
// lane goes through the same IEEE operations in the same order as the scalar code of one pair
// (solver/double2.hpp), so the results are the same to the bit. Written on plain arrays: Eigen
// packs and unpacks registers for every small product of 2-vectors here.
template <class Limit>
struct PairKernel {
  using D = Double2;
  // Particle i's side, the same for all of its pairs.
  struct Own {
    D xd0, xd1, rho, u0, u1, gr0, gr1, g00, g10, g01, g11;
  };

  const int* __restrict jj;
  const double* __restrict xij;  // (x, y) per entry
  const double* __restrict Aij;
  const double* __restrict Aji;
  const double* __restrict rho;
  const double* __restrict u;     // (x, y) per particle
  const double* __restrict xd;
  const double* __restrict grho;  // (x, y) per particle
  const double* __restrict gu;    // column-major 2x2 per particle: (0,0), (1,0), (0,1), (1,1)
  PairFlux* __restrict out;
  TaitEval eos;  // a copy: the stores into the flux arrays cannot alias it
  Limit limit;
  bool low, viscous;
  double eta, mu, two_thirds_mu;

  Own own(int i) const {
    const double* G = gu + 4 * i;
    return {xd[2 * i], xd[2 * i + 1], rho[i], u[2 * i], u[2 * i + 1], grho[2 * i], grho[2 * i + 1],
            G[0], G[1], G[2], G[3]};
  }

  // The pairs of entries ka and kb of particle i, stored as pairs pa and pb; kb's lane only if
  // store_b (kb = ka for the last pair of an odd count).
  void two(const Own& o, int ka, int kb, int pa, int pb, bool store_b) const {
    const int ja = jj[ka], jb = jj[kb];
    D a0, a1, b0, b1, x0, x1;
    D::gather_xy(Aij + 2 * ka, Aij + 2 * kb, a0, a1);
    D::gather_xy(Aji + 2 * ka, Aji + 2 * kb, b0, b1);
    D::gather_xy(xij + 2 * ka, xij + 2 * kb, x0, x1);
    const D G0 = a0 - b0, G1 = a1 - b1;  // Gamma = A_ij - A_ji
    const D area = sqrt_of(G0 * G0 + G1 * G1);
    const D inv_area = D(1.0) / area;  // not used where area = 0
    const D n0 = G0 * inv_area, n1 = G1 * inv_area;
    D xdj0, xdj1, uj0, uj1, gj00, gj10, gj01, gj11;
    D::gather_xy(xd + 2 * ja, xd + 2 * jb, xdj0, xdj1);
    D::gather_xy(u + 2 * ja, u + 2 * jb, uj0, uj1);
    D::gather_xy(gu + 4 * ja, gu + 4 * jb, gj00, gj10);
    D::gather_xy(gu + 4 * ja + 2, gu + 4 * jb + 2, gj01, gj11);
    const D wA = (a0 * o.xd0 + a1 * o.xd1) - (b0 * xdj0 + b1 * xdj1);  // w |Gamma|

    D rhoL = o.rho, rhoR = D::gather(rho + ja, rho + jb);
    D uL0 = o.u0, uL1 = o.u1, uR0 = uj0, uR1 = uj1;
    if constexpr (!std::is_same_v<Limit, FirstOrder>) {
      D grj0, grj1;
      D::gather_xy(grho + 2 * ja, grho + 2 * jb, grj0, grj1);
      const D drho = rhoR - rhoL;
      rhoL += 0.5 * limit(x0 * o.gr0 + x1 * o.gr1, drho);
      rhoR -= 0.5 * limit(x0 * grj0 + x1 * grj1, drho);
      const D du0 = uR0 - uL0, du1 = uR1 - uL1;
      // s = grad_u x_ij on both sides
      const D si0 = o.g00 * x0 + o.g01 * x1, si1 = o.g10 * x0 + o.g11 * x1;
      const D sj0 = gj00 * x0 + gj01 * x1, sj1 = gj10 * x0 + gj11 * x1;
      uL0 += 0.5 * limit(si0, du0);
      uR0 -= 0.5 * limit(sj0, du0);
      uL1 += 0.5 * limit(si1, du1);
      uR1 -= 0.5 * limit(sj1, du1);
    }
    D pL, pR, cL, cR;
    eos.state(rhoL, pL, cL);
    eos.state(rhoR, pR, cR);
    const D rhob = 0.5 * (rhoL + rhoR), cb = 0.5 * (cL + cR);
    const D q = D(1.0) / (2.0 * rhob * cb * cb);  // one division for 1/(2 rho c) and 1/c^2
    const D unL = uL0 * n0 + uL1 * n1, unR = uR0 * n0 + uR1 * n1;
    const D dun = unL - unR;
    const D un_star = 0.5 * (unL + unR) + (pL - pR) * (q * cb);
    const D diss = low ? min_of(eta * max_of(dun, D(0.0)), cb) : cb;
    const D pbar = 0.5 * (pL + pR);
    const D p_star = pbar + 0.5 * rhob * diss * dun;
    const D rho_star = rhob + (p_star - pbar) * (2.0 * rhob * q);
    const D rel = un_star - wA * inv_area;
    // u* = un* n + the upwind side's tangential velocity
    const Mask2 up = rel >= 0.0;
    const D t0 = select(up, uL0 - unL * n0, uR0 - unR * n0);
    const D t1 = select(up, uL1 - unL * n1, uR1 - unR * n1);
    const D us0 = un_star * n0 + t0, us1 = un_star * n1 + t1;
    D fm = rho_star * rel * area;
    D fp0 = fm * us0 + p_star * G0, fp1 = fm * us1 + p_star * G1;
    if (viscous) {
      const D inv_dist = D(1.0) / sqrt_of(x0 * x0 + x1 * x1);
      const D e0 = x0 * inv_dist, e1 = x1 * inv_dist;
      // G = (grad_u_i + grad_u_j)/2
      D g00 = 0.5 * (o.g00 + gj00), g10 = 0.5 * (o.g10 + gj10);
      D g01 = 0.5 * (o.g01 + gj01), g11 = 0.5 * (o.g11 + gj11);
      // Divergence from the averaged gradient: the face-normal correction below puts the jump
      // along e into the diagonal and would create a spurious divergence in a shear flow
      // (Couette L2 0.0176 instead of 0.0107 at ny = 20, t = 0.2).
      const D div = g00 + g11;
      // G += ((u_j - u_i)/|x_ij| - G e) e^T
      const D c0 = (uj0 - o.u0) * inv_dist - (g00 * e0 + g01 * e1);
      const D c1 = (uj1 - o.u1) * inv_dist - (g10 * e0 + g11 * e1);
      g00 += c0 * e0;
      g01 += c0 * e1;
      g10 += c1 * e0;
      g11 += c1 * e1;
      // tau = mu (G + G^T) - (2/3) mu div I;  fp -= tau Gamma
      const D md = two_thirds_mu * div;
      const D t00 = mu * (g00 + g00) - md, t01 = mu * (g01 + g10);
      const D t10 = mu * (g10 + g01), t11 = mu * (g11 + g11) - md;
      fp0 -= t00 * G0 + t01 * G1;
      fp1 -= t10 * G0 + t11 * G1;
    }
    // A pair without a face has no flux (+0, as its values above are not finite); its GCL term stays.
    const Mask2 face = !(area == 0.0);
    fm = select(face, fm, D(0.0));
    fp0 = select(face, fp0, D(0.0));
    fp1 = select(face, fp1, D(0.0));
    _mm_storeu_pd(&out[pa].mass, _mm_unpacklo_pd(fm.v, fp0.v));
    _mm_storeu_pd(&out[pa].mom1, _mm_unpacklo_pd(fp1.v, wA.v));
    if (store_b) {
      _mm_storeu_pd(&out[pb].mass, _mm_unpackhi_pd(fm.v, fp0.v));
      _mm_storeu_pd(&out[pb].mom1, _mm_unpackhi_pd(fp1.v, wA.v));
    }
  }
};

}  // namespace

template <class Limit>
void FluxEvaluator::pair_fluxes(const FluxInput& in, Limit limit) {
  const Geometry& g = in.geometry;
  const NeighbourList& nl = g.neighbours();
  const int N = g.size();
  const Primitives& pr = in.prim;
  const PairKernel<Limit> kernel{nl.j.data(), nl.xij.data()->data(), g.one_sided().data()->data(),
                                 g.other_sides().data()->data(), pr.rho.data(), pr.u.data(), in.xdot.data(),
                                 grad_rho_.data()->data(), grad_u_.data()->data(), pairs_.get(),
                                 TaitEval(in.eos), limit,
                                 opt_.dissipation == Dissipation::low, opt_.viscous && in.mu > 0.0, opt_.eta,
                                 in.mu, (2.0 / 3.0) * in.mu};
  const int* start = nl.start.data();
  const int* jj = nl.j.data();
  const int* split = split_.data();
  const int* offset = pair_offset_.data();
  const char* act = in.active ? in.active->data() : nullptr;

#pragma omp parallel
  {
    std::vector<int> ks;  // the pairs of i to compute (a distributed run's narrow halo)
#pragma omp for schedule(dynamic, 64)
    for (int i = 0; i < N; ++i) {
      // Each pair once, from its lower index: the entries with j > i, a suffix of i's list.
      const int k1 = split[i], k2 = start[i + 1], off = offset[i];
      const typename PairKernel<Limit>::Own o = kernel.own(i);
      if (act == nullptr) {
        int k = k1;
        for (; k + 1 < k2; k += 2) kernel.two(o, k, k + 1, k + off, k + 1 + off, true);
        if (k < k2) kernel.two(o, k, k, k + off, k + off, false);
        continue;
      }
      // Only the pairs with an active particle.
      ks.clear();
      for (int k = k1; k < k2; ++k)
        if (act[i] || act[jj[k]]) ks.push_back(k);
      const int n = static_cast<int>(ks.size());
      int l = 0;
      for (; l + 1 < n; l += 2) kernel.two(o, ks[l], ks[l + 1], ks[l] + off, ks[l + 1] + off, true);
      if (l < n) kernel.two(o, ks[l], ks[l], ks[l] + off, ks[l] + off, false);
    }
  }
}

}  // namespace fvpm
