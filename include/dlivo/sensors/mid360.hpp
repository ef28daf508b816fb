// Livox Mid-360: 360-degree non-repetitive LiDAR (-7 to 52 deg vertical), built-in IMU in g.
#pragma once

#include <dlivo/sensors/traits.hpp>

namespace dlivo::sensors {

struct Mid360 {
  static constexpr const char* kName = "mid360";
  static constexpr ScanPattern kPattern = ScanPattern::kNonRepetitive;
  static constexpr int kLines = 4;
  static constexpr double kScanRateHz = 10.0;
  static constexpr double kImuRateHz = 200.0;
  static constexpr double kImuAccelScale = 9.81;  ///< the built-in IMU reports g
  static constexpr double kHorizontalFovDeg = 360.0;
  static constexpr double kVerticalFovMinDeg = -7.0;
  static constexpr double kVerticalFovMaxDeg = 52.0;
  static constexpr double kBlindRange = 0.1;                ///< [m]
  static constexpr double kMaxRange = 70.0;                 ///< [m]
  static constexpr const char* kTimeField = "offset_time";  ///< uint32 ns since frame start
  static constexpr TimeUnit kTimeUnit = TimeUnit::kNanoseconds;
  static constexpr bool kTimeIsAbsolute = false;
  static constexpr int kPointsPerScan = 20000;  ///< 200k points/s at 10 Hz
  static constexpr double kDownsampleVoxel = 0.3;
  /// Sparse returns (about a third of an OS1-32's per degree squared): the K neighbours of a
  /// query spread wider (most far queries find too few within the threshold and search all
  /// of it), and larger search voxels visit fewer cells for them. Speed only; the search is
  /// exact. On the street drive 0.3 -> 0.8 halved the dynamic stage, 0.8 -> 1.2 took it from
  /// 16.4 to 14.6 ms per frame (bench_dynamic); 1.6 and 2.0 are slower again [m].
  static constexpr double kShortTermVoxel = 1.2;
};

}  // namespace dlivo::sensors
