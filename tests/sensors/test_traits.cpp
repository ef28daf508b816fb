// The built-in sensor traits satisfy the traits contract and state the documented facts.
#include <doctest/doctest.h>
#include <dlivo/sensors.hpp>

#include <cstring>

namespace {
struct Incomplete {
  static constexpr const char* kName = "half";
  static constexpr double kScanRateHz = 10.0;
};
}  // namespace

TEST_CASE("built-in LiDAR traits are complete") {
  using namespace dlivo::sensors;
  static_assert(is_lidar_traits_v<Os1_32>);
  static_assert(is_lidar_traits_v<Avia>);
  static_assert(is_lidar_traits_v<Mid360>);
  static_assert(is_lidar_traits_v<GenericLidar>);
  static_assert(!is_lidar_traits_v<Incomplete>, "a struct missing facts must be rejected");
  CHECK(LidarTraitsCheck<Os1_32>::value);
  CHECK(CameraTraitsCheck<PinholeCamera>::value);
}

TEST_CASE("traits carry the documented facts") {
  using namespace dlivo::sensors;
  CHECK(Os1_32::kPointsPerScan == 32768);
  CHECK(Avia::kImuAccelScale == doctest::Approx(9.81));
  CHECK(Mid360::kVerticalFovMaxDeg - Mid360::kVerticalFovMinDeg == doctest::Approx(59.0));
  CHECK(std::strcmp(Avia::kTimeField, "offset_time") == 0);
  CHECK(seconds_per(TimeUnit::kNanoseconds) == doctest::Approx(1e-9));
}

TEST_CASE("optional setting overrides fall back to the caller's default") {
  using namespace dlivo::sensors;
  CHECK(downsample_voxel_or<Avia>(0.5) == doctest::Approx(0.2));
  CHECK(downsample_voxel_or<GenericLidar>(0.5) == doctest::Approx(0.5));
  CHECK(map_voxel_or<Os1_32>(0.4) == doctest::Approx(0.4));
  CHECK(short_term_voxel_or<Mid360>(0.16) == doctest::Approx(1.2));
  CHECK(short_term_voxel_or<Os1_32>(0.16) == doctest::Approx(0.16));
}
