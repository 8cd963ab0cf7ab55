#include "solver/parallel/halo.hpp"

#include <bit>
#include <stdexcept>
#include <string>

namespace fvpm::parallel {

namespace {
// The periodic images to try: k in {-1, 0, 1} per periodic direction, 0 first.
std::vector<Image> images(const Domain& d) {
  std::vector<Image> out{Image{0, 0}};
  for (int c = 0; c < kDim; ++c) {
    if (!d.periodic[c]) continue;
    const std::size_t n = out.size();
    for (std::size_t s = 0; s < n; ++s)
      for (int k : {-1, 1}) {
        Image im = out[s];
        im[c] = k;
        out.push_back(im);
      }
  }
  return out;
}
}  // namespace

Vec2 image_shift(const Image& k, const Domain& domain) {
  Vec2 s = Vec2::Zero();
  for (int c = 0; c < kDim; ++c)
    if (k[c]) s[c] = k[c] * domain.period(c);
  return s;
}

std::vector<SendList> build_send_lists(const Decomposition& dec, const Points& x, const Domain& domain, double width,
                                       int me) {
  const std::vector<Image> ims = images(domain);
  std::vector<Vec2> shifts;
  for (const Image& k : ims) shifts.push_back(image_shift(k, domain));
  Box periodic_box;  // images farther than w from it cannot be near any subdomain
  for (int c = 0; c < kDim; ++c)
    if (domain.periodic[c]) {
      periodic_box.lo[c] = domain.lo[c];
      periodic_box.hi[c] = domain.hi[c];
    }
  std::vector<SendList> lists(static_cast<std::size_t>(dec.ranks()));
  for (int r = 0; r < dec.ranks(); ++r) lists[r].rank = r;
  std::vector<int> near;
  for (int i = 0; i < static_cast<int>(x.cols()); ++i)
    for (std::size_t m = 0; m < ims.size(); ++m) {
      const Vec2 p = x.col(i) + shifts[m];
      if (m > 0 && periodic_box.distance(p) >= width) continue;
      dec.ranks_near(p, width, near);
      for (int r : near) {
        if (r == me && m == 0) continue;  // the particle itself
        lists[r].index.push_back(i);
        lists[r].image.push_back(ims[m]);
      }
    }
  std::vector<SendList> out;
  for (auto& l : lists)
    if (l.size()) out.push_back(std::move(l));
  return out;
}

void Halo::build(const Decomposition& dec, const Points& x, const std::vector<std::int64_t>& ids, const Domain& domain,
                 double width, Communicator& comm) {
  const int R = comm.size();
  if (dec.ranks() != R)
    throw std::invalid_argument("Halo::build: a decomposition into " + std::to_string(dec.ranks()) + " subdomains for " +
                                std::to_string(R) + " ranks");
  if (ids.size() != static_cast<std::size_t>(x.cols()))
    throw std::invalid_argument("Halo::build: the positions and ids differ in length");
  width_ = width;
  owned_ = static_cast<int>(x.cols());
  me_ = comm.rank();
  sends_ = build_send_lists(dec, x, domain, width, comm.rank());

  // Tell every destination the id and image of each ghost: 3 doubles (id bit-cast, k_x, k_y).
  std::vector<long long> count(static_cast<std::size_t>(R), 0);
  std::vector<std::vector<double>> out(sends_.size());
  std::vector<Outgoing> msgs;
  for (std::size_t l = 0; l < sends_.size(); ++l) {
    const SendList& s = sends_[l];
    count[s.rank] = s.size();
    for (int e = 0; e < s.size(); ++e) {
      out[l].push_back(std::bit_cast<double>(ids[s.index[e]]));
      for (int c = 0; c < kDim; ++c) out[l].push_back(s.image[e][c]);
    }
    msgs.push_back({s.rank, out[l].data(), out[l].size() * sizeof(double)});
  }
  const std::vector<long long> incoming = comm.exchange_counts(count);
  sources_.clear();
  int total = 0;
  for (int r = 0; r < R; ++r)
    if (incoming[r]) {
      sources_.push_back({r, total, static_cast<int>(incoming[r])});
      total += static_cast<int>(incoming[r]);
    }
  std::vector<double> in(static_cast<std::size_t>(total) * (1 + kDim));
  std::vector<Incoming> recvs;
  for (const Source& s : sources_)
    recvs.push_back({s.rank, in.data() + static_cast<std::size_t>(s.first) * (1 + kDim),
                     static_cast<std::size_t>(s.count) * (1 + kDim) * sizeof(double)});
  comm.exchange(msgs, recvs);

  ghost_ids_.resize(static_cast<std::size_t>(total));
  ghost_ranks_.resize(static_cast<std::size_t>(total));
  ghost_images_.resize(static_cast<std::size_t>(total));
  ghost_shifts_.resize(kDim, total);
  for (const Source& s : sources_)
    for (int g = s.first; g < s.first + s.count; ++g) {
      const double* rec = &in[static_cast<std::size_t>(g) * (1 + kDim)];
      ghost_ids_[g] = std::bit_cast<std::int64_t>(rec[0]);
      ghost_ranks_[g] = s.rank;
      for (int c = 0; c < kDim; ++c) ghost_images_[g][c] = static_cast<int>(rec[1 + c]);
      ghost_shifts_.col(g) = image_shift(ghost_images_[g], domain);
    }
  send_buf_.assign(sends_.size(), {});
  recv_buf_.assign(sources_.size(), {});
}

long long Halo::sent_to_others() const {
  long long n = 0;
  for (const SendList& s : sends_)
    if (s.rank != me_) n += s.size();
  return n;
}

void Halo::exchange(std::span<const HaloField> fields, Communicator& comm) {
  int rows = 0;
  for (const HaloField& f : fields) rows += f.rows;
  std::vector<Outgoing> msgs;
  for (std::size_t l = 0; l < sends_.size(); ++l) {
    const SendList& s = sends_[l];
    auto& buf = send_buf_[l];
    buf.resize(static_cast<std::size_t>(s.size()) * rows);
    double* p = buf.data();
    for (const HaloField& f : fields)
      for (int e = 0; e < s.size(); ++e) {
        const double* v = f.owned + static_cast<std::ptrdiff_t>(s.index[e]) * f.rows;
        for (int c = 0; c < f.rows; ++c) *p++ = v[c];
      }
    msgs.push_back({s.rank, buf.data(), buf.size() * sizeof(double)});
  }
  std::vector<Incoming> recvs;
  for (std::size_t k = 0; k < sources_.size(); ++k) {
    recv_buf_[k].resize(static_cast<std::size_t>(sources_[k].count) * rows);
    recvs.push_back({sources_[k].rank, recv_buf_[k].data(), recv_buf_[k].size() * sizeof(double)});
  }
  comm.exchange(msgs, recvs);
  for (std::size_t k = 0; k < sources_.size(); ++k) {
    const Source& s = sources_[k];
    const double* p = recv_buf_[k].data();
    for (const HaloField& f : fields)
      for (int g = s.first; g < s.first + s.count; ++g) {
        double* v = f.ghost + static_cast<std::ptrdiff_t>(g) * f.rows;
        for (int c = 0; c < f.rows; ++c) v[c] = *p++ + (f.shifted ? ghost_shifts_(c, g) : 0.0);
      }
  }
}

void Halo::exchange_positions(const Points& x_owned, Points& x_ghost, Communicator& comm) {
  if (x_owned.cols() != owned_) throw std::invalid_argument("Halo::exchange_positions: the owned particles changed since the build");
  x_ghost.resize(kDim, ghosts());
  const HaloField f{x_owned.data(), x_ghost.data(), kDim, true};
  exchange(std::span<const HaloField>(&f, 1), comm);
}

void Halo::exchange(const Points& owned, Points& ghost, Communicator& comm) {
  if (owned.cols() != owned_) throw std::invalid_argument("Halo::exchange: the owned particles changed since the build");
  ghost.resize(kDim, ghosts());
  const HaloField f{owned.data(), ghost.data(), kDim, false};
  exchange(std::span<const HaloField>(&f, 1), comm);
}

void Halo::exchange(const Scalars& owned, Scalars& ghost, Communicator& comm) {
  if (owned.size() != owned_) throw std::invalid_argument("Halo::exchange: the owned particles changed since the build");
  ghost.resize(ghosts());
  const HaloField f{owned.data(), ghost.data(), 1, false};
  exchange(std::span<const HaloField>(&f, 1), comm);
}

}  // namespace fvpm::parallel
