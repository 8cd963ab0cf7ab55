// Halo (ghost) particles of a subdomain: copies of the particles (of other ranks, and periodic
// images of its own) within the halo width w of it.
//
// A ghost is a particle j with a periodic image k (k_c in {-1, 0, 1} in periodic directions, 0 in
// the others), placed at x_j + shift, shift_c = k_c * period_c, closer than w to the subdomain
// (Euclidean distance to the box, so corners are rounded); j's own rank gets it only for k != 0.
// Periodic images are thereby ordinary ghosts with their shift recorded, so kernels working on
// owned + ghost particles need no minimum image. Positions are wrapped (Domain::wrap) and w must
// not exceed a periodic length (rank_limits.hpp), so shifts beyond one period never matter.
//
// The send lists are built at a Verlet rebuild (after the migration) and reused at every stage:
// between rebuilds the ghosts are the same particles, only their values are exchanged.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "solver/domain.hpp"
#include "solver/parallel/bisection.hpp"
#include "solver/parallel/communicator.hpp"
#include "solver/types.hpp"

namespace fvpm::parallel {

using Image = std::array<int, kDim>;  // periodic image k of a ghost (shift = k * period)

// What one rank sends to one destination rank: owned particle index[e] as image image[e].
struct SendList {
  int rank = 0;
  std::vector<int> index;
  std::vector<Image> image;
  int size() const { return static_cast<int>(index.size()); }
};

// The send lists of rank `me` (destinations ascending; within one, indices ascending and images in
// a fixed order), from its owned positions. No communication: every rank can compute any rank's.
std::vector<SendList> build_send_lists(const Decomposition& decomposition, const Points& x_owned, const Domain& domain,
                                       double width, int me);

Vec2 image_shift(const Image& k, const Domain& domain);

// One array exchanged for the ghosts: rows x owned values in, rows x ghosts() values out (column
// major, as Points and Scalars store them). shifted: positions, ghost = owner's value + shift.
struct HaloField {
  const double* owned;
  double* ghost;
  int rows;
  bool shifted = false;
};

class Halo {
 public:
  // Collective, at a rebuild: the send lists of this rank and the ghosts it receives, in order of
  // source rank, then the source's send order.
  void build(const Decomposition& decomposition, const Points& x_owned, const std::vector<std::int64_t>& ids,
             const Domain& domain, double width, Communicator& comm);

  int ghosts() const { return static_cast<int>(ghost_ids_.size()); }
  double width() const { return width_; }
  const std::vector<std::int64_t>& ghost_ids() const { return ghost_ids_; }
  const std::vector<int>& ghost_ranks() const { return ghost_ranks_; }  // source (owner) rank of each ghost
  const std::vector<Image>& ghost_images() const { return ghost_images_; }
  const Points& ghost_shifts() const { return ghost_shifts_; }         // 2 x ghosts()
  const std::vector<SendList>& sends() const { return sends_; }
  // Ghosts sent to other ranks per exchange (self images excluded): the message volume.
  long long sent_to_others() const;

  // Collective, at every stage: ghost values of the owned arrays, through the send lists of the
  // last build (the owned arrays must still have the layout they had then). One message per
  // neighbour rank for all the fields together.
  void exchange(std::span<const HaloField> fields, Communicator& comm);
  void exchange_positions(const Points& x_owned, Points& x_ghost, Communicator& comm);
  void exchange(const Points& owned, Points& ghost, Communicator& comm);
  void exchange(const Scalars& owned, Scalars& ghost, Communicator& comm);

 private:
  struct Source {
    int rank, first, count;  // ghosts first .. first + count - 1 come from rank
  };
  std::vector<SendList> sends_;
  std::vector<Source> sources_;
  std::vector<std::int64_t> ghost_ids_;
  std::vector<int> ghost_ranks_;
  std::vector<Image> ghost_images_;
  Points ghost_shifts_;
  double width_ = 0.0;
  int owned_ = 0, me_ = 0;
  std::vector<std::vector<double>> send_buf_, recv_buf_;
};

}  // namespace fvpm::parallel
