// The order of the events on a circle C_i by pseudo-angle key (solver/geometry.cpp): ascending
// key, equal keys by ascending event index. Both sorts below give exactly this order (a strict
// total order, so the result does not depend on where a sort starts), hence the same bits in
// everything the sweep computes from it:
//   sort_cold  from scratch: a bucket pass on packed integer keys (the key's bits, which order
//              as the doubles do for keys >= 0, with the index in the low bits), an insertion
//              pass on the packed keys, then one on the full keys where the packing dropped bits;
//   sort_warm  from any permutation of [0, n), meant to be the previous stage's order of the
//              same events (the same neighbour list): an insertion sort, O(n + inversions),
//              with almost no mispredicted branch when the particles moved by a little.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fvpm {

class EventSorter {
 public:
  // order := the indices [0, n) sorted by (key, index).
  void sort_cold(const double* key, std::size_t n, std::vector<int>& order) {
    order.resize(n);
    constexpr int kIndexBits = 12;
    if (n > (std::size_t{1} << kIndexBits)) {
      for (std::size_t e = 0; e < n; ++e) order[e] = static_cast<int>(e);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
      return;
    }
    constexpr std::uint64_t kLow = (std::uint64_t{1} << kIndexBits) - 1;
    // Bucket pass on the key (about two events per bucket), then an insertion sort that has only
    // the few inversions inside buckets left: O(n) where std::sort is O(n log n) with
    // unpredictable branches.
    int nb = 1;
    while (2 * nb < static_cast<int>(n)) nb <<= 1;
    const double scale = 0.25 * nb;
    buckets_.assign(nb + 1, 0);
    bucket_of_.resize(n);
    for (std::size_t e = 0; e < n; ++e) {
      const int b = std::min(nb - 1, static_cast<int>(key[e] * scale));
      bucket_of_[e] = static_cast<std::uint16_t>(b);
      ++buckets_[b + 1];
    }
    for (int b = 0; b < nb; ++b) buckets_[b + 1] += buckets_[b];
    packed_.resize(n);
    for (std::size_t e = 0; e < n; ++e)  // + 0.0: -0 -> +0
      packed_[buckets_[bucket_of_[e]]++] = (std::bit_cast<std::uint64_t>(key[e] + 0.0) & ~kLow) | e;
    for (std::size_t a = 1; a < n; ++a) {
      const std::uint64_t t = packed_[a];
      std::size_t b = a;
      for (; b > 0 && t < packed_[b - 1]; --b) packed_[b] = packed_[b - 1];
      packed_[b] = t;
    }
    // Now sorted by (packed key, index). The order, noting whether any neighbours differ in the
    // bits dropped by the packing; if so, a stable insertion pass on the full keys (equal full
    // keys have equal packed keys, so they stay by index).
    bool ordered = true;
    double prev = -1.0;
    for (std::size_t e = 0; e < n; ++e) {
      const int o = static_cast<int>(packed_[e] & kLow);
      order[e] = o;
      ordered &= !(key[o] < prev);
      prev = key[o];
    }
    if (ordered) return;
    for (std::size_t a = 1; a < n; ++a) {
      const int t = order[a];
      if (!(key[t] < key[order[a - 1]])) continue;
      std::size_t b = a;
      for (; b > 0 && key[t] < key[order[b - 1]]; --b) order[b] = order[b - 1];
      order[b] = t;
    }
  }

  // order[0, n) holds a permutation of [0, n): sorted in place by (key, index). Returns whether
  // anything moved.
  static bool sort_warm(const double* key, std::size_t n, int* order) {
    bool moved = false;
    for (std::size_t a = 1; a < n; ++a) {
      const int t = order[a];
      const double kt = key[t], kp = key[order[a - 1]];
      if (kt > kp || !before(kt, t, kp, order[a - 1])) continue;  // kt > kp: in order (nearly always)
      moved = true;
      std::size_t b = a;
      for (; b > 0 && before(kt, t, key[order[b - 1]], order[b - 1]); --b) order[b] = order[b - 1];
      order[b] = t;
    }
    return moved;
  }

 private:
  // Bitwise, not ||/&&: the compiler otherwise branches on a < b first, a coin toss per event
  // (the indices are not in key order), where the keys alone decide all but the rare ties.
  static bool before(double ka, int a, double kb, int b) { return (ka < kb) | ((ka == kb) & (a < b)); }
  std::vector<std::uint64_t> packed_;
  std::vector<int> buckets_;
  std::vector<std::uint16_t> bucket_of_;
};

}  // namespace fvpm
