// Stream<PipelineT>: the streaming front of a pipeline for embedded use. IMU samples, scans and
// images are pushed as they arrive, in any order within a small window; the stream sorts them,
// feeds the pipeline in time order and hands each frame result to a callback. Data that
// arrives after its time was already processed is dropped and counted, never fed out of order.
// No threads, no file I/O; the buffers keep their capacity, so a warm stream does not allocate.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/pipeline/feed_order.hpp>
#include <dlivo/pipeline/frame_result.hpp>

namespace dlivo::pipeline {

struct StreamSettings {
  /// A scan is processed once the IMU covers its end, or once data this much newer than its
  /// end has arrived (a stalled IMU must not stall the map) [ns].
  TimeNs reorder_window_ns = 50'000'000;
  /// The IMU counts as covering a time once a sample this much newer has arrived, so the
  /// samples around a scan end that a jittery bus swaps are all in before the scan runs [ns].
  TimeNs imu_margin_ns = 10'000'000;
  /// Scans waiting for their IMU beyond this count are processed anyway, oldest first.
  std::size_t max_pending_scans = 3;
};

/// What the stream saw: the counts a host logs or shows as health.
struct StreamStats {
  std::uint64_t imu_in = 0, scans_in = 0, images_in = 0;
  std::uint64_t reordered = 0;  ///< arrived before an item stamped earlier (sorted back)
  std::uint64_t late_imu = 0, late_scans = 0, late_images = 0;  ///< too late: dropped
  std::uint64_t frames_out = 0;
};

/// Kinds of late data passed to the late-data callback.
enum class StreamItem { kImu, kScan, kImage };

template <typename PipelineT>
class Stream {
 public:
  explicit Stream(PipelineT& pipeline, const StreamSettings& settings = {})
      : pipeline_(pipeline), s_(settings) {
    DLIVO_ENSURE(s_.reorder_window_ns >= 0, "Stream: reorder_window_ns must not be negative");
    DLIVO_ENSURE(s_.imu_margin_ns >= 0, "Stream: imu_margin_ns must not be negative");
    DLIVO_ENSURE(s_.max_pending_scans >= 1, "Stream: max_pending_scans must be at least 1");
  }

  // Every push takes `on_frame(const FrameResult&)`, called once per processed scan in time
  // order, and `on_late(StreamItem, TimeNs stamp)`, called once per dropped item.

  const StreamStats& stats() const { return stats_; }
  /// Everything up to this time has been fed to the pipeline.
  TimeNs released_until() const { return released_ns_; }

  template <typename OnFrame, typename OnLate>
  void push_imu(const ImuSample& sample, OnFrame&& on_frame, OnLate&& on_late) {
    ++stats_.imu_in;
    if (sample.stamp_ns <= released_ns_) {
      ++stats_.late_imu;
      on_late(StreamItem::kImu, sample.stamp_ns);
      return;
    }
    if (!imu_.empty() && sample.stamp_ns < imu_.back().stamp_ns) ++stats_.reordered;
    insert_sorted(imu_, sample, [](const ImuSample& s) { return s.stamp_ns; });
    note_newest(sample.stamp_ns);
    drain(on_frame, false);
  }

  /// The scan's points are swapped with a recycled buffer: the caller's scan comes back with
  /// stale contents and reusable capacity, so a driver loop that refills it never allocates.
  template <typename OnFrame, typename OnLate>
  void push_scan(LidarScan& scan, OnFrame&& on_frame, OnLate&& on_late) {
    ++stats_.scans_in;
    DLIVO_ENSURE(scan.end_ns >= scan.start_ns, "Stream: a scan ends before it starts");
    if (scan.end_ns <= released_ns_) {
      ++stats_.late_scans;
      on_late(StreamItem::kScan, scan.end_ns);
      return;
    }
    LidarScan& slot = take_slot(scans_);
    slot.start_ns = scan.start_ns;
    slot.end_ns = scan.end_ns;
    slot.points.swap(scan.points);
    sort_last(scans_, [](const LidarScan& s) { return s.end_ns; });
    note_newest(scan.end_ns);
    drain(on_frame, false);
  }

  /// Like push_scan, the image's pixels are swapped with a recycled buffer.
  template <typename OnFrame, typename OnLate>
  void push_image(Image& image, OnFrame&& on_frame, OnLate&& on_late) {
    ++stats_.images_in;
    if (image.stamp_ns <= released_ns_) {
      ++stats_.late_images;
      on_late(StreamItem::kImage, image.stamp_ns);
      return;
    }
    Image& slot = take_slot(images_);
    slot.stamp_ns = image.stamp_ns;
    slot.width = image.width;
    slot.height = image.height;
    slot.channels = image.channels;
    slot.data.swap(image.data);
    sort_last(images_, [](const Image& i) { return i.stamp_ns; });
    note_newest(image.stamp_ns);
    newest_image_ns_ = std::max(newest_image_ns_, image.stamp_ns);
    drain(on_frame, false);
  }

  /// End of the stream: every buffered scan is processed.
  template <typename OnFrame>
  void flush(OnFrame&& on_frame) {
    drain(on_frame, true);
  }

 private:
  // Buffers hold `live` items at the front; slots past it keep their capacity for reuse.
  template <typename T>
  struct Buffer {
    std::vector<T> items;
    std::size_t live = 0;
  };

  template <typename T, typename Stamp>
  static void insert_sorted(std::vector<T>& v, const T& item, Stamp stamp) {
    auto at = std::upper_bound(v.begin(), v.end(), stamp(item),
                               [&](TimeNs t, const T& x) { return t < stamp(x); });
    v.insert(at, item);
  }

  template <typename T>
  static T& take_slot(Buffer<T>& b) {
    if (b.live == b.items.size()) b.items.emplace_back();
    return b.items[b.live++];
  }

  // Bubbles the newest slot back to its place: arrivals are nearly sorted, so this is short.
  template <typename T, typename Stamp>
  void sort_last(Buffer<T>& b, Stamp stamp) {
    std::size_t k = b.live - 1;
    if (k > 0 && stamp(b.items[k]) < stamp(b.items[k - 1])) ++stats_.reordered;
    for (; k > 0 && stamp(b.items[k]) < stamp(b.items[k - 1]); --k)
      std::swap(b.items[k], b.items[k - 1]);
  }

  template <typename T>
  static void pop_front(Buffer<T>& b) {
    // Rotate the consumed slot to the back so its capacity is reused.
    std::rotate(b.items.begin(), b.items.begin() + 1, b.items.begin() + b.live);
    --b.live;
  }

  void note_newest(TimeNs stamp) { newest_ns_ = std::max(newest_ns_, stamp); }

  bool imu_covers(TimeNs t) const {
    if (pipeline_.uses_known_poses()) return true;
    return !imu_.empty() && imu_.back().stamp_ns >= t + s_.imu_margin_ns;
  }

  // With a camera in the calibration a scan also waits (within the window) for the image
  // stamped at its end, as cameras often arrive later than the LiDAR; a camera that stops
  // costs one window of latency per scan, not the map.
  bool camera_covers(TimeNs t) const {
    return !pipeline_.calibration().camera || newest_image_ns_ >= t;
  }

  template <typename OnFrame>
  void drain(OnFrame& on_frame, bool all) {
    while (scans_.live > 0) {
      const LidarScan& next = scans_.items.front();
      const bool ready = all || (imu_covers(next.end_ns) && camera_covers(next.end_ns)) ||
                         newest_ns_ - next.end_ns > s_.reorder_window_ns ||
                         scans_.live > s_.max_pending_scans;
      if (!ready) return;
      release_until(next.end_ns);
      on_frame(pipeline_.process(next));
      ++stats_.frames_out;
      pop_front(scans_);
    }
    if (all) {
      release_until(newest_ns_);
    }
  }

  // Feeds the pipeline every IMU sample and image stamped up to t, merged in time order (an
  // image before the samples after it: in a LiDAR dropout the pipeline uses it on them).
  void release_until(TimeNs t) {
    std::size_t used = 0;
    feed_by_stamp(
        [&] { return used < imu_.size() ? due(imu_[used].stamp_ns, t) : std::nullopt; },
        [&] { return images_.live > 0 ? due(images_.items.front().stamp_ns, t) : std::nullopt; },
        [&] { pipeline_.add_imu(imu_[used++]); },
        [&] {
          pipeline_.add_image(images_.items.front());
          pop_front(images_);
        });
    imu_.erase(imu_.begin(), imu_.begin() + static_cast<std::ptrdiff_t>(used));
    released_ns_ = std::max(released_ns_, t);
  }

  PipelineT& pipeline_;
  StreamSettings s_;
  StreamStats stats_;
  std::vector<ImuSample> imu_;  // sorted; erase from the front keeps the capacity
  Buffer<LidarScan> scans_;
  Buffer<Image> images_;
  TimeNs released_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs newest_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs newest_image_ns_ = std::numeric_limits<TimeNs>::min();
};

}  // namespace dlivo::pipeline
