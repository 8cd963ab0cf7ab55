// Cell-list neighbour search with periodic wrap.
//
// Output is a CSR list: for particle i, entries k in [start[i], start[i+1]) hold the
// neighbour index j (ascending) and the minimum-image displacement x_j - x_i, for every
// j != i with |x_j - x_i| < cutoff, and rev[k], the entry of j's list that points back to i.
// The list is symmetric. Cost O(N) for bounded density.
// Periodic directions must be at least 3 cutoffs long (so every image pair is unique).
#pragma once

#include <cstdint>
#include <vector>

#include "solver/domain.hpp"
#include "solver/types.hpp"

namespace fvpm {

struct NeighbourList {
  std::vector<int> start;  // size N+1
  std::vector<int> j;      // neighbour index
  std::vector<Vec2> xij;   // x_j - x_i (minimum image)
  std::vector<int> rev;    // the entry j -> i of entry k
  int size(int i) const { return start[i + 1] - start[i]; }
};

void find_neighbours(const Points& x, const Domain& domain, double cutoff, NeighbourList& out);

// The cell list's arrays, kept by NeighbourCache from rebuild to rebuild (no new allocations and
// page faults at each).
struct CellListScratch {
  std::vector<int> cell_of, cell_start, sorted, slot, fill, cursor;
  std::vector<Vec2> xs;
};

// Verlet list: the same neighbour list as find_neighbours (same j in the same order), from a
// list with the larger cutoff c + s built at reference positions x_ref and kept while every
// particle is within s/2 of its reference position (then no pair can have come from beyond c + s
// to within c). Each call filters that list at the current positions: cost O(pairs) instead of
// a cell search. The skin is s = skin_fraction * c, reduced where a periodic length is shorter
// than 3 (c + s).
//
// Output contract: out is exactly the list of every j != i with |d| < c, j ascending, and
// d = xij = min_image(x_j - x_i) computed from the current positions, so the result depends on
// x alone, not on when the list was last rebuilt (find_neighbours_brute_force gives the same
// numbers bit for bit). Throws std::invalid_argument as find_neighbours does. The reverse
// entries come from the wide list's (found once per rebuild) through the place of every wide
// entry in its particle's filtered list, with no search per call: the filter keeps a pair in both
// directions or in neither, because min_image(-d) = -min_image(d) exactly.
//
// The filter: a pair closer than c - s at the rebuild is within c until the next one (each end
// moves by less than s/2), so only the wide entries that were beyond c - s ("unsure", about a
// third) are measured for the counts; the kept entries are measured once more, for their d.
class NeighbourCache {
 public:
  explicit NeighbourCache(double skin_fraction = 0.1) : skin_fraction_(skin_fraction) {}
  void find(const Points& x, const Domain& domain, double cutoff, NeighbourList& out);
  long rebuilds() const { return rebuilds_; }
  long calls() const { return calls_; }
  // Per particle: 1 if its list (the j) differs from the previous call's, 0 if it is the same.
  // Between rebuilds exact; across a rebuild from a hash of the lists (a collision would call a
  // changed list the same: only for uses whose results do not depend on it, the geometry's warm
  // start of its event sort).
  const std::vector<char>& changed() const { return changed_; }
  // The wide list's CSR offsets (size N+1), fixed between rebuilds: slots per particle for data
  // kept from call to call (the geometry's event orders).
  const std::vector<int>& wide_offsets() const { return wide_.start; }

 private:
  bool valid_for(const Points& x, const Domain& domain, double cutoff) const;
  void rebuild(const Points& x, const Domain& domain, double cutoff);
  double skin_fraction_;
  NeighbourList wide_;               // neighbours within cutoff_ + skin_ at x_ref_ (j, rev; no xij)
  std::vector<std::uint8_t> keep_;   // per wide entry: within the cutoff (fixed 1 for the sure ones)
  std::vector<int> rank_;            // per wide entry: its place in its particle's filtered list, or -1
  std::vector<int> kept_;            // per particle from wide_.start[i]: its kept wide entries
  std::vector<int> unsure_start_, unsure_;  // per particle (CSR): the wide entries beyond c - s at the rebuild
  std::vector<char> changed_;
  std::vector<std::uint64_t> hash_;  // per particle: the hash of its list before a rebuild
  CellListScratch scratch_;
  Points x_ref_;
  double cutoff_ = -1.0, skin_ = 0.0;
  bool periodic_[kDim] = {false, false};
  Vec2 lo_ = Vec2::Zero(), hi_ = Vec2::Zero();
  long rebuilds_ = 0, calls_ = 0;
};

// O(N^2) reference used by the tests.
void find_neighbours_brute_force(const Points& x, const Domain& domain, double cutoff, NeighbourList& out);

}  // namespace fvpm
