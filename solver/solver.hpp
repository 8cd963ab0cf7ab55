// The weakly compressible ALE FVPM solver: SSP-RK2 (Heun) on (x, M, P, V), geometry recomputed
// at every stage, transport velocity xdot = u + delta from a TransportCorrection, and health
// monitors after every step. A step that breaks down is undone: the state stays at the last good
// step and step() reports why.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "solver/case.hpp"
#include "solver/correction.hpp"
#include "solver/fluxes.hpp"
#include "solver/geometry.hpp"
#include "solver/options.hpp"
#include "solver/pair_standoff.hpp"
#include "solver/particles.hpp"

namespace fvpm {

namespace parallel {
class Communicator;
}

struct Health {
  bool ok = true;
  std::string reason;
};

struct StepDiagnostics {
  int guard_activations = 0;   // gradient-guard fallbacks, summed over the step's stages
  int surface_particles = 0;   // particles with a free-surface vector (last stage)
  Vec2 first_surface = Vec2::Zero();
  double min_spacing = 0.0;    // smallest pair distance / dx (first stage)
  double min_wall_distance = 0.0;  // smallest particle-wall distance / dx (first stage; inf without walls)
  int wall_crossings = 0;      // particles outside a closed wall loop (first stage)
  Vec2 first_crossing = Vec2::Zero();
  double max_penetration = 0.0;  // deepest centre outside the walls / dx (first stage)
  Vec2 deepest_crossing = Vec2::Zero();
  double max_correction = 0.0; // max |delta| / U (last stage)
  double mean_correction = 0.0;
  double cap_fraction = 0.0;   // fraction of particles with |delta| at the cap
  int standoff_pairs = 0;      // closing pairs closer than numerics.pair_standoff (first stage)
};

struct VoidEvent {
  double t;
  int particles;
  Vec2 position;  // of the first void particle
};

// A stored point of a run to continue from (`fvpm resume`): the conserved fields and particle ids,
// the time, step count and last step, the correction-speed bound of the CFL estimate
// (Solver::correction_speed_bound()), and the void events so far.
struct RestartPoint {
  ParticleState state;
  std::vector<std::int64_t> ids;  // empty: 0 .. N-1
  double t = 0.0;
  long steps = 0;
  double last_dt = 0.0;
  double correction_speed_bound = 0.0;
  std::vector<VoidEvent> void_events;
};

// The halo of a distributed run (docs/parallel.md): wide, (3 + skin) 2R, every kernel run
// redundantly on the ghosts, one exchange per stage; narrow, (1 + skin) 2R, the kernels on the owned
// particles only and three exchanges per stage (solver/narrow_halo.hpp; not for free surfaces).
enum class HaloMode { wide, narrow };

struct Timers {
  double geometry = 0.0, correction = 0.0, fluxes = 0.0, update = 0.0;
  // Distributed runs only: halo exchanges with the layout of the local set, and halo rebuilds
  // (displacement check, migration, halo lists, layout).
  double halo = 0.0, rebuild = 0.0;
  // The narrow halo's two extra exchanges (parts of `halo`, which also holds the state exchange):
  // the ghosts' A_ji after the geometry, their xdot and gradients after the gradient phase.
  double halo_one_sided = 0.0, halo_transport = 0.0;
};

class Solver {
 public:
  Solver(const Case& case_, std::unique_ptr<TransportCorrection> correction, const SolverOptions& options);
  ~Solver();

  // Distributed run over the ranks of comm (docs/parallel.md; solver_distributed.cpp), called once
  // by every rank right after construction (each rank built the same replicated initial state).
  // From then on step() advances only this rank's particles (owned + ghosts within halo_width of
  // its subdomain; the wide halo: the serial kernels run unchanged on them; the narrow one: on the
  // owned particles only, with the ghosts' dependencies exchanged), the time step and health checks are global, and refresh() gathers the state to rank 0,
  // which refreshes it serially: after a refresh, rank 0's accessors show the whole run exactly as
  // a serial solver would (state in id order), the other ranks' only time, steps and last dt.
  // Every step() and refresh() is then collective. May follow steps or restore() (fvpm resume on
  // any rank count); throws std::invalid_argument when already distributed or when the particles
  // are not in id order. restore() is refused after it.
  // HaloMode::narrow: the narrow halo (halo_width(HaloMode::narrow) at least); throws
  // std::invalid_argument for a case with a free surface (narrow_halo_possible()).
  void distribute(parallel::Communicator& comm, double halo_width, HaloMode mode = HaloMode::wide);
  bool distributed() const { return dist_ != nullptr; }
  // The halo width the distributed step needs: every dependency of an owned particle's rates lies
  // within 3 x 2R (docs/parallel.md), plus kHaloSkin x 2R for the motion between halo rebuilds;
  // with the narrow halo, 1 x 2R plus the skin.
  double halo_width(HaloMode mode = HaloMode::wide) const;
  HaloMode halo_mode() const;
  // The narrow halo needs no surface classification beyond 2R: cases without a free surface.
  // Nor the pair standoff (it would need the ghosts' transport velocity after it: another exchange).
  bool narrow_halo_possible() const { return !free_surface_ && !(opt_.pair_standoff > 0.0); }
  static constexpr double kHaloSkin = 0.25;
  // Distributed: halo rebuilds (migrations) so far, and the particles of this rank's local set
  // that it does not own (each once: periodic images of a particle are one ghost).
  long halo_rebuilds() const;
  // Distributed free-surface runs: stages whose surface classification was redone with every
  // particle's position (a local set could not decide a probe; docs/parallel.md).
  long surface_fallbacks() const;
  int ghosts() const;
  int owned() const;  // particles this rank owns (size() when not distributed)

  // Advance one step, dt = min(stable dt, dt_max). On a breakdown the state is restored.
  Health step(double dt_max);
  // Recompute geometry, primitives and the transport velocity at the current state (for output).
  // The rates are not needed there: only the gradient phase of the fluxes runs (for its guard
  // count), and the geometry computes the exact volumes as well. It does not touch what the next
  // step uses (the state, t, the correction-speed bound), so outputs and series rows do not
  // perturb the trajectory; only the step lengths shortened to reach their times do.
  void refresh();
  // A serial step right after a refresh() at the same state (nothing stepped, restored or
  // distributed since) and the same stable dt starts from the refresh's evaluation: its geometry,
  // primitives, surface flags, correction and flux gradients are exactly what the first stage
  // would compute (same inputs: state, t, walls_at(t), dt_stable), so only the rest of the fluxes
  // runs. Off: every step evaluates its first stage (to test that the reuse changes nothing).
  void set_refresh_reuse(bool on) { reuse_refresh_ = on; }
  long reused_first_stages() const { return reused_first_stages_; }  // steps that reused one
  // Geometric volumes at the current state (exact, for diagnostics): those of the last refresh()
  // while the state has not moved on, else from a fresh geometry.
  std::vector<double> geometric_volume();

  // Continue from a stored point (`fvpm resume`). Ends with refresh(), as an output does, so a run
  // resumed from output k repeats the uninterrupted run bit for bit. Throws std::invalid_argument
  // if the particle count differs from the case's.
  void restore(RestartPoint point);
  // max |delta| entering stable_dt(): the larger of the last step's two stages (at the start, the
  // correction at the initial state; after restore(), the stored value), plus the larger of the
  // two stages' largest change by the pair standoff (0 when it does not act).
  double correction_speed_bound() const { return max_delta_; }

  double time() const { return t_; }
  long steps() const { return steps_; }
  double last_dt() const { return dt_; }
  double stable_dt() const;
  int size() const { return state_.size(); }

  const ParticleState& state() const { return state_; }
  const Primitives& primitives() const { return prim_; }
  const Points& transport_velocity() const { return xdot_; }
  const Points& correction() const { return delta_; }
  const Geometry& geometry() const { return geom_; }
  const Domain& domain() const { return domain_; }
  const StepDiagnostics& diagnostics() const { return diag_; }
  const Timers& timers() const { return timers_; }
  const Tait& eos() const { return eos_; }
  const TransportCorrection& correction_method() const { return *correction_; }
  const SolverOptions& options() const { return opt_; }
  double dx() const { return dx_; }
  double smoothing_length() const { return h_; }
  double reference_velocity() const { return U_; }
  const std::vector<char>& surface_flags() const { return surface_; }
  // Global particle ids (0 .. N-1 at the start): ids()[i] is particle i's, and travels with it if
  // the particles are ever reordered (for locality, or by a domain decomposition).
  const std::vector<std::int64_t>& ids() const { return ids_; }
  // The wall segments at time t (moving walls displaced, removed ones dropped), from the case's walls.
  std::vector<WallSegment> walls_at(double t) const;
  // Steps at which a tolerated numerical void was seen (cases without a physical free surface).
  const std::vector<VoidEvent>& void_events() const { return void_events_; }

 private:
  // One right-hand side at state s: geometry, primitives, surface flags, transport velocity and,
  // with rates given, the fluxes (without: their gradient phase only). `volumes`: the geometry
  // also computes the exact volumes.
  void evaluate(const ParticleState& s, double t, double dt, Rates* rates, bool first_stage, bool volumes = false);
  void update_primitives(const ParticleState& s);
  // rho, u, p, c of state s by the equation of state (also for the owned part of a distributed run).
  static void primitives_of(const ParticleState& s, const Tait& tait, Primitives& prim);
  double stable_dt_for(double max_signal_speed) const;  // stable_dt() from max (c + |u|)
  void refresh_with(double dt_stable);                  // refresh() at a given stable dt

  // The distributed step (solver_distributed.cpp).
  struct Distributed;
  Health step_distributed(double dt_max);
  void refresh_distributed();
  double stable_dt_distributed() const;
  void rebuild_if_due(double dt);
  void assemble_local(const ParticleState& owned);
  void evaluate_local(double t, double dt, Rates* rates, bool first_stage);
  Health agree(Health local) const;
  struct DistributedDeleter {
    void operator()(Distributed* d) const;  // where Distributed is complete
  };
  std::unique_ptr<Distributed, DistributedDeleter> dist_;
  Health check(const ParticleState& s) const;
  Health check_voids(double t);

  void apply_wall_standoff(double t);  // numerics.wall_standoff on xdot_
  // numerics.pair_standoff on xdot (after the wall standoff; solver/pair_standoff.hpp) of the
  // particles of g; returns the largest change over the counted ones (nullptr: all).
  PairStandoffResult apply_pair_standoff(const Geometry& g, const Domain& domain, double t, Points& xdot,
                                         const std::vector<char>* counted);
  void move_walls(double t);  // displaces moving walls and drops removed ones (domain_.segments)

  Domain domain_;
  std::vector<WallSegment> segments0_;  // wall segments at t = 0 (moving walls are displaced from these)
  bool moving_walls_ = false;
  const Case* case_;  // outlives the solver (body force at the stage time)
  double max_body_force_ = 0.0;
  Tait eos_;
  double mu_, dx_, h_, U_;
  bool free_surface_;
  std::vector<WallProperties> walls_;
  std::unique_ptr<TransportCorrection> correction_;
  SolverOptions opt_;
  FluxEvaluator flux_;

  ParticleState state_, stage_;
  std::vector<std::int64_t> ids_;
  Primitives prim_;
  Geometry geom_;
  Points delta_, xdot_, xdot1_;
  Rates k1_, k2_;
  std::vector<char> surface_;
  StepDiagnostics diag_;
  Timers timers_;
  double t_ = 0.0, dt_ = 0.0;
  long steps_ = 0;
  bool volumes_at_state_ = false;  // geom_ holds the exact volumes of state_ (set by refresh())
  // The evaluation of the last refresh() is still in geom_, prim_, surface_, delta_, xdot_, diag_'s
  // first-stage fields and flux_'s gradients (cleared by every evaluate() and restore()), made
  // with stable dt first_stage_dt_ and guard count first_stage_guards_.
  bool first_stage_ready_ = false;
  double first_stage_dt_ = 0.0;
  int first_stage_guards_ = 0;
  bool reuse_refresh_ = true;
  long reused_first_stages_ = 0;
  double max_delta_ = 0.0;
  PairStandoff pair_standoff_;
  double standoff_change_ = 0.0;  // max |xdot change| by the pair standoff at the last evaluation
  std::vector<VoidEvent> void_events_;
};

}  // namespace fvpm
