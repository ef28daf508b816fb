// Detection of the members of traits structs, for the readable static_asserts in traits.hpp.
#pragma once

#include <type_traits>

namespace dlivo::sensors::detail {

template <typename T, typename = void>
struct has_name : std::false_type {};
template <typename T>
struct has_name<T, std::void_t<decltype(T::kName)>>
    : std::is_convertible<decltype(T::kName), const char*> {};
template <typename T>
inline constexpr bool has_name_v = has_name<T>::value;

template <typename T, typename = void>
struct has_pattern : std::false_type {};
template <typename T>
struct has_pattern<T, std::void_t<decltype(T::kPattern)>> : std::true_type {};
template <typename T>
inline constexpr bool has_pattern_v = has_pattern<T>::value;

template <typename T, typename = void>
struct has_scan_rate : std::false_type {};
template <typename T>
struct has_scan_rate<T, std::void_t<decltype(T::kScanRateHz + 0.0)>> : std::true_type {};
template <typename T>
inline constexpr bool has_scan_rate_v = has_scan_rate<T>::value;

template <typename T, typename = void>
struct has_imu : std::false_type {};
template <typename T>
struct has_imu<T, std::void_t<decltype(T::kImuRateHz + T::kImuAccelScale)>> : std::true_type {};
template <typename T>
inline constexpr bool has_imu_v = has_imu<T>::value;

template <typename T, typename = void>
struct has_fov : std::false_type {};
template <typename T>
struct has_fov<
    T, std::void_t<decltype(T::kHorizontalFovDeg + T::kVerticalFovMinDeg + T::kVerticalFovMaxDeg)>>
    : std::true_type {};
template <typename T>
inline constexpr bool has_fov_v = has_fov<T>::value;

template <typename T, typename = void>
struct has_range : std::false_type {};
template <typename T>
struct has_range<T, std::void_t<decltype(T::kBlindRange + T::kMaxRange)>> : std::true_type {};
template <typename T>
inline constexpr bool has_range_v = has_range<T>::value;

template <typename T, typename = void>
struct has_time_field : std::false_type {};
template <typename T>
struct has_time_field<T, std::void_t<decltype(T::kTimeField, T::kTimeUnit, T::kTimeIsAbsolute)>>
    : std::true_type {};
template <typename T>
inline constexpr bool has_time_field_v = has_time_field<T>::value;

template <typename T, typename = void>
struct has_points_per_scan : std::false_type {};
template <typename T>
struct has_points_per_scan<T, std::void_t<decltype(T::kPointsPerScan + 0)>> : std::true_type {};
template <typename T>
inline constexpr bool has_points_per_scan_v = has_points_per_scan<T>::value;

template <typename T, typename = void>
struct has_downsample_voxel : std::false_type {};
template <typename T>
struct has_downsample_voxel<T, std::void_t<decltype(T::kDownsampleVoxel + 0.0)>> : std::true_type {
};
template <typename T>
inline constexpr bool has_downsample_voxel_v = has_downsample_voxel<T>::value;

template <typename T, typename = void>
struct has_map_voxel : std::false_type {};
template <typename T>
struct has_map_voxel<T, std::void_t<decltype(T::kMapVoxel + 0.0)>> : std::true_type {};
template <typename T>
inline constexpr bool has_map_voxel_v = has_map_voxel<T>::value;

template <typename T, typename = void>
struct has_short_term_window : std::false_type {};
template <typename T>
struct has_short_term_window<T, std::void_t<decltype(T::kShortTermWindow + 0.0)>> : std::true_type {
};
template <typename T>
inline constexpr bool has_short_term_window_v = has_short_term_window<T>::value;

template <typename T, typename = void>
struct has_short_term_voxel : std::false_type {};
template <typename T>
struct has_short_term_voxel<T, std::void_t<decltype(T::kShortTermVoxel + 0.0)>> : std::true_type {};
template <typename T>
inline constexpr bool has_short_term_voxel_v = has_short_term_voxel<T>::value;

template <typename T, typename = void>
struct has_has_camera : std::false_type {};
template <typename T>
struct has_has_camera<T, std::void_t<decltype(T::kHasCamera)>> : std::true_type {};
template <typename T>
inline constexpr bool has_has_camera_v = has_has_camera<T>::value;

}  // namespace dlivo::sensors::detail
