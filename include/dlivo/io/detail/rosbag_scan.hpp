// Decoded ROS point clouds (PointCloud2 of any driver's layout, Livox CustomMsg) to LidarScan,
// with the per-point time conventions of io/pcd.hpp.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/io/detail/pcd_data.hpp>
#include <dlivo/io/detail/rosbag_messages.hpp>
#include <dlivo/io/pcd.hpp>

namespace dlivo::io::detail {

/// The time field of a PointCloud2 and its resolved unit and reference, by the rules of
/// PcdTimeOptions (auto field t, time, offset_time, timestamp; integers ns, floats s, a float
/// `timestamp` above 1e12 ns; `timestamp` absolute, the others since the scan start).
inline const PcdField* resolve_cloud_time(const RosPointCloud2& m, const PcdTimeOptions& options,
                                          const std::string& where, PcdScanInfo& info) {
  const PcdField* ft = nullptr;
  if (!options.field.empty()) {
    ft = m.find(options.field);
    DLIVO_ENSURE(ft != nullptr,
                 where + ": time field '" + options.field + "' not in the PointCloud2 fields");
  } else {
    for (const char* name : {"t", "time", "offset_time", "timestamp"}) {
      if ((ft = m.find(name)) != nullptr) break;
    }
  }
  if (ft == nullptr) return nullptr;
  info.has_time = true;
  info.time_field = ft->name;
  info.time_unit = options.unit;
  if (info.time_unit == PcdTimeUnit::kAuto) {
    info.time_unit = ft->is_float() ? PcdTimeUnit::kSeconds : PcdTimeUnit::kNanoseconds;
    if (ft->is_float() && ft->name == "timestamp") {
      // An empty cloud may still declare billions of empty rows: never walk them.
      const std::size_t rows = m.width == 0 ? 0 : m.height;
      for (std::size_t r = 0; r < rows; ++r) {
        bool decided = false;
        for (std::size_t c = 0; c < m.width && !decided; ++c) {
          const double v = pcd_element(m.record(r, c), *ft);
          if (!std::isfinite(v)) continue;
          if (std::fabs(v) > 1e12) info.time_unit = PcdTimeUnit::kNanoseconds;
          decided = true;
        }
        if (decided) break;
      }
    }
  }
  info.time_reference = options.reference;
  if (info.time_reference == PcdTimeReference::kAuto) {
    info.time_reference =
        ft->name == "timestamp" ? PcdTimeReference::kAbsolute : PcdTimeReference::kScanStart;
  }
  return ft;
}

/// Seconds since `start_ns` of one time value. Absolute integers are subtracted exactly;
/// absolute floating seconds lose the start's whole seconds first, which keeps the
/// sub-microsecond part a double holds at 1.7e9 s.
inline double cloud_point_time(const char* rec, const PcdField& f, const PcdScanInfo& info,
                               TimeNs start_ns, const std::string& where) {
  if (info.time_reference == PcdTimeReference::kScanStart) {
    return pcd_element(rec, f) * seconds_per_unit(info.time_unit);
  }
  if (!f.is_float()) {
    std::int64_t v = 0;
    std::int64_t ns = 0;
    std::int64_t diff = 0;
    DLIVO_ENSURE(pcd_integer(rec, f, v) &&
                     !__builtin_mul_overflow(v, ns_per_unit(info.time_unit), &ns) &&
                     !__builtin_sub_overflow(ns, start_ns, &diff),
                 where + ": absolute time value too large");
    return static_cast<double>(diff) * 1e-9;
  }
  const double v = pcd_element(rec, f);
  if (info.time_unit == PcdTimeUnit::kNanoseconds) {
    return (v - static_cast<double>(start_ns)) * 1e-9;
  }
  const TimeNs whole_s = start_ns / 1000000000;
  const double frac_s = static_cast<double>(start_ns - whole_s * 1000000000) * 1e-9;
  return (v * seconds_per_unit(info.time_unit) - static_cast<double>(whole_s)) - frac_s;
}

/// PointCloud2 -> scan: x y z required, intensity (or reflectivity) optional, time as
/// `options` says; points in row-major order, NaN returns kept and counted.
inline void cloud2_to_scan(const RosPointCloud2& m, TimeNs start_ns, TimeNs end_ns,
                           const PcdTimeOptions& options, const std::string& where, LidarScan& out,
                           PcdScanInfo& info) {
  info = PcdScanInfo{};
  info.width = m.width;
  info.height = m.height;
  const PcdField* fx = m.find("x");
  const PcdField* fy = m.find("y");
  const PcdField* fz = m.find("z");
  DLIVO_ENSURE(fx != nullptr && fy != nullptr && fz != nullptr,
               where + ": PointCloud2 without x, y and z fields");
  const PcdField* fi = m.find("intensity");
  if (fi == nullptr) fi = m.find("reflectivity");
  info.has_intensity = fi != nullptr;
  const PcdField* ft = resolve_cloud_time(m, options, where, info);

  out.start_ns = start_ns;
  out.end_ns = end_ns;
  out.points.resize(m.width * m.height);
  std::size_t k = 0;
  const std::size_t rows = m.width == 0 ? 0 : m.height;
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < m.width; ++c, ++k) {
      const char* rec = m.record(r, c);
      LidarPoint& p = out.points[k];
      p.p = Eigen::Vector3f(to_float(pcd_element(rec, *fx)), to_float(pcd_element(rec, *fy)),
                            to_float(pcd_element(rec, *fz)));
      if (!p.p.allFinite()) ++info.nan_points;
      p.intensity = fi != nullptr ? to_float(pcd_element(rec, *fi)) : 0.0f;
      p.t = ft != nullptr ? to_float(cloud_point_time(rec, *ft, info, start_ns, where)) : 0.0f;
    }
  }
}

/// to - from [s]; a difference beyond the int64 range (corrupt stamps) saturates at about
/// +-292 years instead of overflowing, and reads as a time far outside any scan.
inline double seconds_apart(TimeNs from, TimeNs to) {
  constexpr TimeNs kMax = std::numeric_limits<TimeNs>::max();
  constexpr TimeNs kMin = std::numeric_limits<TimeNs>::min();
  if (from < 0 ? to > kMax + from : to < kMin + from) return to > from ? 9.2e9 : -9.2e9;
  return static_cast<double>(to - from) * 1e-9;
}

/// Livox CustomMsg -> scan: point i was measured at base_ns + offset_time (ns); intensity is
/// the reflectivity (0-255).
inline void livox_to_scan(const RosLivoxCloud& m, TimeNs start_ns, TimeNs end_ns, TimeNs base_ns,
                          LidarScan& out, PcdScanInfo& info) {
  info = PcdScanInfo{};
  info.width = m.num_points;
  info.height = 1;
  info.has_intensity = true;
  info.has_time = true;
  info.time_field = "offset_time";
  info.time_unit = PcdTimeUnit::kNanoseconds;
  info.time_reference = PcdTimeReference::kScanStart;
  out.start_ns = start_ns;
  out.end_ns = end_ns;
  out.points.resize(m.num_points);
  const double base_s = seconds_apart(start_ns, base_ns);
  for (std::size_t i = 0; i < m.num_points; ++i) {
    LidarPoint& p = out.points[i];
    p.p = Eigen::Vector3f(m.x(i), m.y(i), m.z(i));
    if (!p.p.allFinite()) ++info.nan_points;
    p.intensity = static_cast<float>(m.reflectivity(i));
    p.t = to_float(base_s + static_cast<double>(m.offset_time(i)) * 1e-9);
  }
}

}  // namespace dlivo::io::detail
