// feed_by_stamp: the order in which a driver hands IMU samples and images to a pipeline.
//
// In a LiDAR dropout the pipeline propagates the state to each image on the IMU samples stamped
// before it and updates it from the image alone (a camera-only frame), so neither source may
// run ahead of the other: they are fed merged by stamp, an image before a sample of the same
// stamp. Every driver (dlivo_run's readers, the Stream, the test harnesses) goes through here so
// they cannot disagree on the order.
#pragma once

#include <optional>

#include <dlivo/core/time.hpp>

namespace dlivo::pipeline {

/// The stamp of a source's next item if it is due by `until` (inclusive), else nothing: what
/// `feed_by_stamp`'s sources return when they are fed up to a time limit.
inline std::optional<TimeNs> due(TimeNs stamp, TimeNs until) {
  return stamp <= until ? std::optional<TimeNs>(stamp) : std::nullopt;
}

/// Feeds two time-ordered sources merged by stamp until neither has an item to give.
/// `next_imu()` / `next_image()` return the stamp of the source's next item that may be fed
/// now (std::nullopt when there is none, e.g. past the caller's time limit); `feed_imu()` /
/// `feed_image()` hand that item to the pipeline (or skip it) and advance the source.
template <typename NextImu, typename NextImage, typename FeedImu, typename FeedImage>
void feed_by_stamp(NextImu&& next_imu, NextImage&& next_image, FeedImu&& feed_imu,
                   FeedImage&& feed_image) {
  for (;;) {
    const std::optional<TimeNs> imu = next_imu();
    const std::optional<TimeNs> image = next_image();
    if (image && (!imu || *image <= *imu)) {
      feed_image();
    } else if (imu) {
      feed_imu();
    } else {
      return;
    }
  }
}

}  // namespace dlivo::pipeline
