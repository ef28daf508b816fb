// The fault injector: dropped, duplicated and swapped samples and scans land where asked,
// point faults change exactly the points they name, and the option text parses or is refused.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/sim/faults.hpp>

namespace {
std::vector<dlivo::ImuSample> fault_imu_stream(int n, dlivo::TimeNs t0, dlivo::TimeNs step) {
  std::vector<dlivo::ImuSample> s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(i)].stamp_ns = t0 + i * step;
  return s;
}
}  // namespace

TEST_CASE("fault injector: an IMU gap drops exactly the samples inside the window") {
  const dlivo::TimeNs t0 = 1'000'000'000, ms = 1'000'000;
  const auto imu = fault_imu_stream(1000, t0, 5 * ms);  // 200 Hz, 5 s
  dlivo::sim::FaultSpec f;
  f.imu_gap = {1.0, 1.5};
  const auto out = dlivo::sim::faulty_imu(imu, t0, f);
  CHECK(out.size() == 900);  // 0.5 s at 200 Hz
  for (std::size_t i = 1; i < out.size(); ++i) {
    const double dt = dlivo::seconds_between(out[i - 1].stamp_ns, out[i].stamp_ns);
    CHECK((dt == doctest::Approx(0.005) || dt == doctest::Approx(0.505)));
  }
}

TEST_CASE("fault injector: disorder duplicates and swaps only inside its window") {
  const dlivo::TimeNs t0 = 0, ms = 1'000'000;
  const auto imu = fault_imu_stream(100, t0, 10 * ms);  // 1 s
  dlivo::sim::FaultSpec f;
  f.imu_disorder = {0.2, 0.4};  // samples 20..39
  f.disorder_every = 5;
  const auto out = dlivo::sim::faulty_imu(imu, t0, f);
  int duplicates = 0, reversals = 0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i].stamp_ns == out[i - 1].stamp_ns) ++duplicates;
    if (out[i].stamp_ns < out[i - 1].stamp_ns) ++reversals;
    const double t = dlivo::seconds_between(t0, out[i].stamp_ns);
    if (out[i].stamp_ns <= out[i - 1].stamp_ns) CHECK((t >= 0.2 && t < 0.4));
  }
  CHECK(duplicates == 4);  // one per 5 samples over 20 samples
  CHECK(reversals == 4);
  CHECK(out.size() == 104);  // every sample still delivered once, plus the duplicates
}

TEST_CASE("fault injector: point faults blank a scan or poison every n-th point") {
  dlivo::sim::SimScan s;
  s.scan.points.resize(100);
  for (auto& p : s.scan.points) p.p = Eigen::Vector3f(1, 2, 3);
  s.labels.assign(100, 0);
  dlivo::sim::FaultSpec f;
  f.bad_points = {1.0, 2.0};
  f.bad_point_every = 10;
  CHECK(dlivo::sim::corrupt_scan(f, 0.5, s) == 0);  // outside the window
  CHECK(dlivo::sim::corrupt_scan(f, 1.5, s) == 10);
  int bad = 0;
  for (std::size_t i = 0; i < s.scan.points.size(); ++i) {
    const bool finite = s.scan.points[i].p.allFinite();
    CHECK(finite == (i % 10 != 0));
    bad += finite ? 0 : 1;
  }
  CHECK(bad == 10);
  CHECK(s.labels.size() == 100);
  f.empty_scans = {3.0, 4.0};
  CHECK(dlivo::sim::corrupt_scan(f, 3.0, s) == 100);
  CHECK(s.scan.points.empty());
  CHECK(s.labels.empty());
}

TEST_CASE("fault injector: options parse, and bad ones are refused with the option named") {
  dlivo::sim::FaultSpec f;
  CHECK_FALSE(f.any());
  dlivo::sim::add_fault(f, "lidar-dropout:3:5");
  dlivo::sim::add_fault(f, "camera-stop:2.5");
  CHECK(f.lidar_dropout.from == 3.0);
  CHECK(f.lidar_dropout.to == 5.0);
  CHECK(f.camera_stop == 2.5);
  CHECK(f.ordered());
  dlivo::sim::add_fault(f, "scan-disorder:1:2");
  CHECK_FALSE(f.ordered());
  CHECK(dlivo::sim::keeps_image(f, 2.4));
  CHECK_FALSE(dlivo::sim::keeps_image(f, 2.5));
  CHECK_THROWS_WITH_AS(dlivo::sim::add_fault(f, "imu-gap:5:3"), doctest::Contains("imu-gap:5:3"),
                       dlivo::Error);
  CHECK_THROWS_AS(dlivo::sim::add_fault(f, "lidar-dropout:x:3"), dlivo::Error);
  CHECK_THROWS_AS(dlivo::sim::add_fault(f, "solar-flare:1:2"), dlivo::Error);
  CHECK_THROWS_AS(dlivo::sim::add_fault(f, "camera-stop"), dlivo::Error);
}
