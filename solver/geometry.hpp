// Exact FVPM geometry for the top-hat kernel in 2-D.
//
// Every particle i has the disk B_i of radius R (R = 2h). With sigma(x) the number of disks
// covering x, the test functions are psi_i = [x in B_i] / sigma on the fluid domain Omega.
// This class evaluates, exactly (up to round-off), for every particle:
//
//   A_ij    one-sided interaction vector: sum over arcs a of C_i = dB_i inside B_j and Omega
//           of  int_a n_i ds / (sigma+ sigma-)   (sigma+ = covering count just outside C_i,
//           sigma- = sigma+ + 1). Gamma_ij = A_ij - A_ji points from i to j, Gamma_ij = -Gamma_ji.
//           The split is what makes the ALE face velocity exact: A_ij moves with x_i, A_ji with x_j.
//   beta_i  wall vector per wall segment b: sum over pieces q of b inside B_i of
//           (L_q / sigma_q) n_b  (n_b outward, into the wall); stored with the signed distance
//           d_ib = (a_b - x_i) . n_b and the psi-weighted centroid of the pieces.
//   beta_fs free-surface vector: arcs of C_i inside Omega covered by no other disk.
//   fs_moment  T_i = int_fs (x - x_i) n^T ds = R int_fs n n^T ds over the same free arcs: the exact
//           boundary integral of a linear potential, int_fs phi n ds = T_i grad phi for
//           phi(x_i) = 0 (the free-surface part of the well-balanced body force).
//   V_i     volume int_Omega psi_i, by Green's theorem (optional: it is needed only for the
//           initial state and diagnostics; the solver integrates V with the GCL).
//
// Identities (tested): Gamma_ij = -Gamma_ji exactly; sum_j Gamma_ij + sum_b beta_ib + beta_fs = 0
// to round-off; sum_i V_i = |Omega intersected with the union of disks|.
//
// Algorithm per particle (O(n log n) in its n neighbours): intersection points of C_i with every
// neighbour circle (entry/exit events) and every wall segment (neutral events), sorted by a
// pseudo-angle; a sweep keeps the covering count. The arc of C_i inside B_j is contiguous (from
// j's entry to its exit event), so A_ij is a difference of prefix sums of the arc terms: O(n)
// after the sort instead of O(n sigma) for a per-arc update of every covering neighbour. Arcs outside Omega are found by
// the parity of wall crossings on the chord from x_i, re-tested at other arc points when the
// chord passes within round-off of a wall vertex. Arcs shorter than arc_tol are dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "solver/domain.hpp"
#include "solver/neighbour_search.hpp"
#include "solver/segment_grid.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct WallEntry {
  int segment;     // index into Domain::segments
  Vec2 beta;       // beta_ib
  double d;        // (a_b - x_i) . n_b, signed perpendicular distance to the segment's line
  double distance; // distance from x_i to the segment itself (differs from d past its ends)
  Vec2 centroid;   // psi-weighted centroid of the wall pieces (absolute coordinates)
};

struct GeometryStats {
  int degenerate_retests = 0;  // arcs whose inside test had to be repeated (vertex on a chord)
  int coincident_pairs = 0;    // neighbours closer than 1e-12 R (skipped)
  int max_neighbours = 0;
  int warm_sorts = 0;          // event orders warm-started from the previous compute's
};

// The free-surface decision, made here once for the solver, the corrections and the diagnostics:
// particle i has a free surface (a free-surface vector that counts) when
//   |beta_fs,i| > kFreeSurfaceFraction sum_j |Gamma_ij|,
// or it has a free-surface vector but no interface area, or no neighbour at all. The fraction only
// separates round-off (|beta_fs| ~ 1e-16 of the area inside the fluid) from real free arcs; which
// flagged particles are a physical surface and which the rim of a void is decided afterwards by
// methods/free_surface_rules.hpp.
inline constexpr double kFreeSurfaceFraction = 1e-3;

class Geometry {
 public:
  // Support radius R of every particle. Phases (geometry.cpp): the neighbour list and the reverse
  // entries; per particle the local walls, the events on C_i, the arc sweep (each A_ij also stored
  // as the A_ji of its reverse entry) and the wall pieces; the wall entries gathered into CSR; the
  // volumes.
  void compute(const Points& x, const Domain& domain, double R, bool compute_volume);
  // The same for the particles with active[i] != 0 only (the owned particles of a distributed run's
  // narrow halo, docs/parallel.md): the neighbour list is every particle's, but the sweeps, wall
  // pieces and free-surface vectors are those of the active particles; an inactive particle has no
  // wall entries, zero free-surface vectors, and its A_ij (and their A_ji slots) are zero until
  // set_one_sided() supplies them. An active particle's values are compute()'s bit for bit.
  void compute_active(const Points& x, const Domain& domain, double R, const std::vector<char>& active);
  // Sets A_ij of entry k (and the A_ji of its reverse entry) to a value computed elsewhere (by the
  // owner of the entry's particle; the narrow halo).
  void set_one_sided(int k, const Vec2& a) {
    A_[k] = a;
    A_ji_[nl_.rev[k]] = a;
  }

  int size() const { return static_cast<int>(beta_fs_.size()); }
  // Neighbours within 2R: entry k of particle i (k in [start[i], start[i+1])) is j = j[k], x_ij = xij[k].
  const NeighbourList& neighbours() const { return nl_; }
  const Vec2& one_sided(int k) const { return A_[k]; }  // A_ij of entry k
  // A_ji of entry k (= one_sided(reverse(k))), stored beside A_ij so that the loops over i's
  // entries read it in order instead of from j's list.
  const Vec2& other_side(int k) const { return A_ji_[k]; }
  int reverse(int k) const { return nl_.rev[k]; }       // the entry j -> i of entry k
  Vec2 gamma(int k) const { return A_[k] - A_ji_[k]; }
  const Vec2& free_surface_vector(int i) const { return beta_fs_[i]; }
  const Mat2& free_surface_moment(int i) const { return fs_moment_[i]; }  // T_i (zero unless beta_fs is)
  // The wall entries of particle i (one per wall segment its support reaches, periodic images merged).
  std::span<const WallEntry> wall_entries(int i) const {
    return {walls_.data() + wall_start_[i], walls_.data() + wall_start_[i + 1]};
  }
  const std::vector<double>& volumes() const { return volume_; }  // geometric volumes (empty unless computed)
  // The whole arrays, read-only (tests and diagnostics): per entry k A_ij, the reverse entry and the
  // arc weights S (volumes only); per particle beta_fs; the wall entries of all particles in CSR
  // (particle i's are [wall_offsets()[i], wall_offsets()[i + 1])).
  const std::vector<Vec2>& one_sided() const { return A_; }
  const std::vector<Vec2>& other_sides() const { return A_ji_; }  // A_ji of every entry
  const std::vector<int>& reverse() const { return nl_.rev; }
  const std::vector<double>& arc_weights() const { return S_; }
  const std::vector<Vec2>& free_surface_vectors() const { return beta_fs_; }
  const std::vector<int>& wall_offsets() const { return wall_start_; }
  const std::vector<WallEntry>& wall_entries() const { return walls_; }
  const GeometryStats& stats() const { return stats_; }
  bool has_free_surface(int i) const;  // see kFreeSurfaceFraction

 private:
  struct Workspace;  // per-thread scratch of the per-particle phases (geometry.cpp)
  void reset(int N, bool compute_volume);
  void compute_particles(const Points& x, const Domain& domain, double R, bool compute_volume, const char* active);
  void particle(int i, const Points& x, const Domain& domain, const std::vector<Vec2>& shifts, double R,
                bool compute_volume, Workspace& w);
  void sort_events(int i, Workspace& w);
  void prepare_kept_orders(int N);
  void gather_wall_entries();
  void volumes_from_arcs();

  NeighbourList nl_;
  std::vector<Vec2> A_;          // A_ij for entry k
  std::vector<Vec2> A_ji_;       // A_ji for entry k
  std::vector<double> S_;        // arc-length weight sum R|a|/(s+ s-) for entry k (volume only)
  std::vector<Vec2> beta_fs_;    // per particle
  std::vector<Mat2> fs_moment_;  // per particle, T_i
  std::vector<double> volume_;   // geometric volume (if computed)
  std::vector<int> wall_start_;  // CSR into walls_, size N+1
  std::vector<WallEntry> walls_;
  GeometryStats stats_;

  NeighbourCache neighbours_;    // Verlet list: rebuilt only when particles have moved far enough
  SegmentGrid walls_near_;       // the wall images within R of each cell (rebuilt per compute)
  std::vector<double> own_arc_;  // sum R|a|/sigma- over i's own arcs (volume)
  std::vector<double> wall_vol_; // wall-piece volume term
  std::vector<std::vector<WallEntry>> wall_tmp_;
  // The event order of every particle from the previous compute (the warm start of the next one's
  // sort; geometry.cpp, sort_events): uint8 event indices in a slot per particle (slot_start_, sized
  // from the wide list at a Verlet rebuild; slot_overflow_: an order did not fit), and their count
  // (0: none kept). kept_epoch_: the rebuild count of the last compute.
  static constexpr std::size_t kOrderSlack = 8;
  std::vector<std::uint8_t> kept_order_;
  std::vector<std::size_t> slot_start_;
  std::vector<std::uint8_t> kept_n_;
  long kept_epoch_ = -1;
  bool slot_overflow_ = false;
};

}  // namespace fvpm
