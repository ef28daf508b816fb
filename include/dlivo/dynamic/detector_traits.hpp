// Compile-time traits of a DynamicDetector: the scalar of its S-T maths, the scan size its
// buffers are reserved for, and its default settings; with readable checks of what a user's
// traits struct must provide.
#pragma once

#include <chrono>
#include <cstddef>
#include <type_traits>

#include <dlivo/dynamic/settings.hpp>

namespace dlivo::dynamic {

/// The paper's defaults for a 32-beam spinning LiDAR. A sensor's traits may derive from it and
/// override any member, e.g. `static DetectorSettings default_settings()` with a longer window.
/// An optional `using Clock = ...;` (a std::chrono clock) sets the clock of the stage times in
/// FrameStats (wall clock by default; benchmarks on a shared machine use a CPU-time clock).
struct DefaultDetectorTraits {
  using Scalar = float;                                 ///< S-T covariance and eigen solver
  static constexpr std::size_t kPointsPerScan = 32768;  ///< an OS1-32 sweep (32 x 1024)
  static DetectorSettings default_settings() { return {}; }
};

namespace detail {
template <typename T, typename = void>
struct has_scalar : std::false_type {};
template <typename T>
struct has_scalar<T, std::void_t<typename T::Scalar>> : std::is_floating_point<typename T::Scalar> {
};
template <typename T, typename = void>
struct has_points_per_scan : std::false_type {};
template <typename T>
struct has_points_per_scan<T, std::void_t<decltype(T::kPointsPerScan)>> : std::true_type {};
template <typename T, typename = void>
struct has_default_settings : std::false_type {};
template <typename T>
struct has_default_settings<T, std::void_t<decltype(T::default_settings())>>
    : std::is_same<decltype(T::default_settings()), DetectorSettings> {};
template <typename T, typename = void>
struct stage_clock {
  using type = std::chrono::steady_clock;
};
template <typename T>
struct stage_clock<T, std::void_t<typename T::Clock>> {
  using type = typename T::Clock;
};
}  // namespace detail

/// Instantiate to check a traits struct; each failing member gets its own sentence.
template <typename Traits>
struct DetectorTraitsCheck {
  static_assert(detail::has_scalar<Traits>::value,
                "Detector traits need `using Scalar = float;` (or double): the precision of "
                "the S-T covariance and its eigen-decomposition.");
  static_assert(detail::has_points_per_scan<Traits>::value,
                "Detector traits need `static constexpr std::size_t kPointsPerScan`: the "
                "typical points per sweep, used to reserve every per-frame buffer.");
  static_assert(detail::has_default_settings<Traits>::value,
                "Detector traits need `static DetectorSettings default_settings()`: derive "
                "from DefaultDetectorTraits to keep the paper's defaults.");
  static constexpr bool value = true;
};

}  // namespace dlivo::dynamic
