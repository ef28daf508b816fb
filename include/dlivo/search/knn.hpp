// Exact k-nearest-neighbour search over a TimedVoxelGrid, optionally with at most a given
// number of neighbours per temporal bin ("timestamp-aware" selection), plus the brute-force
// reference that defines its result.
//
// The result is defined greedily: walk all stored points by increasing spatial distance to
// the query and accept a point unless its temporal bin already holds `max_per_bin` accepted
// points; stop at k accepted points or at `max_radius`. With max_per_bin >= k this is the
// plain k nearest neighbours. The grid search visits voxels shell by shell around the query,
// skips voxels whose box is farther than the current k-th accepted distance, and stops once
// every unvisited voxel is farther: it returns exactly the greedy set.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/prefetch.hpp>
#include <dlivo/search/detail/four_points.hpp>
#include <dlivo/search/timed_voxel_grid.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dlivo::search {

/// A neighbour: the stored point and its squared distance to the query [m^2].
struct TimedNeighbor {
  float x = 0, y = 0, z = 0;
  float t = 0;   ///< time on the grid's clock [s]
  float d2 = 0;  ///< squared spatial distance to the query [m^2]
};

struct TimedKnnParams {
  int k = 20;               ///< neighbours wanted [count]
  float max_radius = 0.5f;  ///< neighbours farther than this are never returned [m]
  float bin_width = 0.1f;   ///< temporal bin width [s]; bins are centred on the query time
  int max_per_bin = 0;      ///< cap of neighbours per temporal bin [count]; <= 0: no cap
};

/// Temporal bin of time t for a query at t_query: round((t - t_query) / width), so points
/// observed at the same phase of consecutive sweeps fall into distinct bins.
inline int temporal_bin(float t, float t_query, float inv_bin_width) {
  const float x = (t - t_query) * inv_bin_width + 0.5f;
  const auto i = static_cast<int>(x);  // floor without a libm call (|x| is small)
  return i - static_cast<int>(x < static_cast<float>(i));
}

namespace detail {

/// The greedy selection of the points seen so far: at most k of them, sorted by distance.
///
/// The greedy set equals "the k nearest of the union of every bin's `cap` nearest", which an
/// online sorted array of k entries maintains exactly: a point offered to a full bin either
/// loses to the bin's farthest entry or evicts it, and a (k+1)-th entry falls off the end.
/// Neither eviction can be undone by a later arrival: an evicted point has `cap` nearer
/// points of its bin, or k nearer points in all, forever after (an arrival that displaces
/// one of those is itself nearer). Insertion shifts at most k entries; there is no buffer to
/// reduce and nothing to sort at the end.
///
/// The sorted array holds one 64-bit key per entry: the squared distance's bits (a
/// non-negative float orders as its bit pattern does), its bin slot and the slot of its point
/// in an unordered side array. A shift then moves 8 bytes, not the point (an insertion shifts
/// four to six entries, and a query inserts some thirty points).
class GreedySelection {
 public:
  static constexpr int kBinSlots = 128;  ///< bins -64 .. 63 relative to the query time
  static constexpr int kCapacity = 64;   ///< the largest k (kMaxKnn)
  static_assert(kBinSlots <= 256 && kCapacity + 2 <= 256,
                "GreedySelection packs a bin slot and a point slot into one byte each of its "
                "sort keys: kBinSlots and kCapacity + 2 must fit in 8 bits.");

  GreedySelection() { std::fill(full_bound_, full_bound_ + kBinSlots, kInf); }

  void reset(const TimedKnnParams& params, float t_query) {
    k_ = params.k;
    cap_ = params.max_per_bin > 0 && params.max_per_bin < params.k ? params.max_per_bin : k_;
    t_query_ = t_query;
    inv_bin_width_ = 1.0f / params.bin_width;
    size_ = 0;
    unused_ = 0;
    free_ = 0;
    bound2_ = params.max_radius * params.max_radius;
  }

  /// Squared distance a new point must beat to change the selection.
  float bound2() const { return bound2_; }

  float t_query() const { return t_query_; }
  float inv_bin_width() const { return inv_bin_width_; }

  /// Offer a point at squared distance d2 < bound2().
  void offer(const TimedPoint& p, float d2) {
    offer_in_bin(p, d2, temporal_bin(p.t, t_query_, inv_bin_width_));
  }

  /// offer() with the point's temporal bin already known (computed four at a time).
  void offer_in_bin(const TimedPoint& p, float d2, int bin) {
    const int b = slot_of_bin(bin);
    // A full bin takes the point only in place of its farthest entry, if nearer than it.
    if (!(d2 < full_bound_[b])) return;
    if (count_[b] == cap_) {
      int j = size_ - 1;
      while (bin_of(key_[j]) != b) --j;
      release_point(key_[j]);
      for (int i = j; i + 1 < size_; ++i) key_[i] = key_[i + 1];
      --size_;
      --count_[b];
    }
    const std::uint32_t bits = bits_of(d2);
    int i = size_;
    for (; i > 0 && static_cast<std::uint32_t>(key_[i - 1] >> 32) > bits; --i)
      key_[i] = key_[i - 1];
    const int point = take_point();
    pts_[point] = p;
    key_[i] = std::uint64_t{bits} << 32 | static_cast<std::uint32_t>(b) << 8 |
              static_cast<std::uint32_t>(point);
    ++size_;
    if (++count_[b] == cap_) update_full_bound(b);
    if (size_ > k_) {
      --size_;
      const int dropped = bin_of(key_[size_]);
      release_point(key_[size_]);
      --count_[dropped];
      full_bound_[dropped] = kInf;
    }
    if (size_ == k_) bound2_ = d2_of(key_[k_ - 1]);
  }

  /// Write the selection to out, sorted by distance; returns its size and clears the bin
  /// counters for the next query.
  int finish(TimedNeighbor* out) {
    for (int i = 0; i < size_; ++i) {
      const TimedPoint& p = pts_[point_of(key_[i])];
      out[i] = {p.x, p.y, p.z, p.t, d2_of(key_[i])};
      const int b = bin_of(key_[i]);
      count_[b] = 0;
      full_bound_[b] = kInf;
    }
    return size_;
  }

 private:
  static int slot_of_bin(int bin) {
    const int b = bin + kBinSlots / 2;
    return b < 0 ? 0 : (b >= kBinSlots ? kBinSlots - 1 : b);
  }
  static std::uint32_t bits_of(float d2) {
    std::uint32_t bits;
    std::memcpy(&bits, &d2, sizeof bits);
    return bits;
  }
  static float d2_of(std::uint64_t key) {
    const auto bits = static_cast<std::uint32_t>(key >> 32);
    float d2;
    std::memcpy(&d2, &bits, sizeof d2);
    return d2;
  }
  static int bin_of(std::uint64_t key) { return static_cast<int>((key >> 8) & 0xffu); }
  static int point_of(std::uint64_t key) { return static_cast<int>(key & 0xffu); }

  /// A free place in the side array: one given back by an evicted entry, else a new one (at
  /// most k + 1 are ever in use at once).
  int take_point() { return free_ > 0 ? free_list_[--free_] : unused_++; }
  void release_point(std::uint64_t key) {
    free_list_[free_++] = static_cast<std::uint8_t>(point_of(key));
  }

  /// The farthest entry of full bin b: what a new point of that bin must beat (the array is
  /// sorted, so it is the bin's last entry).
  void update_full_bound(int b) {
    int i = size_ - 1;
    while (bin_of(key_[i]) != b) --i;
    full_bound_[b] = d2_of(key_[i]);
  }

  int k_ = 0;
  int cap_ = 0;
  float t_query_ = 0;
  float inv_bin_width_ = 10;
  int size_ = 0;
  int unused_ = 0;  ///< side-array places never used in this query
  int free_ = 0;    ///< places given back, in free_list_
  float bound2_ = 0;
  std::uint64_t key_[kCapacity + 1];  ///< sorted: d2 bits << 32 | bin slot << 8 | point
  TimedPoint pts_[kCapacity + 2];     ///< unordered; a key's low byte indexes it
  std::uint8_t free_list_[kCapacity + 2];
  int count_[kBinSlots] = {};  ///< entries per bin slot; zero between queries
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  float full_bound_[kBinSlots];  ///< farthest entry of each full bin, +inf for the others
};

}  // namespace detail

/// The largest k the searches accept (the selection lives on the stack).
constexpr int kMaxKnn = 64;

namespace detail {
struct ShellVoxel {
  float lb2;  ///< squared distance from the query to the voxel's box
  VoxelKey key;
};

/// Offer pts[0..n) to the selection: distances are computed four at a time (SSE2 where
/// available), and only the points that beat the bound reach the selection.
inline void offer_run(const TimedPoint* pts, std::uint32_t n, const Eigen::Vector3f& q,
                      GreedySelection& sel) {
  std::uint32_t i = 0;
#if defined(__SSE2__)
  const __m128 qv = query_lanes(q);
  const __m128 t_query = _mm_set1_ps(sel.t_query());
  const __m128 inv_bin_width = _mm_set1_ps(sel.inv_bin_width());
  for (; i + 4 <= n; i += 4) {
    const FourPoints four = four_points(pts + i, qv);
    int mask = _mm_movemask_ps(_mm_cmplt_ps(four.d2, _mm_set1_ps(sel.bound2())));
    if (mask == 0) continue;
    // The four temporal bins as temporal_bin() computes them (the same operations in the
    // same order): off the insertion's path.
    const __m128 x =
        _mm_add_ps(_mm_mul_ps(_mm_sub_ps(four.t, t_query), inv_bin_width), _mm_set1_ps(0.5f));
    const __m128i truncated = _mm_cvttps_epi32(x);
    const __m128 below = _mm_cmplt_ps(x, _mm_cvtepi32_ps(truncated));  // all ones: -1
    alignas(16) float dist[4];
    alignas(16) std::int32_t bins[4];
    _mm_store_ps(dist, four.d2);
    _mm_store_si128(reinterpret_cast<__m128i*>(bins),
                    _mm_add_epi32(truncated, _mm_castps_si128(below)));
    for (; mask != 0; mask &= mask - 1) {  // the lanes that beat the bound, in order
      const int j = lowest_set_bit(static_cast<std::uint64_t>(mask));
      if (dist[j] < sel.bound2()) sel.offer_in_bin(pts[i + j], dist[j], bins[j]);
    }
  }
#endif
  for (; i < n; ++i) {
    const float ex = pts[i].x - q.x(), ey = pts[i].y - q.y(), ez = pts[i].z - q.z();
    const float d2 = ex * ex + ey * ey + ez * ez;
    if (d2 < sel.bound2()) sel.offer(pts[i], d2);
  }
}

/// Offer every point of a voxel to the selection. The bound check stays inline; only
/// points that enter the selection pay for the (rarer) insertion.
inline void visit(const TimedVoxelGrid& grid, const TimedVoxelGrid::VoxelRecord& v,
                  const Eigen::Vector3f& q, GreedySelection& sel) {
  const TimedPoint* base = grid.block(v);
  const std::uint32_t cap = 1u << v.log2_capacity;
  const std::uint32_t first = std::min(v.size, cap - v.head);  // the ring's two runs
  const TimedPoint* runs[2] = {base + v.head, base};
  const std::uint32_t lens[2] = {first, v.size - first};
  for (int seg = 0; seg < 2; ++seg) offer_run(runs[seg], lens[seg], q, sel);
}
}  // namespace detail

/// TimedKnnSearch: exact greedy (optionally bin-capped) k nearest neighbours of q among the grid's
/// points, written to out[0..n) sorted by increasing distance; returns n (< k when fewer points lie
/// within max_radius). `out` must hold params.k entries.
///
/// Voxels are visited in growing blocks around q: first the 2 x 2 x 2 block on q's side of
/// its voxel (its lookups are independent, so their cache misses overlap), then one more
/// layer of voxels per level. A block that reaches at least d from q in every direction
/// holds every point nearer than d, so the search stops as soon as the block's reach exceeds
/// the k-th accepted distance; voxels whose box is farther than that distance are skipped.
class TimedKnnSearch {
 public:
  int operator()(const TimedVoxelGrid& grid, const Eigen::Vector3f& q, float t_query,
                 const TimedKnnParams& params, TimedNeighbor* out);

 private:
  detail::GreedySelection sel_;  // large; reused so its bin counters stay zeroed
};

inline int TimedKnnSearch::operator()(const TimedVoxelGrid& grid, const Eigen::Vector3f& q,
                                      float t_query, const TimedKnnParams& params,
                                      TimedNeighbor* out) {
  DLIVO_ENSURE(params.k >= 1 && params.k < kMaxKnn, "timed_knn: k must be in [1, 63]");
  DLIVO_ENSURE(params.bin_width > 0.0f, "timed_knn: bin width must be positive");
  detail::GreedySelection& sel = sel_;
  sel.reset(params, t_query);
  const float s = grid.voxel_size();
  const float inv = grid.inv_voxel_size();
  const VoxelKey c = voxel_of(q.x(), q.y(), q.z(), inv);
  const float qc[3] = {q.x(), q.y(), q.z()};
  const int ck[3] = {c.x, c.y, c.z};
  float lo[3];     // q's offset inside its voxel [0, s)
  int near_up[3];  // 1 if the nearer neighbour voxel along the axis is the upper one
  for (int a = 0; a < 3; ++a) {
    lo[a] = qc[a] - static_cast<float>(ck[a]) * s;
    near_up[a] = lo[a] >= 0.5f * s ? 1 : 0;
  }
  // Squared distance from q to the box of voxel offset d along one axis.
  auto gap = [&](int a, int d) {
    if (d > 0) return static_cast<float>(d) * s - lo[a];
    if (d < 0) return lo[a] - static_cast<float>(d + 1) * s;
    return 0.0f;
  };
  // Beyond the first block, look up a voxel only if its coarse block's mask says it holds
  // points (one cached lookup serves up to four consecutive voxels): empty voxels, most of
  // those a search passes, cost no probe of the index.
  VoxelKey last_coarse{std::numeric_limits<std::int32_t>::min(), 0, 0};
  std::uint64_t last_mask = 0;
  auto visit_offset = [&](int dx, int dy, int dz) {
    const VoxelKey key{c.x + dx, c.y + dy, c.z + dz};
    const VoxelKey coarse = TimedVoxelGrid::coarse_of(key);
    if (coarse != last_coarse) {
      last_coarse = coarse;
      last_mask = grid.block_mask(key);
    }
    if ((last_mask & TimedVoxelGrid::bit_in_block(key)) == 0) return;  // an empty voxel
    if (const auto* v = grid.find(key)) detail::visit(grid, *v, q, sel);
  };

  // Level 0: the 2 x 2 x 2 block, nearest box first.
  detail::ShellVoxel first[8];
  const TimedVoxelGrid::VoxelRecord* records[8];
  for (int i = 0; i < 8; ++i) {
    const int d[3] = {(i & 1) ? (near_up[0] ? 1 : -1) : 0, (i & 2) ? (near_up[1] ? 1 : -1) : 0,
                      (i & 4) ? (near_up[2] ? 1 : -1) : 0};
    const float gx = gap(0, d[0]), gy = gap(1, d[1]), gz = gap(2, d[2]);
    first[i] = {gx * gx + gy * gy + gz * gz, {c.x + d[0], c.y + d[1], c.z + d[2]}};
  }
  for (const detail::ShellVoxel& f : first) grid.prefetch(f.key);
  std::sort(first, first + 8,
            [](const detail::ShellVoxel& x, const detail::ShellVoxel& y) { return x.lb2 < y.lb2; });
  for (int i = 0; i < 8; ++i) {
    records[i] = first[i].lb2 < sel.bound2() ? grid.find(first[i].key) : nullptr;
    if (records[i] != nullptr) dlivo::prefetch(grid.block(*records[i]) + records[i]->head);
  }
  for (int i = 0; i < 8; ++i)
    if (records[i] != nullptr && first[i].lb2 < sel.bound2())
      detail::visit(grid, *records[i], q, sel);

  // Levels 1, 2, ...: block offsets [-L - (1 - near_up), L + near_up] per axis.
  const float max_r = params.max_radius;
  for (int level = 0;; ++level) {
    // Reach of the level's block: every point nearer than this has been offered.
    float reach = std::numeric_limits<float>::max();
    for (int a = 0; a < 3; ++a) {
      reach = std::min(reach, lo[a] + static_cast<float>(level + 1 - near_up[a]) * s);
      reach = std::min(reach, static_cast<float>(level + 1 + near_up[a]) * s - lo[a]);
    }
    if (reach * reach >= sel.bound2() || reach >= max_r) break;
    const int next = level + 1;
    int lo_d[3], hi_d[3], in_lo[3], in_hi[3];
    const float bound = std::sqrt(sel.bound2());
    for (int a = 0; a < 3; ++a) {
      in_lo[a] = -level - (1 - near_up[a]);  // the block already visited
      in_hi[a] = level + near_up[a];
      lo_d[a] = std::max(-next - (1 - near_up[a]),
                         -static_cast<int>(std::floor((bound - lo[a]) * inv)) - 1);
      hi_d[a] = std::min(next + near_up[a], static_cast<int>(std::floor((lo[a] + bound) * inv)));
    }
    for (int dz = lo_d[2]; dz <= hi_d[2]; ++dz) {
      const float gz = gap(2, dz);
      const bool in_z = dz >= in_lo[2] && dz <= in_hi[2];
      for (int dy = lo_d[1]; dy <= hi_d[1]; ++dy) {
        const float gy = gap(1, dy);
        const bool in_yz = in_z && dy >= in_lo[1] && dy <= in_hi[1];
        for (int dx = lo_d[0]; dx <= hi_d[0]; ++dx) {
          if (in_yz && dx >= in_lo[0] && dx <= in_hi[0]) continue;  // visited at a lower level
          const float gx = gap(0, dx);
          if (gx * gx + gy * gy + gz * gz < sel.bound2()) visit_offset(dx, dy, dz);
        }
      }
    }
  }
  return sel.finish(out);
}

/// One-off search (a TimedKnnSearch object is cheaper for many queries).
inline int timed_knn(const TimedVoxelGrid& grid, const Eigen::Vector3f& q, float t_query,
                     const TimedKnnParams& params, TimedNeighbor* out) {
  TimedKnnSearch search;
  return search(grid, q, t_query, params, out);
}

/// The reference: the same greedy selection over a plain array of points by full sort.
inline int timed_knn_brute_force(const std::vector<TimedPoint>& points, const Eigen::Vector3f& q,
                                 float t_query, const TimedKnnParams& params,
                                 std::vector<TimedNeighbor>& out) {
  std::vector<TimedNeighbor> all;
  all.reserve(points.size());
  for (const TimedPoint& p : points) {
    const float ex = p.x - q.x(), ey = p.y - q.y(), ez = p.z - q.z();
    const float d2 = ex * ex + ey * ey + ez * ez;
    if (d2 < params.max_radius * params.max_radius) all.push_back({p.x, p.y, p.z, p.t, d2});
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const TimedNeighbor& a, const TimedNeighbor& b) { return a.d2 < b.d2; });
  const bool capped = params.max_per_bin > 0 && params.max_per_bin < params.k;
  std::vector<int> bins;
  out.clear();
  for (const TimedNeighbor& n : all) {
    if (static_cast<int>(out.size()) == params.k) break;
    if (capped) {
      const int b = temporal_bin(n.t, t_query, 1.0f / params.bin_width);
      if (std::count(bins.begin(), bins.end(), b) >= params.max_per_bin) continue;
      bins.push_back(b);
    }
    out.push_back(n);
  }
  return static_cast<int>(out.size());
}

}  // namespace dlivo::search
