// VisibilityFilter: new output-map points wait a few frames, and a point that later scans see
// through (their beams pass its place and return from beyond) is dropped: a mover the detector
// let through has left that place, structure has not.
//
// This is free-space evidence, which the S-T normals do not use: a missed mover is caught
// after the fact, from the empty place it leaves behind (as visibility-based map cleaning
// does). A point that no later scan sees through, because it stays occluded, out of view or
// is real structure, is kept; a mover that stands still for the whole wait is kept too.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/map/range_image.hpp>

namespace dlivo::map {

struct VisibilityFilterSettings {
  bool enabled = true;
  /// 0: every new point waits (a mover the detector missed for a whole frame leaves points
  /// far from any dynamic label). > 0: only points within one cell of this size around a
  /// cell holding one of this frame's dynamic points wait, the others enter at once [m].
  /// The pipeline's defaults use 1 m for non-repetitive (Livox) patterns.
  double near_dynamic_cell = 0.0;
  bool near_pending = false;  ///< points near undecided points wait too
  /// Frames a new point waits, tested against each later scan [frames]; at 10 Hz, 2 s (a
  /// mover seen from behind, or crossing slowly, can cover its old place for a second).
  int hold_frames = 20;
  /// Scans that must see through a point to drop it, and more of them than see it [count].
  int min_seen_through = 2;
  /// A return counts as beyond p when it is farther than p's range plus absolute + relative *
  /// range: well outside range noise, and a mover's depth (a person is ~0.3 m deep) [m], [].
  double margin_absolute = 0.3;
  double margin_relative = 0.02;
  /// Returns within absolute + relative * range of p's range count as seeing p [m], [].
  double seen_absolute = 0.05;
  double seen_relative = 0.01;
  /// The beam must pass this close to p: absolute + relative * range [m], []. A cell is wider
  /// than that; the check keeps a beam that grazes past a surface point from counting.
  double ray_absolute = 0.05;
  double ray_relative = 0.002;
  /// A point seen by this many scans and seen through by none is released before its wait
  /// ends (it is structure in view; keeps the wait cheap) [count].
  int early_accept = 5;
  /// false: only the points released early are kept; every other point goes to `dropped`
  /// when its wait ends (a filter that must confirm its points, not merely not refute them).
  bool keep_unseen = true;
  /// Points farther than this from the testing scan's origin are not tested: there a cell
  /// spans more than a mover's size [m].
  double max_range = 30.0;
  /// Cells of 0.5 x 1.5 deg: a spinning LiDAR's beam (1.4 deg apart on an OS1-32) falls in
  /// most rows, so a point seen from a new place is tested by some beam.
  RangeImageSettings image{0.5, 1.5};
};

/// Counts of one frame.
struct VisibilityFrameStats {
  std::size_t held = 0;      ///< points waiting after this frame
  std::size_t released = 0;  ///< points whose wait ended this frame and were kept
  std::size_t dropped = 0;   ///< points whose wait ended this frame, seen through (or unconfirmed)
};

template <class Item>
class VisibilityFilter {
 public:
  using Settings = VisibilityFilterSettings;

  // The image is built at the settings' resolution at once, and only once: the default one
  // is finer, and allocating it first would fault in pages that are never used.
  explicit VisibilityFilter(const Settings& s = {}) : image_(s.image) {
    check(s);
    adopt(s);
  }

  void configure(const Settings& s) {
    check(s);
    image_.configure(s.image);
    adopt(s);
  }
  const Settings& settings() const { return settings_; }

  void clear() {
    entries_.clear();
    head_ = 0;
    decided_ = 0;
    frame_ = 0;
  }

  /// A new point of the current frame, at world position p.
  void hold(const Item& item, const Eigen::Vector3f& p) {
    entries_.push_back({item, p, frame_, 0, 0, false});
  }

  /// End of the current frame, whose scan (world-frame returns seen from `origin`) tests the
  /// points held by earlier frames. Kept points whose wait is over are appended to `kept`,
  /// dropped ones to `dropped` (the caller frees their place).
  VisibilityFrameStats end_frame(const Eigen::Vector3f& origin, const Eigen::Vector3f* returns,
                                 std::size_t n, std::vector<Item>& kept,
                                 std::vector<Item>& dropped) {
    image_.build(origin, returns, n);
    VisibilityFrameStats stats;
    const int early = settings_.early_accept;
    // In batches: the cells of a batch's points are computed four at a time and their slots
    // fetched together, then the points vote in order.
    constexpr std::size_t kBatch = RangeImage::kBatch;
    std::size_t batch[kBatch];
    std::uint32_t cells[kBatch];
    float ranges[kBatch];
    for (std::size_t i = head_; i < entries_.size();) {
      std::size_t m = 0;
      for (; i < entries_.size() && m < kBatch; ++i)
        if (!entries_[i].decided && entries_[i].frame != frame_) batch[m++] = i;
      image_.cells_of([&](std::size_t j) -> const Eigen::Vector3f& { return entries_[batch[j]].p; },
                      m, cells, ranges);
      for (std::size_t j = 0; j < m; ++j) {
        Entry& e = entries_[batch[j]];
        vote(e, cells[j], ranges[j]);
        if (early > 0 && e.seen >= early && e.through == 0) release(e, true, kept, dropped, stats);
        // Without keep_unseen a point seen through can never be kept: it is decided now.
        if (!settings_.keep_unseen && e.through > 0) release(e, false, kept, dropped, stats);
      }
    }
    ++frame_;
    while (head_ < entries_.size() &&
           frame_ - entries_[head_].frame > static_cast<std::uint32_t>(settings_.hold_frames))
      release(entries_[head_++], false, kept, dropped, stats);
    compact();
    stats.held = held();
    return stats;
  }

  /// End of a run: every waiting point is decided on the evidence it has.
  VisibilityFrameStats flush(std::vector<Item>& kept, std::vector<Item>& dropped) {
    VisibilityFrameStats stats;
    while (head_ < entries_.size()) release(entries_[head_++], false, kept, dropped, stats);
    compact();
    return stats;
  }

  /// Points still waiting for a decision.
  std::size_t held() const { return entries_.size() - decided_; }
  /// Entries in the buffer, decided ones not yet compacted away included (memory checks).
  std::size_t buffered() const { return entries_.size(); }
  const RangeImage& range_image() const { return image_; }

 private:
  static void check(const Settings& s) {
    DLIVO_ENSURE(s.hold_frames >= 1 && s.min_seen_through >= 1,
                 "visibility filter: hold_frames and min_seen_through must be at least 1");
    DLIVO_ENSURE(s.keep_unseen || s.early_accept >= 1,
                 "visibility filter: keep_unseen off needs early_accept of at least 1");
    DLIVO_ENSURE(s.margin_absolute >= 0.0 && s.margin_relative >= 0.0 && s.seen_absolute >= 0.0 &&
                     s.seen_relative >= 0.0 && s.max_range > 0.0,
                 "visibility filter: margins must be non-negative, max_range positive");
  }

  void adopt(const Settings& s) {
    settings_ = s;
    clear();
  }

  struct Entry {
    Item item;
    Eigen::Vector3f p;
    std::uint32_t frame;  ///< the frame that held it
    std::uint16_t through, seen;
    bool decided;  ///< released early; waits only for its turn to leave the buffer
  };

  /// The vote of this frame's scan on e, whose cell and range cells_of() gave.
  void vote(Entry& e, std::uint32_t cell, float range) const {
    Eigen::Vector3f m = Eigen::Vector3f::Zero();
    const float nearest = image_.nearest_in(cell, &m);
    if (nearest <= 0.0f || range > static_cast<float>(settings_.max_range)) return;
    const auto beyond = static_cast<float>(settings_.margin_absolute +
                                           settings_.margin_relative * static_cast<double>(range));
    const auto near = static_cast<float>(settings_.seen_absolute +
                                         settings_.seen_relative * static_cast<double>(range));
    if (nearest > range + beyond) {
      // Distance of p from the beam's line through the origin and m.
      const Eigen::Vector3f o = image_.origin();
      const Eigen::Vector3f dir = (m - o) / nearest;
      const float off = ((e.p - o) - dir * dir.dot(e.p - o)).norm();
      const auto tol = static_cast<float>(settings_.ray_absolute +
                                          settings_.ray_relative * static_cast<double>(range));
      if (off < tol && e.through < 0xffff) ++e.through;
    } else if (nearest > range - near && nearest < range + near) {
      if (e.seen < 0xffff) ++e.seen;
    }
  }

  /// `early`: seen early_accept times and never seen through, before the wait ended.
  void release(Entry& e, bool early, std::vector<Item>& kept, std::vector<Item>& dropped,
               VisibilityFrameStats& stats) {
    if (e.decided) return;
    e.decided = true;
    ++decided_;
    const bool seen_through = e.through >= settings_.min_seen_through && e.through > e.seen;
    const bool keep = early || (settings_.keep_unseen && !seen_through);
    (keep ? kept : dropped).push_back(e.item);
    ++(keep ? stats.released : stats.dropped);
  }

  /// Removes the decided entries once they fill half the buffer, keeping the waiting ones in
  /// frame order: the buffer stays within twice the points still waiting plus one frame's new
  /// ones (structure leaves after early_accept frames, so that is far fewer than hold_frames
  /// frames of new points), and no reallocation once it has grown to that.
  void compact() {
    if (decided_ == 0 || 2 * decided_ < entries_.size()) return;
    entries_.erase(
        std::remove_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.decided; }),
        entries_.end());
    head_ = 0;
    decided_ = 0;
  }

  Settings settings_;
  RangeImage image_;
  LargeVector<Entry> entries_;  ///< tens of thousands of waiting points on a spinning LiDAR
  std::size_t head_ = 0;        ///< entries before it are decided and past their wait
  std::size_t decided_ = 0;     ///< decided entries in the buffer (all before head_, some after)
  std::uint32_t frame_ = 0;
};

}  // namespace dlivo::map
