#include "solver/solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "solver/wallward_cut.hpp"

namespace fvpm {

namespace {
using Clock = std::chrono::steady_clock;

// Time-step bounds besides the CFL number (docs/numerics.md §9): explicit viscous diffusion,
// dt <= kViscousNumber dx^2 rho0 / mu, and the body force, dt <= kBodyForceNumber sqrt(h / |g|max).
constexpr double kViscousNumber = 0.125;
constexpr double kBodyForceNumber = 0.25;
// A particle counts as at the cap (diagnostic cap_fraction) when |delta| >= cap (1 - kAtCap).
constexpr double kAtCap = 1e-9;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double max_norm(const Points& v) {
  const int N = static_cast<int>(v.cols());
  double m2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : m2)
  for (int i = 0; i < N; ++i) m2 = std::max(m2, v.col(i).squaredNorm());
  return std::sqrt(m2);
}
}  // namespace

Solver::Solver(const Case& c, std::unique_ptr<TransportCorrection> correction, const SolverOptions& options)
    : domain_(c.domain()),
      case_(&c),
      max_body_force_(c.max_body_force()),
      eos_(c.eos()),
      mu_(c.viscosity()),
      dx_(c.dx()),
      h_(c.smoothing_length()),
      U_(c.reference_velocity()),
      free_surface_(c.has_free_surface()),
      correction_(std::move(correction)),
      opt_(options),
      flux_(options) {
  if (!correction_) throw std::invalid_argument("Solver: no transport correction given");
  int nwall = 0;
  for (const auto& s : domain_.segments) nwall = std::max(nwall, s.wall + 1);
  for (int w = 0; w < nwall; ++w) walls_.push_back(c.wall(w));
  segments0_ = domain_.segments;
  for (const auto& w : walls_) moving_walls_ = moving_walls_ || w.moves() || std::isfinite(w.removed_at);
  move_walls(0.0);

  const InitialState init = c.initial_state();
  const int N = static_cast<int>(init.x.cols());
  state_.resize(N);
  ids_.resize(N);
  std::iota(ids_.begin(), ids_.end(), std::int64_t{0});
  for (int i = 0; i < N; ++i) state_.x.col(i) = domain_.wrap(init.x.col(i));
  geom_.compute(state_.x, domain_, 2.0 * h_, true);
  prim_.resize(N);
  for (int i = 0; i < N; ++i) {
    const double rho = eos_.density(init.p[i]);
    state_.volume[i] = geom_.volumes()[i];
    state_.mass[i] = rho * geom_.volumes()[i];
    state_.momentum.col(i) = state_.mass[i] * init.u.col(i);
  }
  delta_ = Points::Zero(kDim, N);
  xdot_ = Points::Zero(kDim, N);
  surface_.assign(N, 0);
  update_primitives(state_);
  refresh();
  max_delta_ = max_norm(delta_) + standoff_change_;  // the first step's bound: at the initial state
}

void Solver::primitives_of(const ParticleState& s, const Tait& tait, Primitives& prim) {
  const int N = s.size();
  prim.resize(N);
  const TaitEval eos(tait);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    const double rho = s.mass[i] / s.volume[i];
    prim.rho[i] = rho;
    prim.u.col(i) = s.momentum.col(i) / s.mass[i];
    eos.state(rho, prim.p[i], prim.c[i]);
  }
}

void Solver::update_primitives(const ParticleState& s) { primitives_of(s, eos_, prim_); }

double Solver::stable_dt() const {
  if (dist_) return stable_dt_distributed();
  double smax = 0.0;
  const int N = size();
#pragma omp parallel for schedule(static) reduction(max : smax)
  for (int i = 0; i < N; ++i) smax = std::max(smax, prim_.c[i] + prim_.u.col(i).norm());
  return stable_dt_for(smax);
}

double Solver::stable_dt_for(double smax) const {
  smax += max_delta_;
  double dt = opt_.cfl * dx_ / smax;
  if (opt_.viscous && mu_ > 0.0) dt = std::min(dt, kViscousNumber * dx_ * dx_ * eos_.rho0 / mu_);
  if (max_body_force_ > 0.0) dt = std::min(dt, kBodyForceNumber * std::sqrt(h_ / max_body_force_));
  return dt;
}

std::vector<WallSegment> Solver::walls_at(double t) const {
  if (!moving_walls_) return segments0_;
  std::vector<WallSegment> segments;
  for (const WallSegment& s0 : segments0_) {
    const WallProperties& w = walls_[s0.wall];
    if (!w.present(t)) continue;
    const Vec2 d = w.displacement(t);
    segments.push_back({s0.a + d, s0.b + d, s0.wall});
  }
  return segments;
}

void Solver::move_walls(double t) {
  if (moving_walls_) domain_.segments = walls_at(t);
}

void Solver::evaluate(const ParticleState& s, double t, double dt, Rates* rates, bool first_stage, bool volumes) {
  const int N = s.size();
  move_walls(t);
  auto t0 = Clock::now();
  volumes_at_state_ = false;
  first_stage_ready_ = false;
  geom_.compute(s.x, domain_, 2.0 * h_, volumes);
  timers_.geometry += seconds_since(t0);
  const NeighbourList& nl = geom_.neighbours();

  t0 = Clock::now();
  update_primitives(s);
  // Free-surface flags (Geometry::has_free_surface) and, at the first stage, the smallest spacing.
  int nsurf = 0;
  int first = N;
  double minsp2 = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(+ : nsurf) reduction(min : first, minsp2)
  for (int i = 0; i < N; ++i) {
    if (first_stage)
      for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) minsp2 = std::min(minsp2, nl.xij[k].squaredNorm());
    surface_[i] = geom_.has_free_surface(i);
    if (surface_[i]) {
      ++nsurf;
      first = std::min(first, i);
    }
  }
  if (first == N) first = -1;
  diag_.surface_particles = nsurf;
  diag_.first_surface = first >= 0 ? Vec2(s.x.col(first)) : Vec2::Zero();
  if (first_stage) {
    diag_.min_spacing = std::isfinite(minsp2) ? std::sqrt(minsp2) / dx_ : 0.0;
    double dmin = std::numeric_limits<double>::infinity();
    int crossings = 0;
    diag_.max_penetration = 0.0;
    for (int i = 0; i < N; ++i) {
      if (geom_.wall_entries(i).empty()) continue;
      for (const WallEntry& we : geom_.wall_entries(i)) dmin = std::min(dmin, we.distance);
      if (domain_.closed && !inside_closed_walls(s.x.col(i), domain_.segments)) {
        if (crossings++ == 0) diag_.first_crossing = s.x.col(i);
        double depth = std::numeric_limits<double>::infinity();
        for (const auto& seg : domain_.segments) depth = std::min(depth, distance_to_segment(s.x.col(i), seg));
        if (depth / dx_ > diag_.max_penetration) {
          diag_.max_penetration = depth / dx_;
          diag_.deepest_crossing = s.x.col(i);
        }
      }
    }
    diag_.min_wall_distance = dmin / dx_;
    diag_.wall_crossings = crossings;
  }

  const CorrectionContext ctx{s.x, prim_.u, s.volume, geom_, domain_, surface_, t, dt, dx_, h_, U_, free_surface_};
  correction_->compute(ctx, delta_);
  xdot_ = prim_.u + delta_;
  apply_wall_standoff(t);
  const PairStandoffResult ps = apply_pair_standoff(geom_, domain_, t, xdot_, nullptr);
  standoff_change_ = ps.max_change;
  if (first_stage) diag_.standoff_pairs = ps.pairs;
  timers_.correction += seconds_since(t0);

  t0 = Clock::now();
  FluxInput fin{geom_, domain_, prim_, s.x, xdot_, s.volume, walls_, eos_, mu_, dx_, t, case_->body_force(t)};
  if (rates)
    flux_.evaluate(fin, *rates);
  else
    flux_.evaluate_gradients(fin);
  diag_.guard_activations += flux_.guard_activations();
  timers_.fluxes += seconds_since(t0);
}

void Solver::apply_wall_standoff(double t) {
  cut_wallward(geom_, domain_, opt_.wall_standoff * dx_, xdot_,
               [&](const WallSegment& seg) { return walls_[seg.wall].motion_velocity(t); });
}

PairStandoffResult Solver::apply_pair_standoff(const Geometry& g, const Domain& domain, double t, Points& xdot,
                                               const std::vector<char>* counted) {
  if (opt_.pair_standoff <= 0.0) return {};
  std::vector<Vec2> wall_velocity;
  for (const WallProperties& w : walls_) wall_velocity.push_back(w.motion_velocity(t));
  return pair_standoff_.apply(g, domain, opt_.pair_standoff * dx_, opt_.wall_standoff * dx_, wall_velocity, xdot,
                              counted);
}

Health Solver::check(const ParticleState& s) const {
  const int N = s.size();
  // A parallel scan for the first bad particle, then its message (the same particle as a serial
  // scan would report).
  int bad = N;
#pragma omp parallel for schedule(static) reduction(min : bad)
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(s.mass[i]) || !std::isfinite(s.volume[i]) || !s.momentum.col(i).allFinite() ||
        !s.x.col(i).allFinite() || s.volume[i] <= 0.0 || s.mass[i] <= 0.0)
      bad = std::min(bad, i);
  }
  for (int i = bad; i < N; ++i) {
    if (!std::isfinite(s.mass[i]) || !std::isfinite(s.volume[i]) || !s.momentum.col(i).allFinite() ||
        !s.x.col(i).allFinite())
      return {false, fmt::format("non-finite value at particle ({:.4g}, {:.4g})", s.x(0, i), s.x(1, i))};
    if (s.volume[i] <= 0.0 || s.mass[i] <= 0.0)
      return {false, fmt::format("collapsed particle (volume {:.3g}) at ({:.4g}, {:.4g})", s.volume[i], s.x(0, i), s.x(1, i))};
  }
  return {};
}

Health Solver::check_voids(double t) {
  if (free_surface_ || diag_.surface_particles == 0) return {};
  if (diag_.surface_particles > opt_.max_void_particles)
    return {false, fmt::format("void opened: {} particles with a free-surface vector, first at ({:.4g}, {:.4g})",
                               diag_.surface_particles, diag_.first_surface.x(), diag_.first_surface.y())};
  if (void_events_.empty() || void_events_.back().t != t)
    void_events_.push_back({t, diag_.surface_particles, diag_.first_surface});
  return {};
}

Health Solver::step(double dt_max) {
  if (dist_) return step_distributed(dt_max);
  const int N = size();
  // The correction sees the stable (CFL) step, not a step shortened to hit an output time: the
  // Fickian coefficient h^2/dt would otherwise jump at every output.
  const double dt_stable = stable_dt();
  double dt = std::min(dt_stable, dt_max);
  if (!(dt > 0.0) || !std::isfinite(dt)) return {false, fmt::format("invalid time step {:.3g}", dt)};
  diag_.guard_activations = 0;

  // Stage 1 at U^n (from the refresh's evaluation when it is one of the same inputs).
  if (first_stage_ready_ && reuse_refresh_ && first_stage_dt_ == dt_stable) {
    first_stage_ready_ = false;
    ++reused_first_stages_;
    const auto t0 = Clock::now();
    FluxInput fin{geom_, domain_, prim_, state_.x, xdot_, state_.volume, walls_, eos_, mu_, dx_, t_, case_->body_force(t_)};
    flux_.evaluate_rates(fin, k1_);
    diag_.guard_activations += first_stage_guards_;
    timers_.fluxes += seconds_since(t0);
  } else {
    evaluate(state_, t_, dt_stable, &k1_, true);
  }
  if (diag_.min_spacing < opt_.min_spacing_stop) {
    const NeighbourList& nl = geom_.neighbours();
    int where = 0;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < N; ++i)
      for (int k = nl.start[i]; k < nl.start[i + 1]; ++k)
        if (nl.xij[k].squaredNorm() < best) {
          best = nl.xij[k].squaredNorm();
          where = i;
        }
    return {false, fmt::format("particles collapsed: minimum spacing {:.3g} dx at ({:.4g}, {:.4g})", diag_.min_spacing,
                               state_.x(0, where), state_.x(1, where))};
  }
  if (Health h = check_voids(t_); !h.ok) return h;
  if (diag_.wall_crossings > 0 && diag_.max_penetration > opt_.wall_penetration_stop)
    return {false, fmt::format("a particle crossed a wall: {:.3g} dx outside at ({:.4g}, {:.4g})", diag_.max_penetration,
                               diag_.deepest_crossing.x(), diag_.deepest_crossing.y())};
  xdot1_ = xdot_;
  const double md1 = max_norm(delta_);
  const double sc1 = standoff_change_;

  auto t0 = Clock::now();
  stage_.resize(N);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    stage_.x.col(i) = state_.x.col(i) + dt * xdot1_.col(i);
    stage_.mass[i] = state_.mass[i] + dt * k1_.dmass[i];
    stage_.momentum.col(i) = state_.momentum.col(i) + dt * k1_.dmomentum.col(i);
    stage_.volume[i] = state_.volume[i] + dt * k1_.dvolume[i];
  }
  timers_.update += seconds_since(t0);
  if (Health h = check(stage_); !h.ok) return h;

  // Stage 2 at U^(1); Heun's combination U^(n+1) = U^n + dt/2 (k1 + k2).
  evaluate(stage_, t_ + dt, dt_stable, &k2_, false);
  if (Health h = check_voids(t_ + dt); !h.ok) return h;
  t0 = Clock::now();
  const double hdt = 0.5 * dt;
#pragma omp parallel for schedule(static)
  for (int i = 0; i < N; ++i) {
    stage_.x.col(i) = domain_.wrap(Vec2(state_.x.col(i) + hdt * (xdot1_.col(i) + xdot_.col(i))));
    stage_.mass[i] = state_.mass[i] + hdt * (k1_.dmass[i] + k2_.dmass[i]);
    stage_.momentum.col(i) = state_.momentum.col(i) + hdt * (k1_.dmomentum.col(i) + k2_.dmomentum.col(i));
    stage_.volume[i] = state_.volume[i] + hdt * (k1_.dvolume[i] + k2_.dvolume[i]);
  }
  timers_.update += seconds_since(t0);
  if (Health h = check(stage_); !h.ok) return h;

  std::swap(state_, stage_);
  t_ += dt;
  move_walls(t_);
  dt_ = dt;
  ++steps_;
  max_delta_ = std::max(md1, max_norm(delta_)) + std::max(sc1, standoff_change_);
  update_primitives(state_);
  return {};
}

void Solver::refresh() {
  if (dist_) {
    refresh_distributed();
    return;
  }
  refresh_with(stable_dt());
}

void Solver::refresh_with(double dt_stable) {
  move_walls(t_);  // a failed step may have left the walls at its stage time
  evaluate(state_, t_, dt_stable, nullptr, true, true);
  volumes_at_state_ = true;
  // A serial step's first stage may start from here (the distributed step has its own evaluation).
  first_stage_ready_ = !dist_;
  first_stage_dt_ = dt_stable;
  first_stage_guards_ = flux_.guard_activations();
  const int N = size();
  const Eigen::VectorXd mag = delta_.colwise().norm();
  const double cap = correction_->cap() * U_;
  int at_cap = 0;
  for (int i = 0; i < N; ++i)
    if (cap > 0.0 && mag[i] >= cap * (1.0 - kAtCap)) ++at_cap;
  diag_.max_correction = N ? mag.maxCoeff() / U_ : 0.0;
  diag_.mean_correction = N ? mag.mean() / U_ : 0.0;
  diag_.cap_fraction = N ? double(at_cap) / N : 0.0;
}

void Solver::restore(RestartPoint p) {
  if (dist_) throw std::invalid_argument("Solver::restore: a distributed run cannot be restored (not implemented yet)");
  const ParticleState& state = p.state;
  if (state.size() != size() || state.mass.size() != size() || state.volume.size() != size() ||
      state.momentum.cols() != size() || (!p.ids.empty() && p.ids.size() != std::size_t(size())))
    throw std::invalid_argument("Solver::restore: the stored state has " + std::to_string(state.size()) +
                                " particles, the case has " + std::to_string(size()));
  first_stage_ready_ = false;  // refresh() below evaluates the restored state
  state_ = std::move(p.state);
  if (!p.ids.empty()) ids_ = std::move(p.ids);
  t_ = p.t;
  steps_ = p.steps;
  dt_ = p.last_dt;
  max_delta_ = p.correction_speed_bound;
  void_events_ = std::move(p.void_events);
  move_walls(t_);
  update_primitives(state_);
  refresh();
}

std::vector<double> Solver::geometric_volume() {
  if (volumes_at_state_) return geom_.volumes();
  Geometry g;
  g.compute(state_.x, domain_, 2.0 * h_, true);
  return g.volumes();
}

}  // namespace fvpm
