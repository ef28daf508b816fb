// What a LiDAR or camera traits struct must say, checked at compile time with full sentences.
//
// A LiDAR traits struct is a plain struct of `static constexpr` facts (see os1_32.hpp for a
// complete one). Required: kName, kPattern, kScanRateHz, kImuRateHz, kImuAccelScale,
// kHorizontalFovDeg, kVerticalFovMinDeg, kVerticalFovMaxDeg, kBlindRange, kMaxRange,
// kTimeField, kTimeUnit, kTimeIsAbsolute, kPointsPerScan. Optional default-setting overrides
// (used when present, see default_settings in pipeline/settings.hpp): kDownsampleVoxel, kMapVoxel,
// kShortTermWindow, kShortTermVoxel.
#pragma once

#include <type_traits>

#include <dlivo/sensors/detail/detect.hpp>

namespace dlivo::sensors {

/// How a LiDAR covers its field of view.
enum class ScanPattern {
  kSpinning,       ///< rotating beams, one column after the other (Ouster, Velodyne, Hesai)
  kNonRepetitive,  ///< rosette or other non-repetitive pattern (Livox)
};

/// Unit of the per-point time field a driver writes.
enum class TimeUnit { kSeconds, kMilliseconds, kMicroseconds, kNanoseconds };

/// Seconds per unit.
constexpr double seconds_per(TimeUnit unit) {
  switch (unit) {
    case TimeUnit::kSeconds:
      return 1.0;
    case TimeUnit::kMilliseconds:
      return 1e-3;
    case TimeUnit::kMicroseconds:
      return 1e-6;
    case TimeUnit::kNanoseconds:
      return 1e-9;
  }
  return 1.0;
}

/// Compile-time check of a LiDAR traits struct; instantiate with `static_assert(
/// is_lidar_traits_v<T>)` or just use `LidarTraitsCheck<T>` to get the messages.
template <typename T>
struct LidarTraitsCheck {
  static_assert(detail::has_name_v<T>,
                "A LiDAR traits struct needs `static constexpr const char* kName`, the model "
                "name used in calib.yaml (e.g. \"os1-32\").");
  static_assert(detail::has_pattern_v<T>,
                "A LiDAR traits struct needs `static constexpr ScanPattern kPattern` (kSpinning "
                "or kNonRepetitive).");
  static_assert(detail::has_scan_rate_v<T>,
                "A LiDAR traits struct needs `static constexpr double kScanRateHz`, its sweep "
                "rate in Hz.");
  static_assert(detail::has_imu_v<T>,
                "A LiDAR traits struct needs `static constexpr double kImuRateHz` and "
                "`kImuAccelScale` (the factor from raw accelerometer units to m/s^2: 1.0, or "
                "9.81 for IMUs that report g such as Livox).");
  static_assert(detail::has_fov_v<T>,
                "A LiDAR traits struct needs `static constexpr double kHorizontalFovDeg`, "
                "`kVerticalFovMinDeg` and `kVerticalFovMaxDeg`.");
  static_assert(detail::has_range_v<T>,
                "A LiDAR traits struct needs `static constexpr double kBlindRange` and "
                "`kMaxRange` in metres.");
  static_assert(detail::has_time_field_v<T>,
                "A LiDAR traits struct needs `static constexpr const char* kTimeField`, "
                "`static constexpr TimeUnit kTimeUnit` and `static constexpr bool "
                "kTimeIsAbsolute`: how its driver stamps each point.");
  static_assert(detail::has_points_per_scan_v<T>,
                "A LiDAR traits struct needs `static constexpr int kPointsPerScan`, the "
                "typical number of returns per sweep (used to reserve buffers).");
  static constexpr bool value = true;
};

template <typename T>
inline constexpr bool is_lidar_traits_v = detail::has_name_v<T>&& detail::has_pattern_v<T>&&
    detail::has_scan_rate_v<T>&& detail::has_imu_v<T>&& detail::has_fov_v<T>&&
        detail::has_range_v<T>&& detail::has_time_field_v<T>&& detail::has_points_per_scan_v<T>;

/// `T::kName` if T has such a member, else `fallback`: optional overrides read this way.
template <typename T>
constexpr double downsample_voxel_or(double fallback) {
  if constexpr (detail::has_downsample_voxel_v<T>) return T::kDownsampleVoxel;
  return fallback;
}
template <typename T>
constexpr double map_voxel_or(double fallback) {
  if constexpr (detail::has_map_voxel_v<T>) return T::kMapVoxel;
  return fallback;
}
template <typename T>
constexpr double short_term_window_or(double fallback) {
  if constexpr (detail::has_short_term_window_v<T>) return T::kShortTermWindow;
  return fallback;
}
template <typename T>
constexpr double short_term_voxel_or(double fallback) {
  if constexpr (detail::has_short_term_voxel_v<T>) return T::kShortTermVoxel;
  return fallback;
}

/// A camera traits struct says which projection model the rig's camera uses.
template <typename T>
struct CameraTraitsCheck {
  static_assert(detail::has_name_v<T>,
                "A camera traits struct needs `static constexpr const char* kName`.");
  static_assert(detail::has_has_camera_v<T>,
                "A camera traits struct needs `static constexpr bool kHasCamera` (false for "
                "LiDAR-only rigs).");
  static constexpr bool value = true;
};

}  // namespace dlivo::sensors
