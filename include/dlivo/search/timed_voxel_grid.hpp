// TimedVoxelGrid: a voxel grid of time-stamped points that grows by whole batches (scans) and
// shrinks by whole batches from either end, without ever rebuilding.
//
// Each voxel keeps its points in insertion order in one ring buffer (a power-of-two block of
// a shared arena), and its record (block, head, size) sits in the hash slot itself: a lookup
// costs one probe run and the points follow contiguously, which matters because neighbour
// search is bound by memory latency, not arithmetic. Batches arrive in time order, so the
// oldest batch's points sit at the front of every ring and the newest batch's at the back.
// A batch is inserted sorted by voxel (Morton order, radix sort) so each voxel is looked up
// once; it remembers its (voxel, count) runs, so expiring the oldest batch or retracting the
// newest touches only its own voxels. Blocks are recycled through per-size free lists, so a
// warm grid allocates nothing. A pose correction of the newest batch (move_newest_batch)
// rewrites in place the points that stay in their voxel and moves only the few that cross
// into another one.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/search/detail/morton.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo::search {

/// One stored point: position [m] and time [s] on the owner's clock (any epoch).
struct TimedPoint {
  float x = 0, y = 0, z = 0;
  float t = 0;
};

class TimedVoxelGrid {
 public:
  /// Where a voxel's points live: arena[block + ((head + i) & (capacity - 1))], i < size.
  struct VoxelRecord {
    std::uint32_t block = 0;
    std::uint32_t head = 0;
    std::uint32_t size = 0;
    std::uint32_t log2_capacity = 0;
  };

  explicit TimedVoxelGrid(float voxel_size = 0.1f) { set_voxel_size(voxel_size); }

  /// Voxel edge [m]; only while the grid is empty.
  void set_voxel_size(float size) {
    DLIVO_ENSURE(size > 0.0f, "TimedVoxelGrid: voxel size must be positive");
    DLIVO_ENSURE(num_points_ == 0, "TimedVoxelGrid: voxel size can change only while empty");
    voxel_size_ = size;
    inv_voxel_size_ = 1.0f / size;
  }
  float voxel_size() const { return voxel_size_; }
  float inv_voxel_size() const { return inv_voxel_size_; }

  std::size_t num_points() const { return num_points_; }
  std::size_t num_voxels() const { return index_.size(); }
  std::size_t num_batches() const { return batch_count_; }
  /// Points in batch i (0 = oldest).
  std::size_t batch_size(std::size_t i) const { return batch_at(i).points; }

  /// Pre-size for `points` stored points in `voxels` voxels, `batch_points` points per batch
  /// and `batches` batches.
  void reserve(std::size_t points, std::size_t voxels, std::size_t batch_points,
               std::size_t batches) {
    arena_.reserve(2 * points + 16 * voxels);
    index_.reserve(voxels);
    coarse_.reserve(voxels / 8 + 16);
    sorter_.items().reserve(batch_points);
    while (batches_.size() < batches) batches_.emplace_back();
    for (Batch& b : batches_) b.runs.reserve(batch_points);
    movers_.reserve(batch_points);
    kept_index_.reserve(batch_points);
    run_starts_.reserve(batch_points);
    original_counts_.reserve(batch_points);
    run_of_.reserve(voxels / 4);  // a batch's runs: a fraction of its points
  }

  /// Append points[0..n) as the newest batch.
  void insert_batch(const TimedPoint* points, std::size_t n) {
    if (batch_count_ == batches_.size()) grow_batch_ring();
    Batch& b = batch_at(batch_count_);
    ++batch_count_;
    b.runs.clear();
    b.points = n;
    if (n == 0) return;
    // Group by voxel: Morton codes relative to the batch's lowest key, radix sorted.
    keys_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      keys_[i] = voxel_of(points[i].x, points[i].y, points[i].z, inv_voxel_size_);
    detail::morton_sort(
        n, [&](std::size_t i) { return keys_[i]; }, sorter_, "TimedVoxelGrid batch");
    const auto& items = sorter_.items();
    for (std::size_t s = 0; s < n;) {
      // A few runs ahead (runs hold a handful of points): the index slot arrives in time.
      if (s + kPrefetchItems < n) index_.prefetch(keys_[items[s + kPrefetchItems].payload]);
      const VoxelKey key = keys_[items[s].payload];
      std::size_t e = s + 1;
      while (e < n && items[e].code == items[s].code) ++e;
      auto [slot, created] = index_.try_emplace(key, VoxelRecord{});
      if (created) *coarse_.try_emplace(coarse_of(key), 0u).first |= bit_in_block(key);
      VoxelRecord& v = *slot;
      reserve_in(v, v.size + static_cast<std::uint32_t>(e - s));
      const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
      TimedPoint* base = arena_.data() + v.block;
      for (std::size_t k = s; k < e; ++k)
        base[(v.head + v.size++) & mask] = points[items[k].payload];
      b.runs.push_back({key, static_cast<std::uint32_t>(e - s)});
      s = e;
    }
    num_points_ += n;
    newest_sorted_ = true;
  }

  /// Replace the points of the newest batch by points[0..n), the same points moved (a small
  /// rigid correction of the scan's pose): the grid then holds exactly what
  /// pop_newest_batch() and insert_batch(points, n) would leave, each voxel's points in the
  /// same order. The batch's sort is reused: a point that stays in its voxel is rewritten in
  /// place, and only the voxels that points leave or enter change their run. Falls back to
  /// the pop and insert when n differs from the batch's size or the sort no longer describes
  /// the batch (after an earlier move that crossed voxels).
  void move_newest_batch(const TimedPoint* points, std::size_t n) {
    DLIVO_ENSURE(batch_count_ > 0, "TimedVoxelGrid: no batch to move");
    Batch& b = batch_at(batch_count_ - 1);
    if (!newest_sorted_ || n != b.points || n == 0) {
      pop_newest_batch();
      insert_batch(points, n);
      return;
    }
    const auto& items = sorter_.items();
    movers_.clear();
    run_starts_.resize(b.runs.size());
    original_counts_.resize(b.runs.size());
    std::uint32_t first = 0;  // the run's first item
    for (std::size_t ri = 0; ri < b.runs.size(); ++ri) {
      if (ri + kPrefetchRuns < b.runs.size()) index_.prefetch(b.runs[ri + kPrefetchRuns].key);
      Run& r = b.runs[ri];
      run_starts_[ri] = first;
      original_counts_[ri] = r.count;
      VoxelRecord* v = index_.find(r.key);
      const std::uint32_t mask = (1u << v->log2_capacity) - 1u;
      TimedPoint* base = arena_.data() + v->block;
      const std::uint32_t start = v->head + v->size - r.count;  // the run's ring position
      std::uint32_t kept = 0;
      for (std::uint32_t k = first; k < first + r.count; ++k) {
        const std::uint32_t i = items[k].payload;
        const TimedPoint& p = points[i];
        const VoxelKey key = voxel_of(p.x, p.y, p.z, inv_voxel_size_);
        if (key == r.key) {
          base[(start + kept++) & mask] = p;
        } else {
          movers_.push_back({key, i});
        }
      }
      first += r.count;
      v->size -= r.count - kept;
      r.count = kept;
    }
    if (movers_.empty()) return;
    newest_sorted_ = false;
    place_movers(b, points);
  }

  /// Remove the oldest batch (expiry of the oldest scan).
  void pop_oldest_batch() {
    DLIVO_ENSURE(batch_count_ > 0, "TimedVoxelGrid: no batch to pop");
    if (batch_count_ == 1) newest_sorted_ = false;
    Batch& b = batch_at(0);
    for (std::size_t ri = 0; ri < b.runs.size(); ++ri) {
      if (ri + kPrefetchRuns < b.runs.size()) index_.prefetch(b.runs[ri + kPrefetchRuns].key);
      const Run& r = b.runs[ri];
      VoxelRecord* v = index_.find(r.key);
      v->head = (v->head + r.count) & ((1u << v->log2_capacity) - 1u);
      v->size -= r.count;
      if (v->size == 0) release(r.key, *v);
    }
    num_points_ -= b.points;
    b.runs.clear();
    b.points = 0;
    head_ = (head_ + 1) % batches_.size();
    --batch_count_;
  }

  /// Remove the newest batch (retract a scan, e.g. to re-insert it with a corrected pose).
  void pop_newest_batch() {
    DLIVO_ENSURE(batch_count_ > 0, "TimedVoxelGrid: no batch to pop");
    newest_sorted_ = false;
    Batch& b = batch_at(batch_count_ - 1);
    for (const Run& r : b.runs) {
      VoxelRecord* v = index_.find(r.key);
      v->size -= r.count;
      if (v->size == 0) release(r.key, *v);
    }
    num_points_ -= b.points;
    b.runs.clear();
    b.points = 0;
    --batch_count_;
  }

  /// Remove everything, keeping the memory.
  void clear() {
    while (batch_count_ > 0) pop_newest_batch();
  }

  /// Subtract dt from every stored time: lets the owner move its clock epoch forward so that
  /// float times keep their resolution over long runs.
  void shift_times(float dt) {
    index_.for_each([&](const VoxelKey&, const VoxelRecord& v) {
      TimedPoint* base = arena_.data() + v.block;
      const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
      for (std::uint32_t i = 0; i < v.size; ++i) base[(v.head + i) & mask].t -= dt;
    });
  }

  /// Which voxels of the coarse block holding voxel `key` (4 x 4 x 4 voxels) hold points, one
  /// bit each (bit_in_block); 0 for an empty block. One lookup tells a search which of 64
  /// voxels are worth looking up: in sparse space none, on a surface about a quarter.
  std::uint64_t block_mask(const VoxelKey& key) const {
    const std::uint64_t* mask = coarse_.find(coarse_of(key));
    return mask == nullptr ? 0u : *mask;
  }
  static VoxelKey coarse_of(const VoxelKey& k) { return {k.x >> 2, k.y >> 2, k.z >> 2}; }
  /// The bit of voxel `key` in its block's mask (the key's offset inside its block).
  static std::uint64_t bit_in_block(const VoxelKey& k) {
    return std::uint64_t{1} << ((k.x & 3) | (k.y & 3) << 2 | (k.z & 3) << 4);
  }

  /// Start fetching the index slot of voxel `key` (see VoxelHashMap::prefetch).
  void prefetch(const VoxelKey& key) const { index_.prefetch(key); }

  /// The record of voxel `key`, or null if it holds no point. Valid until the grid changes.
  const VoxelRecord* find(const VoxelKey& key) const { return index_.find(key); }
  /// The arena block of a record: its points are block[(head + i) & (capacity - 1)].
  const TimedPoint* block(const VoxelRecord& v) const { return arena_.data() + v.block; }

  /// Call f(const TimedPoint&) for every point of the voxel `key`, oldest first.
  template <typename F>
  void for_each_in_voxel(const VoxelKey& key, F&& f) const {
    const VoxelRecord* v = index_.find(key);
    if (v == nullptr) return;
    const TimedPoint* base = arena_.data() + v->block;
    const std::uint32_t cap = 1u << v->log2_capacity;
    const std::uint32_t first = std::min(v->size, cap - v->head);  // up to the ring's end
    for (std::uint32_t i = 0; i < first; ++i) f(base[v->head + i]);
    for (std::uint32_t i = 0; i < v->size - first; ++i) f(base[i]);
  }

  /// Call f(const TimedPoint&) for every stored point (tests, diagnostics).
  template <typename F>
  void for_each_point(F&& f) const {
    index_.for_each([&](const VoxelKey& key, const VoxelRecord&) { for_each_in_voxel(key, f); });
  }

  /// Number of points in voxel `key` (0 if absent).
  std::size_t voxel_count(const VoxelKey& key) const {
    const VoxelRecord* v = index_.find(key);
    return v == nullptr ? 0 : v->size;
  }

 private:
  struct Run {
    VoxelKey key;
    std::uint32_t count;
  };
  struct Batch {
    std::vector<Run> runs;
    std::size_t points = 0;
  };
  /// A point of the newest batch that a move took into another voxel.
  struct Mover {
    VoxelKey key;         ///< its new voxel
    std::uint32_t index;  ///< its index in the batch
  };
  static constexpr std::uint32_t kMinLog2 = 3;  ///< smallest block: 8 points, two cache lines
  /// How far ahead the index slots of a batch's voxels are prefetched, in runs and in sorted
  /// points: the slots of a batch's voxels lie all over a table larger than the caches.
  static constexpr std::size_t kPrefetchRuns = 8;
  static constexpr std::size_t kPrefetchItems = 48;

  Batch& batch_at(std::size_t i) { return batches_[(head_ + i) % batches_.size()]; }
  const Batch& batch_at(std::size_t i) const { return batches_[(head_ + i) % batches_.size()]; }

  void grow_batch_ring() {
    std::vector<Batch> grown;
    grown.reserve(batches_.size() * 2 + 4);
    for (std::size_t i = 0; i < batch_count_; ++i) grown.push_back(std::move(batch_at(i)));
    while (grown.size() < batches_.size() * 2 + 4) grown.emplace_back();
    batches_.swap(grown);
    head_ = 0;
  }

  std::uint32_t allocate(std::uint32_t log2) {
    if (free_.size() <= log2) free_.resize(log2 + 1);
    std::vector<std::uint32_t>& list = free_[log2];
    if (!list.empty()) {
      const std::uint32_t b = list.back();
      list.pop_back();
      return b;
    }
    const std::size_t b = arena_.size();
    DLIVO_ENSURE(b + (std::size_t{1} << log2) < std::numeric_limits<std::uint32_t>::max(),
                 "TimedVoxelGrid: more than 4 billion points");
    arena_.resize(b + (std::size_t{1} << log2));
    return static_cast<std::uint32_t>(b);
  }
  void deallocate(std::uint32_t block, std::uint32_t log2) { free_[log2].push_back(block); }

  /// Make v hold at least `size` points, moving it to a larger block (in order) if needed.
  void reserve_in(VoxelRecord& v, std::uint32_t size) {
    if (v.size == 0 && v.log2_capacity == 0) {  // a new voxel
      std::uint32_t log2 = kMinLog2;
      while ((1u << log2) < size) ++log2;
      v.block = allocate(log2);
      v.head = 0;
      v.log2_capacity = log2;
      return;
    }
    if (size <= (1u << v.log2_capacity)) return;
    std::uint32_t log2 = v.log2_capacity;
    while ((1u << log2) < size) ++log2;
    const std::uint32_t block = allocate(log2);  // may move the arena: index after this
    const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
    for (std::uint32_t i = 0; i < v.size; ++i)
      arena_[block + i] = arena_[v.block + ((v.head + i) & mask)];
    deallocate(v.block, v.log2_capacity);
    v.block = block;
    v.head = 0;
    v.log2_capacity = log2;
  }

  /// The second half of move_newest_batch(): each mover joins its new voxel's run at its
  /// place in batch order (a merge with the points of the batch that run already holds, or a
  /// new run), then the runs left empty are dropped and their voxels released if empty.
  void place_movers(Batch& b, const TimedPoint* points) {
    std::sort(movers_.begin(), movers_.end(), [](const Mover& x, const Mover& y) {
      if (x.key.x != y.key.x) return x.key.x < y.key.x;
      if (x.key.y != y.key.y) return x.key.y < y.key.y;
      if (x.key.z != y.key.z) return x.key.z < y.key.z;
      return x.index < y.index;
    });
    run_of_.clear();  // which run of the batch holds a voxel
    for (std::size_t r = 0; r < b.runs.size(); ++r)
      run_of_.try_emplace(b.runs[r].key, static_cast<std::uint32_t>(r));
    for (std::size_t g = 0; g < movers_.size();) {
      std::size_t e = g + 1;
      while (e < movers_.size() && movers_[e].key == movers_[g].key) ++e;
      const VoxelKey key = movers_[g].key;
      const auto m = static_cast<std::uint32_t>(e - g);
      if (const std::uint32_t* r = run_of_.find(key)) {
        merge_into_run(b.runs[*r], run_starts_[*r], original_counts_[*r], g, e, points);
      } else {
        auto [slot, created] = index_.try_emplace(key, VoxelRecord{});
        if (created) *coarse_.try_emplace(coarse_of(key), 0u).first |= bit_in_block(key);
        VoxelRecord& v = *slot;
        reserve_in(v, v.size + m);
        const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
        TimedPoint* base = arena_.data() + v.block;
        for (std::size_t k = g; k < e; ++k)
          base[(v.head + v.size++) & mask] = points[movers_[k].index];
        b.runs.push_back({key, m});
      }
      g = e;
    }
    std::size_t kept = 0;
    for (const Run& r : b.runs) {
      if (r.count > 0) {
        b.runs[kept++] = r;
        continue;
      }
      const VoxelRecord* v = index_.find(r.key);
      if (v->size == 0) release(r.key, *v);
    }
    b.runs.resize(kept);
  }

  /// Merge movers_[g, e) (one voxel, in batch order) into the run `run`, whose voxel's ring
  /// ends with the run.count points of the batch it kept, in batch order; the run's items are
  /// sorter_.items()[start, start + original) (kept ones and leavers). From the back, so
  /// that no kept point is overwritten before it is moved.
  void merge_into_run(Run& run, std::uint32_t start, std::uint32_t original, std::size_t g,
                      std::size_t e, const TimedPoint* points) {
    const auto& items = sorter_.items();
    kept_index_.clear();
    for (std::uint32_t k = start; k < start + original; ++k) {
      const std::uint32_t i = items[k].payload;
      if (voxel_of(points[i].x, points[i].y, points[i].z, inv_voxel_size_) == run.key)
        kept_index_.push_back(i);
    }
    VoxelRecord& v = *index_.find(run.key);
    const auto m = static_cast<std::uint32_t>(e - g);
    reserve_in(v, v.size + m);
    const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
    TimedPoint* base = arena_.data() + v.block;
    const std::uint32_t begin = v.head + v.size - run.count;  // ring position of the run
    std::size_t a = kept_index_.size(), c = e;  // kept points and movers still to place
    for (std::uint32_t out = run.count + m; out > 0; --out) {
      const bool mover = a == 0 || (c > g && movers_[c - 1].index > kept_index_[a - 1]);
      base[(begin + out - 1) & mask] =
          mover ? points[movers_[--c].index] : base[(begin + --a) & mask];
    }
    v.size += m;
    run.count += m;
  }

  void release(const VoxelKey& key, const VoxelRecord& v) {
    deallocate(v.block, v.log2_capacity);
    index_.erase(key);
    const VoxelKey c = coarse_of(key);
    std::uint64_t* mask = coarse_.find(c);
    *mask &= ~bit_in_block(key);
    if (*mask == 0) coarse_.erase(c);
  }

  float voxel_size_ = 0.1f;
  float inv_voxel_size_ = 10.0f;
  VoxelHashMap<VoxelRecord> index_;
  VoxelHashMap<std::uint64_t> coarse_;  ///< occupied voxels of each coarse block, a bit each
  LargeVector<TimedPoint> arena_;
  std::vector<std::vector<std::uint32_t>> free_;
  std::vector<Batch> batches_;
  std::size_t head_ = 0;
  std::size_t batch_count_ = 0;
  std::size_t num_points_ = 0;
  detail::RadixSorter sorter_;
  std::vector<VoxelKey> keys_;
  bool newest_sorted_ = false;  ///< sorter_ holds the newest batch's sort, runs in its order
  // Buffers of move_newest_batch().
  std::vector<Mover> movers_;
  VoxelHashMap<std::uint32_t> run_of_;
  std::vector<std::uint32_t> run_starts_;       ///< each run's first item in sorter_
  std::vector<std::uint32_t> original_counts_;  ///< each run's count before the move
  std::vector<std::uint32_t> kept_index_;
};

}  // namespace dlivo::search
