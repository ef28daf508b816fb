// sim::FaultSpec: sensor faults injected into a generated sequence (LiDAR dropout, IMU gap, a
// camera that stops, duplicated and reordered stamps, empty scans, NaN / Inf points), applied
// to the generator's streams by the robustness tests and by dlivo_sim --fault.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/sim/generator.hpp>

namespace dlivo::sim {

/// A time window on the sequence clock (seconds since the sequence start).
struct TimeWindow {
  double from = -1.0;  ///< start [s]; negative: no window
  double to = -1.0;    ///< end, exclusive [s]
  bool active() const { return from >= 0.0 && to > from; }
  bool contains(double t) const { return active() && t >= from && t < to; }
};

/// Which faults a sequence suffers; all off by default. Scans are judged by their start time.
struct FaultSpec {
  TimeWindow lidar_dropout;   ///< scans starting inside are not delivered
  TimeWindow imu_gap;         ///< IMU samples inside are not delivered
  double camera_stop = -1.0;  ///< images stamped at or after this are not delivered [s]; < 0: never
  TimeWindow empty_scans;     ///< scans starting inside are delivered without a point
  TimeWindow bad_points;      ///< scans starting inside get NaN / Inf in some points
  int bad_point_every = 10;   ///< every n-th point of such a scan, alternately NaN and Inf []
  /// Inside these windows every `disorder_every`-th sample (scan) is delivered twice and the
  /// pair two later is delivered swapped: duplicated and out-of-order stamps.
  TimeWindow imu_disorder;
  TimeWindow scan_disorder;
  int disorder_every = 5;  ///< []

  bool any() const {
    return lidar_dropout.active() || imu_gap.active() || camera_stop >= 0.0 ||
           empty_scans.active() || bad_points.active() || imu_disorder.active() ||
           scan_disorder.active();
  }
  /// The faults a sequence folder can hold: its readers require increasing stamps.
  bool ordered() const { return !imu_disorder.active() && !scan_disorder.active(); }
};

namespace detail {
/// Duplicates every n-th element inside the window and swaps the pair two later: `inside(i)`
/// says whether element i is in the window; returns the delivered order of indices.
template <typename Inside>
std::vector<std::size_t> disorder(std::size_t n, int every, Inside&& inside) {
  std::vector<std::size_t> order;
  order.reserve(n + n / 4 + 1);
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!inside(i) || every < 3) {
      order.push_back(i);
      continue;
    }
    const std::size_t phase = count++ % static_cast<std::size_t>(every);
    order.push_back(i);
    if (phase == 0) {
      order.push_back(i);  // duplicated
    } else if (phase == 2 && i + 1 < n) {
      order.back() = i + 1;  // swapped with the next one
      order.push_back(i);
      ++i;
      ++count;
    }
  }
  return order;
}
}  // namespace detail

/// The IMU stream as the faulty sensor delivers it, in arrival order.
inline std::vector<ImuSample> faulty_imu(const std::vector<ImuSample>& imu, TimeNs t0_ns,
                                         const FaultSpec& f) {
  std::vector<ImuSample> kept;
  kept.reserve(imu.size());
  for (const ImuSample& s : imu)
    if (!f.imu_gap.contains(seconds_between(t0_ns, s.stamp_ns))) kept.push_back(s);
  std::vector<ImuSample> out;
  for (std::size_t i : detail::disorder(kept.size(), f.disorder_every, [&](std::size_t k) {
         return f.imu_disorder.contains(seconds_between(t0_ns, kept[k].stamp_ns));
       }))
    out.push_back(kept[i]);
  return out;
}

/// The scans of `gen` in the order the faulty sensor delivers them (dropped, repeated,
/// swapped), as generator indices.
inline std::vector<int> faulty_scan_order(const Generator& gen, const FaultSpec& f) {
  auto start = [&](int k) { return gen.seconds_of(gen.scan_start_ns(k)); };
  std::vector<int> kept;
  for (int k = 0; k < gen.scan_count(); ++k)
    if (!f.lidar_dropout.contains(start(k))) kept.push_back(k);
  std::vector<int> out;
  for (std::size_t i : detail::disorder(kept.size(), f.disorder_every, [&](std::size_t j) {
         return f.scan_disorder.contains(start(kept[j]));
       }))
    out.push_back(kept[i]);
  return out;
}

/// The point faults of a scan starting at `t` [s]: an empty scan loses every point (and its
/// ground truth with it); bad points become NaN or Inf and keep their ground truth. Returns
/// the number of points changed or removed.
inline std::size_t corrupt_scan(const FaultSpec& f, double t, SimScan& s) {
  if (f.empty_scans.contains(t)) {
    const std::size_t n = s.scan.points.size();
    s.scan.points.clear();
    s.labels.clear();
    s.instances.clear();
    s.world_clean.clear();
    return n;
  }
  if (!f.bad_points.contains(t) || f.bad_point_every < 1) return 0;
  std::size_t changed = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < s.scan.points.size();
       i += static_cast<std::size_t>(f.bad_point_every)) {
    // Alternate the kinds a driver emits: all-NaN (no return), one NaN coordinate, +-Inf.
    Eigen::Vector3f& p = s.scan.points[i].p;
    switch (changed % 3) {
      case 0:
        p.setConstant(nan);
        break;
      case 1:
        p.x() = nan;
        break;
      default:
        p.z() = (changed % 2) ? inf : -inf;
        break;
    }
    ++changed;
  }
  return changed;
}

/// Whether the image stamped `t` [s] is delivered.
inline bool keeps_image(const FaultSpec& f, double t) {
  return f.camera_stop < 0.0 || t < f.camera_stop;
}

/// Adds one fault given as text: `lidar-dropout:FROM:TO`, `imu-gap:FROM:TO`,
/// `camera-stop:T`, `empty-scans:FROM:TO`, `nan-points:FROM:TO`, `imu-disorder:FROM:TO`,
/// `scan-disorder:FROM:TO` (seconds since the sequence start).
inline void add_fault(FaultSpec& f, const std::string& text) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t colon = text.find(':', begin);
    parts.push_back(text.substr(begin, colon - begin));
    if (colon == std::string::npos) break;
    begin = colon + 1;
  }
  std::vector<double> v;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    char* end = nullptr;
    const double x = std::strtod(parts[i].c_str(), &end);
    DLIVO_ENSURE(!parts[i].empty() && end != nullptr && *end == '\0' && std::isfinite(x) && x >= 0,
                 "fault '" + text + "': '" + parts[i] + "' is not a time >= 0 in seconds");
    v.push_back(x);
  }
  const std::string& kind = parts[0];
  if (kind == "camera-stop") {
    DLIVO_ENSURE(v.size() == 1, "fault '" + text + "': expected camera-stop:T");
    f.camera_stop = v[0];
    return;
  }
  DLIVO_ENSURE(v.size() == 2 && v[1] > v[0],
               "fault '" + text + "': expected " + kind + ":FROM:TO with TO > FROM");
  const TimeWindow w{v[0], v[1]};
  if (kind == "lidar-dropout")
    f.lidar_dropout = w;
  else if (kind == "imu-gap")
    f.imu_gap = w;
  else if (kind == "empty-scans")
    f.empty_scans = w;
  else if (kind == "nan-points")
    f.bad_points = w;
  else if (kind == "imu-disorder")
    f.imu_disorder = w;
  else if (kind == "scan-disorder")
    f.scan_disorder = w;
  else
    DLIVO_ENSURE(false, "fault '" + text +
                            "': unknown kind (lidar-dropout, imu-gap, camera-stop, empty-scans, "
                            "nan-points, imu-disorder, scan-disorder)");
}

}  // namespace dlivo::sim
