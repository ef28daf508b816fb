// DynamicDetector: per-scan dynamic point detection (short-term map, S-T normals with
// validity rules, time-delayed re-evaluation, spatial consistency check, mover memory and the
// growth from the points it relabels).
//
// Per scan, in the pipeline's order:
//   1. classify(scan, labels): labels every input point static, dynamic, pending or invalid.
//      The scan enters the short-term map here, at the pose it was compensated with (the
//      predicted one), because its own points must be searchable: a first sighting has no
//      past, and its neighbourhood over the current sweep is what makes it "unknown".
//   2. correct_current(delta), optional: after the LIO update, delta = T_updated *
//      T_predicted^-1. The scan is retracted from the short-term map and re-inserted with the
//      correction, and its queued points are moved, so later frames see it at the corrected
//      place. Skip it (or pass identity) when poses are known.
//   3. released(): points of earlier scans whose fate was decided during this classify()
//      (late static points go to the long-term map at their own scan's pose; rewrite labels).
// Invalid points (mask 0, not finite) are labelled kInvalid and never enter any map.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/dynamic/consistency.hpp>
#include <dlivo/dynamic/delayed_queue.hpp>
#include <dlivo/dynamic/detector_traits.hpp>
#include <dlivo/dynamic/ground_rule.hpp>
#include <dlivo/dynamic/labels.hpp>
#include <dlivo/dynamic/memory_growth.hpp>
#include <dlivo/dynamic/mover_memory.hpp>
#include <dlivo/dynamic/recent_voxels.hpp>
#include <dlivo/dynamic/settings.hpp>
#include <dlivo/dynamic/short_term_map.hpp>
#include <dlivo/dynamic/st_classifier.hpp>
#include <dlivo/dynamic/stable_readings.hpp>
#include <dlivo/search/detail/morton.hpp>
#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic {

/// Counters and stage times of the last classify() (wall clock unless the traits name a
/// Clock).
struct FrameStats {
  std::size_t points = 0, valid = 0, queries = 0;
  std::size_t reused = 0;  ///< query voxels that kept a recent stable reading
  std::size_t reasons[static_cast<int>(Reason::kCount)] = {};  ///< of the fine queries
  std::size_t dynamic = 0, pending = 0, memory_dynamic = 0;
  std::size_t memory_grown = 0;  ///< static points the memory's growth made dynamic
  std::size_t queue_entries = 0, queue_members = 0, released = 0;
  std::size_t short_skipped = 0;  ///< queued points still short, not searched again
  std::size_t ground_static = 0;  ///< queued entries made static by the ground rule
  ConsistencyStats consistency;
  double map_ms = 0;    ///< short-term map update (and correct_current)
  double queue_ms = 0;  ///< delayed re-evaluation
  double st_ms = 0;     ///< S-T normals and validation of this scan's queries
  double scc_ms = 0;    ///< consistency check, memory, labels, queueing, static voxels
  double total_ms = 0;
};

template <typename Traits = DefaultDetectorTraits>
class DynamicDetector {
  static_assert(DetectorTraitsCheck<Traits>::value, "see the messages above");

 public:
  using Settings = DetectorSettings;
  using Scalar = typename Traits::Scalar;

  explicit DynamicDetector(const Settings& settings = Traits::default_settings()) {
    configure(settings);
  }

  /// Replace the settings; clears every state (map, queue, memory).
  void configure(const Settings& s) {
    classifier_.configure(s);  // validates the S-T settings
    validate(s.ground);
    settings_ = s;
    map_.clear();
    map_.configure(s.short_term);
    queue_.configure(s.queue);
    static_voxels_.set_voxel_size(s.consistency.static_voxel_size);
    memory_.clear();
    memory_.configure(s.memory);
    DLIVO_ENSURE(s.reuse.max_age >= 0 && s.reuse.radius >= 0.0 && s.reuse.min_history >= 0.0,
                 "DynamicDetector: reuse settings must be non-negative");
    for (StableReadings& r : stable_) r.clear();
    const std::size_t n = Traits::kPointsPerScan;
    const auto scans = static_cast<std::size_t>(std::ceil(s.short_term.window * 10.0)) + 2;
    map_.reserve(n, scans);
    // The voxel indexes are sized for a quarter as many cells as points (they grow if a scan
    // fills more), not for one cell per point: a table far larger than its content misses
    // the cache at every lookup and costs its whole size to clear at every frame.
    scan_grid_.reserve(n, n / 4);
    DLIVO_ENSURE(s.coarse_levels >= 0 && s.coarse_levels <= kMaxCoarseLevels,
                 "DynamicDetector: coarse_levels must be in [0, 4]");
    for (CoarseLevel& l : coarse_) {
      l.grid.reserve(n, n / 16);
      l.state.reserve(n);
      l.refine.reserve(n);
    }
    for (auto* v : {&valid_, &evidence_static_}) v->reserve(n);
    cell_state_.reserve(n);
    cell_short_.reserve(n);
    rep_.reserve(n);
    seeds_.reserve(n);
    memory_seeds_.reserve(n);
    growth_.reserve(n);
    order_.reserve(n);
    sorter_.items().reserve(n);
    members_.reserve(n);
    released_.reserve(s.queue.max_members + n);
    // The queue holds at most its slack of entries (delayed_queue.hpp).
    queued_.reserve(2 * s.queue.max_entries + 1);
    decisions_.reserve(2 * s.queue.max_entries + 1);
    scc_.reserve(n);
    static_voxels_.reserve(n);
    for (int l = 0; l <= kMaxCoarseLevels; ++l) stable_[l].reserve(n >> (2 * l + 2));
    has_current_ = false;
    frames_ = 0;
  }
  const Settings& settings() const { return settings_; }

  /// Label every point of `scan`; see the file comment for the protocol.
  void classify(const ScanView& scan, std::vector<Label>& labels) {
    const auto t_start = Clock::now();
    DLIVO_ENSURE(scan.size == 0 || (scan.points != nullptr && scan.times != nullptr),
                 "DynamicDetector::classify: points and times are required");
    stats_ = {};
    stats_.points = scan.size;
    released_.clear();
    labels.assign(scan.size, Label::kInvalid);
    mark_valid(scan);
    if (!settings_.enabled) {
      for (std::size_t i = 0; i < scan.size; ++i)
        if (valid_[i]) labels[i] = Label::kStatic;
      return;
    }
    update_map(scan);
    const auto t_map = Clock::now();
    if (settings_.time_delayed) reevaluate_queue();
    const auto t_queue = Clock::now();
    read_normals(scan);
    const auto t_st = Clock::now();
    label_points(scan, labels);
    if (settings_.time_delayed) queue_pending(scan, labels);
    update_static_voxels(scan);
    const auto t_end = Clock::now();

    for (const Label l : labels) {
      stats_.dynamic += l == Label::kDynamic;
      stats_.pending += l == Label::kPending;
    }
    stats_.queue_entries = queue_.size();
    stats_.queue_members = queue_.num_members();
    stats_.released = released_.size();
    stats_.map_ms = ms(t_start, t_map);
    stats_.queue_ms = ms(t_map, t_queue);
    stats_.st_ms = ms(t_queue, t_st);
    stats_.scc_ms = ms(t_st, t_end);
    stats_.total_ms = ms(t_start, t_end);
  }

  /// Rigid correction of the scan of the last classify(): delta = T_updated * T_predicted^-1.
  void correct_current(const Eigen::Isometry3d& delta) {
    DLIVO_ENSURE(has_current_, "DynamicDetector::correct_current: no scan classified yet");
    if (!settings_.enabled || delta.isApprox(Eigen::Isometry3d::Identity(), 1e-12)) return;
    const auto t0 = Clock::now();
    map_.correct_newest(delta);
    queue_.correct_scan(current_id_, delta);
    stats_.map_ms += ms(t0, Clock::now());
  }

  /// Points of earlier scans decided during the last classify() (or flush()).
  const std::vector<ReleasedPoint>& released() const { return released_; }

  /// End of a run: discard everything still pending; released() then lists those points.
  void flush() {
    released_.clear();
    queue_.flush(released_);
  }

  /// Evaluate one query point against the current short-term map.
  PointEvaluation evaluate(const Eigen::Vector3f& q, float t_query, const Eigen::Vector3f& origin) {
    return classifier_.evaluate(map_, q, t_query, origin, sensor_static_);
  }

  const FrameStats& stats() const { return stats_; }
  const ShortTermMap& short_term_map() const { return map_; }
  const DelayedQueue& queue() const { return queue_; }
  const MoverMemory& memory() const { return memory_; }
  const SpatialConsistencyCheck& consistency() const { return scc_; }
  const RecentVoxels& static_voxels() const { return static_voxels_; }
  bool sensor_static() const { return sensor_static_; }

 private:
  /// A coarse level of the coarse-to-fine reading: its grid, the state of each voxel, and
  /// whether the next finer level reads inside it.
  struct CoarseLevel {
    search::PointGrid grid;
    std::vector<PointState> state;
    std::vector<std::uint8_t> refine;
  };
  static constexpr int kMaxCoarseLevels = 4;

  using Clock = typename detail::stage_clock<Traits>::type;
  static double ms(typename Clock::time_point a, typename Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  }

  void mark_valid(const ScanView& scan) {
    valid_.assign(scan.size, 0);
    for (std::size_t i = 0; i < scan.size; ++i) {
      const Eigen::Vector3f& p = scan.points[i];
      // The comparisons are false for NaN; the bound keeps voxel keys far from overflow.
      const bool ok = (scan.valid == nullptr || scan.valid[i] != 0) &&
                      std::isfinite(scan.times[i]) && std::abs(p.x()) < kMaxCoordinate &&
                      std::abs(p.y()) < kMaxCoordinate && std::abs(p.z()) < kMaxCoordinate;
      valid_[i] = ok ? 1 : 0;
      stats_.valid += ok;
    }
  }

  // 1. The scan enters the short-term map; the frame's clocks and structure tests are set.
  void update_map(const ScanView& scan) {
    map_.insert_scan(scan.points, scan.times, valid_.data(), scan.size, scan.origin, scan.end_time);
    if (map_.last_shift() != 0.0) {
      static_voxels_.shift_times(static_cast<float>(map_.last_shift()));
      memory_.shift_times(static_cast<float>(map_.last_shift()));
    }
    current_id_ = scan.scan_id;
    has_current_ = true;
    sensor_static_ = map_.sensor_static(settings_.sensor_static_tolerance);
    t_now_ = map_.local_time(scan.end_time);
    static_voxels_.begin_frame(frames_);
    memory_.begin_frame(frames_);
    // Until the map holds occupancy_age of history, judge occupancy over half of what it has.
    occupied_for_ = std::min(static_cast<float>(settings_.consistency.occupancy_age),
                             0.5f * static_cast<float>(map_.history()));
  }

  /// Whether p lies on static structure at time t: the place was already occupied
  /// occupied_for_ before (a label-free test, so a leaked label can never feed back).
  bool on_structure(const Eigen::Vector3f& p, float t) const {
    return occupied_for_ > 0.0f &&
           map_.occupied_before(p, static_cast<float>(settings_.consistency.occupancy_radius),
                                t - occupied_for_);
  }

  // 2. Delayed points are read again against the map that now holds this scan. They are
  // read in Morton order of their places, as the scan's queries are (see spatial_order()),
  // and the decisions then applied in queue order, so the order of the releases, and
  // everything downstream of it, stays that of the queue.
  void reevaluate_queue() {
    queued_.clear();
    queue_.for_each([&](const PendingEntry& e, const PendingMember*) { queued_.push_back(&e); });
    const float inv = map_.grid().inv_voxel_size();
    search::detail::morton_sort(
        queued_.size(),
        [&](std::size_t i) {
          const Eigen::Vector3f& q = queued_[i]->q;
          return search::voxel_of(q.x(), q.y(), q.z(), inv);
        },
        sorter_, "DynamicDetector queue");
    decisions_.resize(queued_.size());
    for (const auto& item : sorter_.items())
      decisions_[item.payload] = decide(*queued_[item.payload]);
    std::size_t next = 0;
    queue_.process(
        [&](PendingEntry& e) {
          const QueuedDecision& d = decisions_[next++];
          if (d.short_found >= 0) {  // a new short reading; a skipped search keeps the old
            e.short_found = d.short_found;
            e.short_since = map_.newest_end_time();
          }
          return d.decision;
        },
        released_);
  }

  /// The neighbours a reading found if it came back short of K from a search, -1 otherwise:
  /// the next frame may then skip the search of its point (stays_short).
  static int short_count(const PointEvaluation& ev) {
    return ev.searched && ev.reason == Reason::kTooFewNeighbours ? ev.neighbours : -1;
  }

  /// A re-evaluation's decision, and its short_count.
  struct QueuedDecision {
    Decision decision = Decision::kRetry;
    int short_found = -1;
  };

  /// The fate of a queued entry at this frame.
  QueuedDecision decide(const PendingEntry& e) {
    const auto bin = static_cast<float>(settings_.neighbourhood.bin_width);
    const float t = map_.local_time(e.t);
    const bool structure = on_structure(e.q, t);
    // Where a mover was confirmed since this point was taken, off structure, the point
    // belongs to it whatever its late normal says: once the mover has left, its old surface
    // has no temporal neighbours left to read.
    if (!structure && memory_.confirmed_since(e.q, t - bin)) return {Decision::kDynamic};
    const bool last_try = queue_.last_try(e);
    // Too few neighbours last time, and too few points since to make up for it: the search
    // would come back short again (most queued points on sparse returns wait their whole
    // queue time so, and a count of the newest points costs a fraction of a search).
    if (settings_.skip_short_retries && e.short_found >= 0 &&
        classifier_.stays_short(map_, e.q, e.origin, e.short_found, e.short_since, last_try)) {
      ++stats_.short_skipped;
      return undecided(e, last_try, true);
    }
    const PointEvaluation ev =
        classifier_.evaluate(map_, e.q, t, e.origin, sensor_static_, last_try);
    if (ev.state == PointState::kUnknown) {
      const int found = short_count(ev);
      return undecided(e, last_try, found >= 0, found);
    }
    if (ev.state == PointState::kStable || structure) return {Decision::kStatic};
    return {Decision::kDynamic};
  }

  /// An entry still undecided at this retry (`short_now`: short of K neighbours): static on the
  /// ground (ground_rule.hpp) when the rule judges it now, else it retries (after its last
  /// retry the queue discards it). Before the last retry the rule judges only points short of
  /// neighbours, the sparse ground it is for: a dense neighbourhood that reads unknown (too
  /// few bins, one bin too full) may still turn out a mover's, and costs a column search each
  /// frame if judged.
  QueuedDecision undecided(const PendingEntry& e, bool last_try, bool short_now,
                           int short_found = -1) {
    const double after = settings_.ground.every_retry_after;
    const bool judged_now = last_try || (short_now && after >= 0.0 && map_.history() >= after);
    if (!judged_now || !on_ground(map_, e.q, e.origin, settings_.ground))
      return {Decision::kRetry, short_found};
    ++stats_.ground_static;
    return {Decision::kStatic};
  }

  // 3. S-T normals: one query per query voxel (coarse-to-fine), states per query cell.
  void read_normals(const ScanView& scan) {
    const std::size_t n = scan.size;
    const Eigen::Vector3f origin = scan.origin.cast<float>();
    downsample_ = settings_.query_voxel > 0.0;
    const float cell = static_cast<float>(downsample_ ? settings_.query_voxel
                                                      : settings_.consistency.upsample_radius);
    scan_grid_.build(scan.points, n, cell, valid_.data());
    rep_.clear();
    const int levels = downsample_ ? settings_.coarse_levels : 0;
    if (downsample_) {
      // With coarse levels, a query cell whose coarse voxel is not refined inherits its state
      // and needs no query point: only the cells read get one (unstable and unknown cells,
      // the only ones seeds and the queue take, are always read).
      rep_.assign(scan_grid_.num_cells(), kNoPoint);
      if (levels == 0)
        for (std::size_t c = 0; c < rep_.size(); ++c) rep_[c] = representative(scan, scan_grid_, c);
    } else {
      for (std::size_t i = 0; i < n; ++i)
        if (valid_[i]) rep_.push_back(static_cast<std::uint32_t>(i));
    }
    cell_state_.resize(rep_.size());
    cell_short_.assign(rep_.size(), -1);
    seeds_.clear();
    for (int l = 1; l <= levels; ++l)  // each level's voxels are its finer level's, halved
      coarse_[l - 1].grid.build_parent(l == 1 ? scan_grid_ : coarse_[l - 2].grid);
    for (int l = levels; l >= 1; --l) read_level(scan, l, levels, origin);
    if (downsample_) {
      spatial_order(scan_grid_);
    } else {
      order_.resize(rep_.size());
      for (std::size_t c = 0; c < rep_.size(); ++c) order_[c] = static_cast<std::uint32_t>(c);
    }
    for (const std::uint32_t c : order_) {
      if (levels > 0) {
        const std::uint32_t member = *scan_grid_.cell_begin(c);  // any: they share the voxel
        if (!refined(coarse_[0], member)) {
          cell_state_[c] = inherited(coarse_[0], member);  // stable, read at a coarser resolution
          continue;
        }
        rep_[c] = representative(scan, scan_grid_, c);
      }
      const std::uint32_t r = rep_[c];
      if (downsample_ && reusable(0, scan_grid_.cell_key(c), scan, r, origin)) {
        cell_state_[c] = PointState::kStable;
        continue;
      }
      const PointEvaluation ev = classifier_.evaluate(
          map_, scan.points[r], map_.local_time(scan.times[r]), origin, sensor_static_);
      ++stats_.queries;
      if (downsample_) record(0, scan_grid_.cell_key(c), ev.state);
      cell_state_[c] = ev.state;
      cell_short_[c] = short_count(ev);
      ++stats_.reasons[static_cast<int>(ev.reason)];
    }
    for (std::size_t c = 0; c < rep_.size(); ++c)
      if (cell_state_[c] == PointState::kUnstable) seeds_.push_back(rep_[c]);
  }

  /// order_ = the cells of `grid` in Morton order of their keys: consecutive queries then
  /// search neighbouring voxels of the short-term map, whose index slots and points are
  /// still in cache (the search is bound by memory latency, not arithmetic).
  void spatial_order(const search::PointGrid& grid) {
    const std::size_t cells = grid.num_cells();
    search::detail::morton_sort(
        cells, [&](std::size_t c) { return grid.cell_key(c); }, sorter_, "DynamicDetector scan");
    order_.resize(cells);
    for (std::size_t c = 0; c < cells; ++c) order_[c] = sorter_.items()[c].payload;
  }

  /// One coarse level l (voxels of 2^l query voxels): read the voxels whose parent at level
  /// l + 1 is refined (all at the top level), inherit the parent's state elsewhere, then mark
  /// for refinement every voxel of this level next to one that does not read stable.
  void read_level(const ScanView& scan, int l, int top, const Eigen::Vector3f& origin) {
    CoarseLevel& lv = coarse_[static_cast<std::size_t>(l - 1)];
    const std::size_t cells = lv.grid.num_cells();
    lv.state.resize(cells);
    lv.refine.assign(cells, 0);
    const CoarseLevel* parent = l < top ? &coarse_[static_cast<std::size_t>(l)] : nullptr;
    spatial_order(lv.grid);
    for (const std::uint32_t c : order_) {
      const std::uint32_t r = representative(scan, lv.grid, c);
      if (parent != nullptr && !refined(*parent, r)) {
        lv.state[c] = inherited(*parent, r);
        continue;
      }
      if (reusable(l, lv.grid.cell_key(c), scan, r, origin)) {
        lv.state[c] = PointState::kStable;
        continue;
      }
      lv.state[c] = classifier_
                        .evaluate(map_, scan.points[r], map_.local_time(scan.times[r]), origin,
                                  sensor_static_)
                        .state;
      ++stats_.queries;
      record(l, lv.grid.cell_key(c), lv.state[c]);
    }
    for (std::size_t c = 0; c < cells; ++c) {
      if (lv.state[c] == PointState::kStable) continue;
      const VoxelKey k = lv.grid.cell_key(c);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::int32_t nb = lv.grid.find_cell({k.x + dx, k.y + dy, k.z + dz});
            if (nb >= 0) lv.refine[static_cast<std::size_t>(nb)] = 1;
          }
    }
  }

  /// Whether query voxel `key` of level l (0: query_voxel) may keep its recent stable reading
  /// for query point r: it read stable at a full evaluation within reuse.max_age frames, and
  /// r's place was already occupied reuse.min_history ago (a mover entering the voxel is not).
  bool reusable(int l, const VoxelKey& key, const ScanView& scan, std::uint32_t r,
                const Eigen::Vector3f& origin) {
    const StableReuseSettings& s = settings_.reuse;
    if (s.max_age <= 0 || !stable_[l].fresh(key, frames_, s.max_age)) return false;
    const Eigen::Vector3f& p = scan.points[r];
    const auto radius = static_cast<float>(
        std::max(s.radius, s.radius_per_metre * static_cast<double>((p - origin).norm())));
    const float before = map_.local_time(scan.times[r]) - static_cast<float>(s.min_history);
    if (!map_.occupied_before(p, radius, before)) return false;
    ++stats_.reused;
    return true;
  }
  void record(int l, const VoxelKey& key, PointState state) {
    if (settings_.reuse.max_age > 0) stable_[l].record(key, frames_, state == PointState::kStable);
  }

  /// Whether the level voxel holding point i is refined, and the state it passes down if not.
  static bool refined(const CoarseLevel& lv, std::uint32_t i) {
    return lv.refine[static_cast<std::size_t>(lv.grid.cell_of(i))] != 0;
  }
  static PointState inherited(const CoarseLevel& lv, std::uint32_t i) {
    return lv.state[static_cast<std::size_t>(lv.grid.cell_of(i))];
  }

  /// The member of a grid cell nearest the cell's centroid.
  static std::uint32_t representative(const ScanView& scan, const search::PointGrid& grid,
                                      std::size_t c) {
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m)
      mean += scan.points[*m];
    mean /= static_cast<float>(grid.cell_size_of(c));
    std::uint32_t best = *grid.cell_begin(c);
    float best_d2 = (scan.points[best] - mean).squaredNorm();
    for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m) {
      const float d2 = (scan.points[*m] - mean).squaredNorm();
      if (d2 < best_d2) best = *m, best_d2 = d2;
    }
    return best;
  }

  /// The query cell of valid point i.
  std::size_t query_of(std::size_t i) const {
    if (downsample_) return static_cast<std::size_t>(scan_grid_.cell_of(i));
    // Without downsampling rep_ lists the valid points in order.
    return static_cast<std::size_t>(
        std::lower_bound(rep_.begin(), rep_.end(), static_cast<std::uint32_t>(i)) - rep_.begin());
  }

  // 4. Labels: the cell states, then the consistency check, then the mover memory.
  void label_points(const ScanView& scan, std::vector<Label>& labels) {
    const std::size_t n = scan.size;
    const bool td = settings_.time_delayed;
    for (std::size_t i = 0; i < n; ++i) {
      if (!valid_[i]) continue;
      const PointState st = cell_state_[query_of(i)];
      labels[i] = st == PointState::kUnknown && td ? Label::kPending : Label::kStatic;
    }
    const float t_now = t_now_;
    stats_.consistency = scc_.run(
        scan.points, n, scan_grid_, seeds_.data(), seeds_.size(),
        [&](const Eigen::Vector3f& p) { return on_structure(p, t_now); }, settings_.consistency);
    // The memory records movers only once the occupancy test has the history it needs to keep
    // walls and floors out of it. A memory voxel that held points before the mover came, or
    // was labelled static in many of the last frames (structure hidden for a while behind the
    // mover), shares the mover's place with structure and is never relabelled.
    const bool remember = map_.history() >= settings_.consistency.occupancy_age;
    const int static_frames = settings_.consistency.static_min_frames;
    const float before = t_now - 2.0f * static_cast<float>(settings_.neighbourhood.bin_width);
    auto was_occupied = [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
      return map_.occupied_before(lo, hi, before) ||
             static_voxels_.persistent(0.5f * (lo + hi), static_frames);
    };
    for (std::uint32_t i : scc_.dynamic_points()) {
      labels[i] = Label::kDynamic;
      if (remember) memory_.remember(scan.points[i], t_now, was_occupied);
    }
    memory_.end_frame(t_now, static_cast<float>((settings_.queue.max_retries + 2) *
                                                settings_.neighbourhood.bin_width));
    // The evidence (labels before the memory) feeds the static voxel map, so structure keeps
    // its persistence even while the memory relabels points next to it.
    evidence_static_.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) evidence_static_[i] = labels[i] == Label::kStatic;
    if (!settings_.memory.enabled || memory_.empty()) return;
    const auto margin = static_cast<float>(settings_.neighbourhood.bin_width);
    // The answers depend on p's memory voxel and static voxel only: points are visited cell
    // by cell, so a run of points in the same voxels costs no further hash lookups.
    VoxelKey memory_key{search::detail::kEmptyVoxelCoordinate, 0, 0};
    VoxelKey static_key = memory_key;
    bool holds_long = false, holds_short = false, structure_first = false;
    for_each_valid_by_cell(scan.size, [&](std::uint32_t i) {
      if (labels[i] == Label::kDynamic) return;
      const Eigen::Vector3f& p = scan.points[i];
      const VoxelKey mk = memory_.key_of(p);
      if (mk != memory_key) {
        memory_key = mk;
        holds_long = memory_.holds_for(p, t_now, settings_.memory.duration);
        holds_short =
            holds_long && memory_.holds_for(p, t_now, settings_.memory.moving_sensor_duration);
        static_key.x = search::detail::kEmptyVoxelCoordinate;  // arrival() changed with it
      }
      const bool short_trail = !sensor_static_ && labels[i] == Label::kStatic;
      if (!(short_trail ? holds_short : holds_long)) return;
      const VoxelKey sk = static_voxels_.key_of(p);
      if (sk != static_key) {
        static_key = sk;
        // Structure static since before the mover arrived stays static; a mover that stopped
        // reads "static" only since after its arrival, and stays dynamic.
        structure_first = static_voxels_.persistent(p, static_frames) &&
                          static_voxels_.streak_start(p) < memory_.arrival(p) - margin;
      }
      if (structure_first) return;
      labels[i] = Label::kDynamic;
      ++stats_.memory_dynamic;
      memory_seeds_.push_back(i);
    });
    stats_.memory_grown = growth_.run(
        scan.points, scan_grid_, labels, memory_seeds_,
        static_cast<float>(settings_.consistency.grow_radius), settings_.memory.grow_steps,
        [&](const Eigen::Vector3f& p) { return on_structure(p, t_now); });
    memory_seeds_.clear();
  }

  /// Call f(i) for every valid point, the points of one query cell together (in index order
  /// within a cell), so per-voxel lookups of consecutive points hit the same voxel.
  template <typename F>
  void for_each_valid_by_cell(std::size_t n, F&& f) const {
    if (!downsample_) {
      for (std::size_t i = 0; i < n; ++i)
        if (valid_[i]) f(static_cast<std::uint32_t>(i));
      return;
    }
    for (std::size_t c = 0; c < scan_grid_.num_cells(); ++c)
      for (const std::uint32_t* m = scan_grid_.cell_begin(c); m != scan_grid_.cell_end(c); ++m)
        f(*m);
  }

  // 5. Pending points are queued, one entry per query cell with its pending members.
  void queue_pending(const ScanView& scan, const std::vector<Label>& labels) {
    const Eigen::Vector3f origin = scan.origin.cast<float>();
    for (std::size_t c = 0; c < rep_.size(); ++c) {
      if (cell_state_[c] != PointState::kUnknown) continue;
      members_.clear();
      auto add = [&](std::uint32_t i) {
        if (labels[i] == Label::kPending) members_.push_back({i, scan.points[i], scan.times[i]});
      };
      if (downsample_) {
        for (const std::uint32_t* m = scan_grid_.cell_begin(c); m != scan_grid_.cell_end(c); ++m)
          add(*m);
      } else {
        add(rep_[c]);
      }
      if (members_.empty()) continue;
      PendingEntry e;
      e.scan_id = scan.scan_id;
      e.q = scan.points[rep_[c]];
      e.t = scan.times[rep_[c]];
      e.origin = origin;
      e.short_found = cell_short_[c];  // unless a correction moves the entry before its retry
      e.short_since = map_.newest_end_time();
      queue_.push(e, members_.data(), members_.size(), released_);
    }
  }

  // 6. The short-term static voxel map: this scan's static evidence and late static releases.
  void update_static_voxels(const ScanView& scan) {
    // Every mark of this scan carries t_now_, so once a voxel is marked, more marks of it in
    // the same frame change nothing. With the static voxels equal to the query cells, the
    // first static point of each cell marks its voxel for all of them.
    const bool same_cells =
        downsample_ && scan_grid_.inv_cell_size() == static_voxels_.inv_voxel_size();
    if (same_cells) {
      for (std::size_t c = 0; c < scan_grid_.num_cells(); ++c)
        for (const std::uint32_t* m = scan_grid_.cell_begin(c); m != scan_grid_.cell_end(c); ++m)
          if (evidence_static_[*m]) {
            static_voxels_.mark(scan.points[*m], t_now_);
            break;
          }
    } else {
      for (std::size_t i = 0; i < scan.size; ++i)
        if (evidence_static_[i]) static_voxels_.mark(scan.points[i], t_now_);
    }
    for (const ReleasedPoint& r : released_)
      if (r.fate == Fate::kStatic) static_voxels_.mark(r.p, map_.local_time(r.t));
    if (++frames_ % 10 == 0) {
      static_voxels_.prune(t_now_ - 4.0f);  // unmarked for 32+ frames
      for (StableReadings& r : stable_) r.prune(frames_, settings_.reuse.max_age);
    }
  }

  static constexpr float kMaxCoordinate = 4.0e4f;         ///< [m]
  static constexpr std::uint32_t kNoPoint = 0xffffffffu;  ///< rep_ of a cell not read

  Settings settings_;
  StClassifier<Scalar> classifier_;
  ShortTermMap map_;
  DelayedQueue queue_;
  SpatialConsistencyCheck scc_;
  RecentVoxels static_voxels_;  ///< voxels labelled static, per frame
  MoverMemory memory_;
  StableReadings stable_[kMaxCoarseLevels + 1];  ///< recent stable readings, per level
  search::PointGrid scan_grid_;
  CoarseLevel coarse_[kMaxCoarseLevels];
  std::vector<std::uint8_t> valid_, evidence_static_;
  std::vector<PointState> cell_state_;
  std::vector<int> cell_short_;  ///< short_count of each cell's reading (-1: none)
  std::vector<std::uint32_t> rep_, seeds_, order_;
  std::vector<std::uint32_t> memory_seeds_;  ///< points the memory relabelled this frame
  MemoryGrowth growth_;
  search::detail::RadixSorter sorter_;
  std::vector<PendingMember> members_;
  std::vector<ReleasedPoint> released_;
  std::vector<const PendingEntry*> queued_;  ///< the queue's entries, for the Morton order
  std::vector<QueuedDecision> decisions_;
  FrameStats stats_;
  std::uint64_t current_id_ = 0;
  bool has_current_ = false;
  bool sensor_static_ = false;
  bool downsample_ = true;
  float t_now_ = 0.0f;
  float occupied_for_ = 0.0f;
  unsigned frames_ = 0;
};

}  // namespace dlivo::dynamic
