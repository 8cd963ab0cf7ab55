// The distributed step of the Solver (docs/parallel.md, "Solver integration"): a wide halo with
// redundant computation. Each rank owns the particles of its subdomain and holds copies of every
// particle within halo_width() of it (the halo's ghosts); the serial kernels (geometry,
// primitives, correction, fluxes) run unchanged on this local set and only the owned particles
// are advanced. The local set is laid out as a serial run's would be, in ascending id, each
// particle once at its owner's (unshifted) position, with the run's periodic domain: the kernels
// then find every owned particle's neighbours in the serial order, with the serial minimum-image
// x_ij and the serial pair orientation (by index, i.e. by id), so that an owned particle's rates
// are the serial ones bit for bit. One halo exchange of the state (x, M, P, V) before each stage;
// migration and halo rebuild when particles have moved far enough (rebuild_if_due). The time
// step, the health checks and the diagnostics the step uses are global reductions; refresh()
// gathers the state to rank 0 and refreshes it there serially.
// With HaloMode::narrow (solver/narrow_halo.hpp) the halo is 2R + skin, the geometry's sweeps and
// the gradients and fluxes run on the owned particles only, and the ghosts' A_ji, transport velocity
// and gradients are exchanged within the stage (the hooks in evaluate_local).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "solver/narrow_halo.hpp"
#include "solver/parallel/domain_decomposition.hpp"
#include "solver/solver.hpp"
#include "solver/wallward_cut.hpp"

namespace fvpm {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
constexpr double kInf = std::numeric_limits<double>::infinity();
// Doubles per particle gathered for refresh(): id, x (2), mass, momentum (2), volume.
constexpr int kGatherRecord = 7;
}  // namespace

struct Solver::Distributed {
  Distributed(parallel::Communicator& c, const Domain& domain, double width, const SolverOptions& options)
      : comm(&c), dd(c, domain, width), local(domain), flux(options) {}
  int owned() const { return own.size(); }
  void layout();
  void corners(SurfaceGrid& grid) const;
  bool all_positions_needed(SurfaceGrid& grid);

  parallel::Communicator* comm;
  parallel::DomainDecomposition dd;
  Domain local;             // the run's domain: its periodicity and (fixed) walls, kept whole on every rank
  ParticleState own, stage; // owned particles (ascending id after each migration), RK stage
  std::vector<std::int64_t> ids;
  Primitives own_prim;      // of `own` (stable_dt)
  Points x_ref;             // owned positions at the last halo rebuild
  ParticleState loc;        // owned + ghosts, the set the kernels see, in ascending id
  // Layout of loc (layout()): slot -> owned index (>= 0) or ghost index g as -(g + 1), and owned
  // index -> slot. Ghosts that are images of owned particles, or repeat another ghost's id
  // (several images), are left out: the minimum image finds every pair once.
  std::vector<int> source, own_slot;
  std::vector<char> is_owned;  // per slot: owned (the pair standoff counts their pairs and changes)
  ParticleState ghost;      // the halo's values (unshifted), before they are laid out
  std::unique_ptr<Geometry> geom;  // new at every rebuild (its Verlet list is of the old layout)
  Primitives prim;
  Points delta, xdot, xdot1;
  Rates k1, k2;
  std::vector<char> surface;
  FluxEvaluator flux;
  long rebuilds = 0;
  Points all_x;              // every particle's position, when a classification needs them
  long surface_fallbacks = 0;  // stages classified again with all_x
  std::unique_ptr<NarrowHalo> narrow;  // the narrow halo's exchanges (null: the wide halo)
};

void Solver::Distributed::layout() {
  const int n = owned(), g = dd.halo().ghosts();
  const std::vector<std::int64_t>& gid = dd.halo().ghost_ids();
  std::vector<std::pair<std::int64_t, int>> entries;
  entries.reserve(static_cast<std::size_t>(n + g));
  for (int i = 0; i < n; ++i) entries.push_back({ids[i], i});
  for (int k = 0; k < g; ++k)
    if (!std::binary_search(ids.begin(), ids.end(), gid[k])) entries.push_back({gid[k], -(k + 1)});
  // Ascending id; of the ghosts with one id (images) the first (the halo's order) is kept.
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  entries.erase(std::unique(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
                entries.end());
  const int N = static_cast<int>(entries.size());
  source.resize(N);
  own_slot.resize(n);
  is_owned.assign(N, 0);
  for (int k = 0; k < N; ++k) {
    source[k] = entries[k].second;
    if (source[k] >= 0) {
      own_slot[source[k]] = k;
      is_owned[k] = 1;
    }
  }
  loc.resize(N);
  if (narrow) narrow->layout(source, ids, dd.halo(), comm->rank());
}

// Collective: the lower and upper corners of all particles at the stage (the extremes over the
// ranks' owned positions in the local set, exact), where the serial run's free-surface occupancy
// grid starts and ends; the local set paints its window of that grid (SurfaceGrid), so that its
// cells are the serial ones.
void Solver::Distributed::corners(SurfaceGrid& grid) const {
  double lo[2 * kDim] = {kInf, kInf, kInf, kInf};  // min x, min y, -max x, -max y
  for (int i = 0; i < owned(); ++i)
    for (int c = 0; c < kDim; ++c) {
      lo[c] = std::min(lo[c], loc.x(c, own_slot[i]));
      lo[kDim + c] = std::min(lo[kDim + c], -loc.x(c, own_slot[i]));
    }
  comm->min(lo);
  grid.corner = Vec2(lo[0], lo[1]);
  grid.upper = Vec2(-lo[2], -lo[3]);
}

// Collective: whether any rank's free-surface classification left a relevant probe undecided;
// then every rank gathers all positions into all_x (grid.all), for the exact classification.
bool Solver::Distributed::all_positions_needed(SurfaceGrid& grid) {
  double undecided = grid.undecided;
  comm->sum(std::span<double>(&undecided, 1));
  if (undecided == 0.0) return false;
  std::vector<double> mine(static_cast<std::size_t>(owned()) * kDim);
  for (int i = 0; i < owned(); ++i)
    for (int c = 0; c < kDim; ++c) mine[static_cast<std::size_t>(i) * kDim + c] = loc.x(c, own_slot[i]);
  const std::vector<double> all = comm->gather_all(mine);
  all_x = Eigen::Map<const Points>(all.data(), kDim, static_cast<Eigen::Index>(all.size() / kDim));
  grid.all = &all_x;
  ++surface_fallbacks;
  return true;
}

Solver::~Solver() = default;
void Solver::DistributedDeleter::operator()(Distributed* d) const { delete d; }

double Solver::halo_width(HaloMode mode) const {
  // The pair standoff's passes reach kPasses r_s further (each pass reads the neighbours' last values).
  const double standoff = PairStandoff::kPasses * opt_.pair_standoff * dx_;
  return ((mode == HaloMode::narrow ? 1.0 : 3.0) + kHaloSkin) * 2.0 * (2.0 * h_) + standoff;
}
HaloMode Solver::halo_mode() const { return dist_ && dist_->narrow ? HaloMode::narrow : HaloMode::wide; }
long Solver::halo_rebuilds() const { return dist_ ? dist_->rebuilds : 0; }
long Solver::surface_fallbacks() const { return dist_ ? dist_->surface_fallbacks : 0; }
int Solver::ghosts() const { return dist_ ? static_cast<int>(dist_->source.size()) - dist_->owned() : 0; }
int Solver::owned() const { return dist_ ? dist_->owned() : size(); }

void Solver::distribute(parallel::Communicator& comm, double width, HaloMode mode) {
  if (dist_) throw std::invalid_argument("Solver::distribute: already distributed");
  if (mode == HaloMode::narrow && free_surface_)
    throw std::invalid_argument("Solver::distribute: the narrow halo does not classify free surfaces (use the wide halo)");
  if (mode == HaloMode::narrow && opt_.pair_standoff > 0.0)
    throw std::invalid_argument(
        "Solver::distribute: the narrow halo does not exchange the ghosts' transport velocity after the pair standoff "
        "(numerics.pair_standoff; use the wide halo)");
  // Also a run under way or restored (fvpm resume): what the distributed step needs of the past,
  // t, dt, the correction-speed bound and the void events, stays in the solver, and the id-ordered
  // layout depends only on the positions. refresh_distributed() puts particle `id` at index id, as
  // every serial state (new, stepped or restored from a run file) has them.
  for (int i = 0; i < size(); ++i)
    if (ids_[i] != i) throw std::invalid_argument("Solver::distribute: the particles are not in id order");
  dist_.reset(new Distributed(comm, domain_, width, opt_));
  Distributed& d = *dist_;
  d.own = state_;
  d.ids = ids_;
  if (mode == HaloMode::narrow) d.narrow = std::make_unique<NarrowHalo>();
  d.dd.partition_replicated(d.own, d.ids);
  d.layout();
  d.x_ref = d.own.x;
  d.geom = std::make_unique<Geometry>();
  d.rebuilds = 1;
  primitives_of(d.own, eos_, d.own_prim);
}

double Solver::stable_dt_distributed() const {
  const Distributed& d = *dist_;
  double smax = 0.0;
  for (int i = 0; i < d.owned(); ++i) smax = std::max(smax, d.own_prim.c[i] + d.own_prim.u.col(i).norm());
  d.comm->max(std::span<double>(&smax, 1));  // max is exact: the serial value
  return stable_dt_for(smax);
}

// The halo holds every particle within W = 3 x 2R + s of the subdomain at the rebuild (s the
// skin); an owned particle's rates need those within 3 x 2R of it now. Between rebuilds two
// particles approach by at most twice the largest displacement, so the halo is rebuilt (with a
// migration) before any particle may have moved s/2 from its position at the last rebuild:
// displacement so far (minimum image: the ghosts are the owners' positions, wrapped or not, and the
// kernels take the minimum image) plus twice the bound of this step's move (|u| + |delta| of the
// last step times dt; a factor 2 for the change of delta within the step).
void Solver::rebuild_if_due(double dt) {
  Distributed& d = *dist_;
  const auto t0 = Clock::now();
  const int n = d.owned();
  double v[2] = {0.0, 0.0};  // displacement since the rebuild, max |u|
  for (int i = 0; i < n; ++i) {
    v[0] = std::max(v[0], domain_.min_image(Vec2(d.own.x.col(i) - d.x_ref.col(i))).norm());
    v[1] = std::max(v[1], d.own_prim.u.col(i).norm());
  }
  d.comm->max(v);
  const double skin = kHaloSkin * 2.0 * (2.0 * h_);
  if (v[0] + 2.0 * dt * (v[1] + max_delta_) <= 0.5 * skin) {
    timers_.rebuild += seconds_since(t0);
    return;
  }
  d.dd.rebuild(d.own, d.ids);
  d.layout();
  d.x_ref = d.own.x;
  d.geom = std::make_unique<Geometry>();
  primitives_of(d.own, eos_, d.own_prim);
  ++d.rebuilds;
  timers_.rebuild += seconds_since(t0);
}

void Solver::assemble_local(const ParticleState& owned) {
  Distributed& d = *dist_;
  const auto t0 = Clock::now();
  const int g = d.dd.halo().ghosts();
  d.ghost.resize(g);
  // Unshifted (shifted = false): a ghost is its owner's position exactly, as in the serial run.
  const parallel::HaloField fields[4] = {
      {owned.x.data(), d.ghost.x.data(), kDim, false},
      {owned.mass.data(), d.ghost.mass.data(), 1, false},
      {owned.momentum.data(), d.ghost.momentum.data(), kDim, false},
      {owned.volume.data(), d.ghost.volume.data(), 1, false},
  };
  d.dd.halo().exchange(fields, *d.comm);
  const int N = static_cast<int>(d.source.size());
  for (int k = 0; k < N; ++k) {
    const int src = d.source[k];
    const ParticleState& from = src >= 0 ? owned : d.ghost;
    const int i = src >= 0 ? src : -src - 1;
    d.loc.x.col(k) = from.x.col(i);
    d.loc.mass[k] = from.mass[i];
    d.loc.momentum.col(k) = from.momentum.col(i);
    d.loc.volume[k] = from.volume[i];
  }
  timers_.halo += seconds_since(t0);
}

void Solver::evaluate_local(double t, double dt, Rates* rates, bool first_stage) {
  Distributed& d = *dist_;
  const ParticleState& s = d.loc;
  const int N = s.size(), n = d.owned();
  if (moving_walls_) d.local.segments = walls_at(t);  // as the serial move_walls(t)
  auto t0 = Clock::now();
  if (d.narrow) {  // the owned particles' sweeps, then the ghosts' A_ji from their owners
    d.geom->compute_active(s.x, d.local, 2.0 * h_, d.narrow->active());
    timers_.geometry += seconds_since(t0);
    t0 = Clock::now();
    d.narrow->exchange_one_sided(*d.geom, *d.comm);
    timers_.halo += seconds_since(t0);
    timers_.halo_one_sided += seconds_since(t0);
  } else {
    d.geom->compute(s.x, d.local, 2.0 * h_, false);
    timers_.geometry += seconds_since(t0);
  }
  const NeighbourList& nl = d.geom->neighbours();

  t0 = Clock::now();
  primitives_of(s, eos_, d.prim);
  d.surface.resize(N);
  for (int i = 0; i < N; ++i) d.surface[i] = d.geom->has_free_surface(i);
  // Global diagnostics over the owned particles, as the serial loops define them (a serial index
  // is an id): the surface count and the lowest-id surface particle, and at the first stage the
  // smallest spacing, the smallest wall distance, the particles outside the closed walls (count,
  // lowest id) and the deepest of them (the lowest id of the largest depth).
  enum { kSurfaceId, kSpacing2, kWallDistance, kCrossingId, kMinusDepth, kMins };
  double lo[kMins] = {kInf, kInf, kInf, kInf, -0.0};
  enum { kSurfaces, kSurfaceX, kSurfaceY, kCrossings, kCrossingX, kCrossingY, kDeepX, kDeepY, kSums };
  double sums[kSums] = {};
  int first = -1, cross = -1, deep = -1;
  double deep_id = kInf;
  for (int o = 0; o < n; ++o) {
    const int i = d.own_slot[o];
    const double id = double(d.ids[o]);
    if (d.surface[i]) {
      sums[kSurfaces] += 1.0;
      if (id < lo[kSurfaceId]) {
        lo[kSurfaceId] = id;
        first = i;
      }
    }
    if (!first_stage) continue;
    for (int k = nl.start[i]; k < nl.start[i + 1]; ++k) lo[kSpacing2] = std::min(lo[kSpacing2], nl.xij[k].squaredNorm());
    if (d.geom->wall_entries(i).empty()) continue;
    for (const WallEntry& we : d.geom->wall_entries(i)) lo[kWallDistance] = std::min(lo[kWallDistance], we.distance);
    if (d.local.closed && !inside_closed_walls(s.x.col(i), d.local.segments)) {
      sums[kCrossings] += 1.0;
      if (id < lo[kCrossingId]) {
        lo[kCrossingId] = id;
        cross = i;
      }
      double depth = kInf;
      for (const auto& seg : d.local.segments) depth = std::min(depth, distance_to_segment(s.x.col(i), seg));
      if (-depth / dx_ < lo[kMinusDepth] || (-depth / dx_ == lo[kMinusDepth] && id < deep_id)) {
        lo[kMinusDepth] = -depth / dx_;
        deep = i;
        deep_id = id;
      }
    }
  }
  const double mine[kMins] = {lo[0], lo[1], lo[2], lo[3], lo[4]};
  d.comm->min(lo);
  if (first >= 0 && mine[kSurfaceId] == lo[kSurfaceId]) {
    sums[kSurfaceX] = s.x(0, first);
    sums[kSurfaceY] = s.x(1, first);
  }
  if (cross >= 0 && mine[kCrossingId] == lo[kCrossingId]) {
    sums[kCrossingX] = s.x(0, cross);
    sums[kCrossingY] = s.x(1, cross);
  }
  // Of the ranks holding the largest depth, the lowest id's.
  double deepest = deep >= 0 && mine[kMinusDepth] == lo[kMinusDepth] ? deep_id : kInf;
  if (first_stage) d.comm->min(std::span<double>(&deepest, 1));
  if (deep >= 0 && deep_id == deepest) {
    sums[kDeepX] = s.x(0, deep);
    sums[kDeepY] = s.x(1, deep);
  }
  d.comm->sum(sums);
  diag_.surface_particles = static_cast<int>(sums[kSurfaces]);
  diag_.first_surface = std::isfinite(lo[kSurfaceId]) ? Vec2(sums[kSurfaceX], sums[kSurfaceY]) : Vec2::Zero();
  if (first_stage) {
    diag_.min_spacing = std::isfinite(lo[kSpacing2]) ? std::sqrt(lo[kSpacing2]) / dx_ : 0.0;
    diag_.min_wall_distance = lo[kWallDistance] / dx_;
    diag_.wall_crossings = static_cast<int>(sums[kCrossings]);
    if (diag_.wall_crossings > 0) diag_.first_crossing = Vec2(sums[kCrossingX], sums[kCrossingY]);
    diag_.max_penetration = -lo[kMinusDepth];
    if (std::isfinite(deepest)) diag_.deepest_crossing = Vec2(sums[kDeepX], sums[kDeepY]);
  }

  // Free surfaces: the serial grid's cells, and the particles whose classification matters (within
  // 2R of an owned one, which is within s/2 of the box) and the reach of the local set (W - s/2).
  SurfaceGrid grid;
  if (free_surface_) {
    const parallel::Box& box = d.dd.decomposition().box(d.comm->rank());
    const double skin = kHaloSkin * 2.0 * (2.0 * h_);
    d.corners(grid);
    grid.box_lo = box.lo;
    grid.box_hi = box.hi;
    grid.relevant = 2.0 * (2.0 * h_) + 0.5 * skin;
    grid.complete = d.dd.halo().width() - 0.5 * skin;
  }
  const CorrectionContext ctx{s.x, d.prim.u, s.volume, *d.geom, d.local, d.surface, t, dt, dx_, h_, U_, free_surface_,
                              free_surface_ ? &grid : nullptr};
  correction_->compute(ctx, d.delta);
  if (free_surface_ && d.all_positions_needed(grid)) correction_->compute(ctx, d.delta);
  d.xdot = d.prim.u + d.delta;
  cut_wallward(*d.geom, d.local, opt_.wall_standoff * dx_, d.xdot,
               [&](const WallSegment& seg) { return walls_[seg.wall].motion_velocity(t); });
  if (opt_.pair_standoff > 0.0) {  // on the whole local set, as the serial run (the wide halo reaches far enough)
    const PairStandoffResult ps = apply_pair_standoff(*d.geom, d.local, t, d.xdot, &d.is_owned);
    double v[2] = {ps.max_change, double(ps.pairs)};
    d.comm->max(std::span<double>(&v[0], 1));
    d.comm->sum(std::span<double>(&v[1], 1));
    standoff_change_ = v[0];
    if (first_stage) diag_.standoff_pairs = static_cast<int>(v[1]);
  }
  timers_.correction += seconds_since(t0);

  t0 = Clock::now();
  FluxInput fin{*d.geom, d.local, d.prim, s.x, d.xdot, s.volume, walls_, eos_, mu_, dx_, t, case_->body_force(t)};
  if (d.narrow) {  // the owned particles' gradients, the ghosts' (and their xdot) from their owners
    fin.active = &d.narrow->active();
    d.flux.evaluate_gradients(fin);
    const auto t1 = Clock::now();
    d.narrow->exchange_transport(d.xdot, d.flux, d.dd.halo(), *d.comm);
    const double exchange = seconds_since(t1);
    timers_.halo += exchange;
    timers_.halo_transport += exchange;
    timers_.fluxes -= exchange;
    if (rates) d.flux.evaluate_rates(fin, *rates);
  } else if (rates) {
    d.flux.evaluate(fin, *rates);
  } else {
    d.flux.evaluate_gradients(fin);
  }
  // The owned particles' fallbacks, summed over the ranks: the serial count.
  double guards = 0.0;
  for (int o = 0; o < n; ++o) guards += d.flux.guarded(d.own_slot[o]) ? 1.0 : 0.0;
  d.comm->sum(std::span<double>(&guards, 1));
  diag_.guard_activations += static_cast<int>(guards);
  timers_.fluxes += seconds_since(t0);
}

// Every rank gets the same outcome: failed if any rank failed, with the lowest failing rank's reason.
Health Solver::agree(Health local) const {
  parallel::Communicator& comm = *dist_->comm;
  double failing = local.ok ? kInf : double(comm.rank());
  comm.min(std::span<double>(&failing, 1));
  if (!std::isfinite(failing)) return {};
  std::vector<double> text;
  if (comm.rank() == static_cast<int>(failing))
    for (char c : local.reason) text.push_back(static_cast<unsigned char>(c));
  const std::vector<double> all = comm.gather_all(text);
  std::string reason;
  for (double c : all) reason.push_back(static_cast<char>(static_cast<int>(c)));
  return {false, reason};
}

Health Solver::step_distributed(double dt_max) {
  Distributed& d = *dist_;
  const double dt_stable = stable_dt();
  const double dt = std::min(dt_stable, dt_max);
  if (!(dt > 0.0) || !std::isfinite(dt)) return {false, fmt::format("invalid time step {:.3g}", dt)};
  diag_.guard_activations = 0;
  rebuild_if_due(dt);
  const int n = d.owned();

  // Stage 1 at U^n.
  assemble_local(d.own);
  evaluate_local(t_, dt_stable, &d.k1, true);
  if (diag_.min_spacing < opt_.min_spacing_stop) {
    const NeighbourList& nl = d.geom->neighbours();
    int where = -1;
    double best = kInf;
    for (int o = 0; o < n; ++o) {
      const int i = d.own_slot[o];
      for (int k = nl.start[i]; k < nl.start[i + 1]; ++k)
        if (nl.xij[k].squaredNorm() < best) {
          best = nl.xij[k].squaredNorm();
          where = o;
        }
    }
    Health mine;
    if (where >= 0 && std::sqrt(best) / dx_ == diag_.min_spacing)
      mine = {false, fmt::format("particles collapsed: minimum spacing {:.3g} dx at ({:.4g}, {:.4g})", diag_.min_spacing,
                                 d.own.x(0, where), d.own.x(1, where))};
    Health h = agree(mine);
    if (h.ok) h = {false, fmt::format("particles collapsed: minimum spacing {:.3g} dx", diag_.min_spacing)};
    return h;
  }
  if (Health h = check_voids(t_); !h.ok) return h;  // diag_ is global: the same on every rank
  if (diag_.wall_crossings > 0 && diag_.max_penetration > opt_.wall_penetration_stop)
    return {false, fmt::format("a particle crossed a wall: {:.3g} dx outside at ({:.4g}, {:.4g})", diag_.max_penetration,
                               diag_.deepest_crossing.x(), diag_.deepest_crossing.y())};
  d.xdot1.resize(kDim, n);
  double md1 = 0.0;
  for (int o = 0; o < n; ++o) {
    d.xdot1.col(o) = d.xdot.col(d.own_slot[o]);
    md1 = std::max(md1, d.delta.col(d.own_slot[o]).squaredNorm());
  }
  md1 = std::sqrt(md1);
  const double sc1 = standoff_change_;  // global (evaluate_local)

  auto t0 = Clock::now();
  d.stage.resize(n);
  for (int i = 0; i < n; ++i) {
    const int k = d.own_slot[i];
    d.stage.x.col(i) = d.own.x.col(i) + dt * d.xdot1.col(i);
    d.stage.mass[i] = d.own.mass[i] + dt * d.k1.dmass[k];
    d.stage.momentum.col(i) = d.own.momentum.col(i) + dt * d.k1.dmomentum.col(k);
    d.stage.volume[i] = d.own.volume[i] + dt * d.k1.dvolume[k];
  }
  timers_.update += seconds_since(t0);
  if (Health h = agree(check(d.stage)); !h.ok) return h;

  // Stage 2 at U^(1); Heun's combination U^(n+1) = U^n + dt/2 (k1 + k2).
  assemble_local(d.stage);
  evaluate_local(t_ + dt, dt_stable, &d.k2, false);
  if (Health h = check_voids(t_ + dt); !h.ok) return h;
  t0 = Clock::now();
  const double hdt = 0.5 * dt;
  double md2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const int k = d.own_slot[i];
    d.stage.x.col(i) = domain_.wrap(Vec2(d.own.x.col(i) + hdt * (d.xdot1.col(i) + d.xdot.col(k))));
    d.stage.mass[i] = d.own.mass[i] + hdt * (d.k1.dmass[k] + d.k2.dmass[k]);
    d.stage.momentum.col(i) = d.own.momentum.col(i) + hdt * (d.k1.dmomentum.col(k) + d.k2.dmomentum.col(k));
    d.stage.volume[i] = d.own.volume[i] + hdt * (d.k1.dvolume[k] + d.k2.dvolume[k]);
    md2 = std::max(md2, d.delta.col(k).squaredNorm());
  }
  timers_.update += seconds_since(t0);
  if (Health h = agree(check(d.stage)); !h.ok) return h;

  std::swap(d.own, d.stage);
  t_ += dt;
  dt_ = dt;
  ++steps_;
  double md = std::max(md1, std::sqrt(md2));
  d.comm->max(std::span<double>(&md, 1));
  max_delta_ = md + std::max(sc1, standoff_change_);
  primitives_of(d.own, eos_, d.own_prim);
  return {};
}

void Solver::refresh_distributed() {
  Distributed& d = *dist_;
  const double dt_stable = stable_dt();  // collective
  const int n = d.owned();
  std::vector<double> pack(static_cast<std::size_t>(n) * kGatherRecord);
  for (int i = 0; i < n; ++i) {
    double* r = pack.data() + std::ptrdiff_t(i) * kGatherRecord;
    r[0] = double(d.ids[i]);
    r[1] = d.own.x(0, i);
    r[2] = d.own.x(1, i);
    r[3] = d.own.mass[i];
    r[4] = d.own.momentum(0, i);
    r[5] = d.own.momentum(1, i);
    r[6] = d.own.volume[i];
  }
  const std::vector<double> all = d.comm->gather(pack);
  if (d.comm->rank() == 0) {
    // The whole state in id order (a serial run's index is its id), refreshed as the serial run is.
    const std::size_t records = all.size() / kGatherRecord;
    if (records != static_cast<std::size_t>(size()))
      throw std::logic_error(fmt::format("Solver::refresh: gathered {} particles of {}", records, size()));
    for (std::size_t k = 0; k < records; ++k) {
      const double* r = all.data() + k * kGatherRecord;
      const auto i = static_cast<Eigen::Index>(r[0]);
      state_.x.col(i) = Vec2(r[1], r[2]);
      state_.mass[i] = r[3];
      state_.momentum.col(i) = Vec2(r[4], r[5]);
      state_.volume[i] = r[6];
    }
    refresh_with(dt_stable);  // leaves the correction-speed bound (global since the step) alone
  }
}

}  // namespace fvpm
