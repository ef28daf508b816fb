// Scan patterns of the simulated LiDARs (Ouster OS1-32 spinning, Livox Avia rosette, Livox
// Mid-360 non-repetitive 360 degrees): the direction and time of every ray of a scan.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>

namespace dlivo::sim {

/// One ray of a scan: unit direction in the LiDAR frame and time since the scan start.
struct LidarRay {
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
  double t = 0.0;  ///< [s]
};

struct LidarPatternSettings {
  enum class Kind { kSpinning, kRosette, kMid360 };
  Kind kind = Kind::kSpinning;   ///< spinning, Avia rosette or Mid-360 pattern
  std::string model = "os1-32";  ///< name written to calib.yaml
  double rate_hz = 10.0;         ///< scans per second [Hz]
  int firings = 1024;            ///< firing times per scan (columns of a spinning LiDAR)
  int channels = 32;             ///< rays per firing (beams / lasers)
  double min_range = 0.3;        ///< [m]
  double max_range = 100.0;      ///< [m]
  double range_noise = 0.015;    ///< one-sigma range noise [m]
  /// Field of view, for the documented-FoV checks: azimuth and elevation limits [deg].
  double az_min = -180.0, az_max = 180.0, el_min = -22.5, el_max = 22.5;
};

class LidarPattern {
 public:
  LidarPattern() = default;
  explicit LidarPattern(const LidarPatternSettings& s) : s_(s) {
    DLIVO_ENSURE(s.firings > 0 && s.channels > 0 && s.rate_hz > 0, "lidar pattern: bad settings");
  }

  /// Ouster OS1-32: 32 beams evenly over +-22.5 deg, 1024 columns, 10 Hz. Like the sensor, a
  /// sweep starts behind (azimuth 180 deg) and turns clockwise seen from above; the 32 beams of
  /// a column fire together, so points come column by column.
  static LidarPattern os1_32() {
    LidarPatternSettings s;
    return LidarPattern(s);
  }
  /// Livox Avia: a non-repetitive rosette of two counter-rotating prisms over 70.4 x 77.2 deg,
  /// 6 lasers, 240 k points/s (24 k per 100 ms).
  static LidarPattern avia() {
    LidarPatternSettings s;
    s.kind = LidarPatternSettings::Kind::kRosette;
    s.model = "avia";
    s.firings = 4000;
    s.channels = 6;
    s.min_range = 0.5;
    s.max_range = 190.0;
    s.range_noise = 0.02;
    s.az_min = -35.2, s.az_max = 35.2, s.el_min = -38.6, s.el_max = 38.6;
    return LidarPattern(s);
  }
  /// Livox Mid-360: 360 deg x -7..52 deg, 4 lasers on a rotor whose elevation wobbles at
  /// incommensurate frequencies, 200 k points/s (20 k per 100 ms), never repeating.
  static LidarPattern mid360() {
    LidarPatternSettings s;
    s.kind = LidarPatternSettings::Kind::kMid360;
    s.model = "mid360";
    s.firings = 5000;
    s.channels = 4;
    s.min_range = 0.1;
    s.max_range = 70.0;
    s.range_noise = 0.02;
    s.el_min = -7.0, s.el_max = 52.0;
    return LidarPattern(s);
  }
  static LidarPattern from_name(const std::string& name) {
    if (name == "os1-32") return os1_32();
    if (name == "avia") return avia();
    if (name == "mid360") return mid360();
    DLIVO_ENSURE(false, "lidar pattern: unknown model '" + name + "' (os1-32, avia, mid360)");
    return {};
  }

  const LidarPatternSettings& settings() const { return s_; }
  double period() const { return 1.0 / s_.rate_hz; }
  int rays_per_scan() const { return s_.firings * s_.channels; }

  /// The rays of scan `k` in acquisition order. The non-repetitive patterns run on the
  /// sequence clock (scan k starts at k * period), so consecutive scans cover new directions.
  void rays(int k, std::vector<LidarRay>& out) const {
    out.resize(static_cast<std::size_t>(rays_per_scan()));
    const double dt = period() / s_.firings;
    std::size_t i = 0;
    for (int f = 0; f < s_.firings; ++f) {
      const double t = f * dt;
      const double tau = k * period() + t;
      for (int c = 0; c < s_.channels; ++c, ++i) {
        double az = 0.0, el = 0.0;
        angles(f, c, tau, az, el);
        const double ce = std::cos(el);
        out[i].dir = Eigen::Vector3d(ce * std::cos(az), ce * std::sin(az), std::sin(el));
        out[i].t = t;
      }
    }
  }

 private:
  static constexpr double kDeg = 3.14159265358979323846 / 180.0;
  static constexpr double kTwoPi = 2 * 3.14159265358979323846;

  void angles(int f, int c, double tau, double& az, double& el) const {
    using K = LidarPatternSettings::Kind;
    switch (s_.kind) {
      case K::kSpinning: {
        az = (180.0 - 360.0 * f / s_.firings) * kDeg;
        const double step = (s_.el_max - s_.el_min) / std::max(1, s_.channels - 1);
        el = (s_.el_max - c * step) * kDeg;
        return;
      }
      case K::kRosette: {
        // Two prisms at 87 Hz and -87 / golden ratio Hz: the sum of their deflections traces
        // rosette petals through the centre that never close. The lasers sit 0.6 deg apart.
        const double a = kTwoPi * 87.0 * tau, b = kTwoPi * 53.769 * tau + 0.37 * c;
        const double x = 0.5 * (std::cos(a) + std::cos(b));
        const double y = 0.5 * (std::sin(a) - std::sin(b));
        const double spread = 0.6 * (c - 0.5 * (s_.channels - 1));  // [deg]
        const double margin = 0.6 * 0.5 * (s_.channels - 1);
        az = s_.az_max * x * kDeg;
        el = ((s_.el_max - margin) * y + spread) * kDeg;
        return;
      }
      case K::kMid360: {
        // 4 lasers 90 deg apart on a rotor at 10.37 rev/s; the elevation wobble sums two
        // incommensurate sines so crossings land elsewhere every sweep.
        az = kTwoPi * (10.37 * tau + 0.25 * c);
        az = std::remainder(az, kTwoPi);
        const double w = 0.5 * std::sin(kTwoPi * 297.3 * tau + 1.1 * c) +
                         0.5 * std::sin(kTwoPi * 41.13 * tau + 2.3 * c);
        const double mid = 0.5 * (s_.el_max + s_.el_min), half = 0.5 * (s_.el_max - s_.el_min);
        el = (mid + half * w) * kDeg;
        return;
      }
    }
  }

  LidarPatternSettings s_;
};

}  // namespace dlivo::sim
