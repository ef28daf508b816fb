// Analytic sensor trajectories (fixed, handheld walk, vehicle drive; optionally a long stop or
// a sudden fast spin) with exact velocity, acceleration and body angular rate at any time,
// starting at rest at the world origin.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include <dlivo/core/ensure.hpp>

namespace dlivo::sim {

/// The full kinematic state of the body (IMU) frame at one time.
struct TrajectoryState {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< R_WB
  Eigen::Vector3d p = Eigen::Vector3d::Zero();      ///< position in W [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();      ///< velocity in W [m/s]
  Eigen::Vector3d a = Eigen::Vector3d::Zero();      ///< acceleration in W [m/s^2]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< angular rate of B w.r.t. W, in B [rad/s]

  Eigen::Isometry3d pose() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
  }
};

/// Settings of a trajectory. The path is a planar curve c(s) with c(0) = 0 and c'(0) along +x,
/// travelled with a speed that ramps smoothly from rest; small sinusoidal bobbing, roll, pitch
/// and yaw wiggles fade in with the same ramp, so the body is exactly still before `rest`.
struct TrajectorySettings {
  enum class Path : std::uint8_t {
    kFixed,      ///< never moves
    kEllipse,    ///< closed loop (a sin(s/r), b (1 - cos(s/r))), r = (a + b) / 2
    kWeave,      ///< along +x with a lateral weave (s, A (1 - cos(k s)))
    kLissajous,  ///< side to side in front of a wall (b (1 - cos(2 s/a)), a sin(s/a))
  };
  Path path = Path::kFixed;          ///< the path's shape (see Path)
  double a = 3.0;                    ///< ellipse / lissajous semi-axis [m]; weave amplitude A [m]
  double b = 2.4;                    ///< ellipse / lissajous second semi-axis [m]; weave k [rad/m]
  bool heading_follows_path = true;  ///< yaw = path tangent (else yaw stays 0 plus wiggle)
  double speed = 1.1;                ///< cruise path speed ds/dt [m/s]
  double rest = 1.0;                 ///< still time at the start, for IMU initialisation [s]
  double ramp = 1.0;                 ///< duration of the smooth speed-up [s]
  double roll0 = 0.0;                ///< constant tilt of the rig [rad]
  double pitch0 = 0.0;               ///< constant tilt of the rig [rad]
  double bob_amplitude = 0.0;        ///< vertical bobbing [m]
  double bob_hz = 1.8;               ///< bobbing frequency (steps) [Hz]
  double wiggle_amplitude = 0.0;     ///< roll / pitch / yaw wiggle amplitude [rad]
  double wiggle_hz = 0.35;           ///< base wiggle frequency [Hz]; the three axes use multiples
  double wiggle_phase = 0.0;         ///< phase offset of the wiggles [rad]
  /// A stop on the way (robustness runs: a sensor at rest for a long time): from `pause_at`
  /// the speed ramps down over `ramp`, stays zero for `pause_duration`, then ramps up again.
  /// Negative: no stop [s].
  double pause_at = -1.0;
  double pause_duration = 0.0;  ///< [s]
  /// A sudden fast turn (robustness runs): an extra yaw of `spin_angle` added from `spin_at`
  /// over `spin_duration` with a quintic smoothstep, whose peak rate is 1.875 times the mean
  /// rate. Negative spin_at: no spin [s].
  double spin_at = -1.0;
  double spin_duration = 0.3;  ///< [s]
  double spin_angle = 0.0;     ///< [rad]
};

class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(const TrajectorySettings& s) : s_(s) {
    DLIVO_ENSURE(s.rest >= 0.0 && s.ramp > 0.0, "trajectory: rest must be >= 0 and ramp > 0");
    DLIVO_ENSURE(s.path != TrajectorySettings::Path::kEllipse || (s.a > 0 && s.b > 0),
                 "trajectory: ellipse semi-axes must be positive");
    DLIVO_ENSURE(s.pause_at < 0.0 || (s.pause_at >= s.rest + s.ramp && s.pause_duration >= 0.0),
                 "trajectory: a pause must start after the speed-up and last >= 0 s");
    DLIVO_ENSURE(s.spin_at < 0.0 || s.spin_duration > 0.0,
                 "trajectory: a spin must last more than 0 s");
  }

  const TrajectorySettings& settings() const { return s_; }

  /// The state at `t` seconds since the sequence start (any t; t < rest is the start pose).
  TrajectoryState at(double t) const {
    const Ramp g = ramp(t);
    // Path parameter s and its derivatives.
    const double speed = s_.path == TrajectorySettings::Path::kFixed ? 0.0 : s_.speed;
    const double s = speed * g.integral, ds = speed * g.value, dds = speed * g.rate;
    Eigen::Vector2d c = Eigen::Vector2d::Zero(), c1 = c, c2 = c;
    curve(s, c, c1, c2);
    TrajectoryState out;
    out.p.head<2>() = c;
    out.v.head<2>() = c1 * ds;
    out.a.head<2>() = c2 * ds * ds + c1 * dds;
    const Wave bob = wave(s_.bob_amplitude, s_.bob_hz, 0.0, t, g);
    out.p.z() = bob.f;
    out.v.z() = bob.df;
    out.a.z() = bob.ddf;

    // Euler angles Z-Y-X (yaw, pitch, roll) and their rates.
    double yaw = 0.0, dyaw = 0.0;
    if (s_.heading_follows_path && s_.path != TrajectorySettings::Path::kFixed) {
      yaw = std::atan2(c1.y(), c1.x());
      dyaw = (c1.x() * c2.y() - c1.y() * c2.x()) / c1.squaredNorm() * ds;
    }
    const double w = s_.wiggle_amplitude, hz = s_.wiggle_hz, ph = s_.wiggle_phase;
    const Wave wy = wave(w, hz, ph, t, g);
    const Wave wp = wave(0.6 * w, 1.7 * hz, ph + 1.0, t, g);
    const Wave wr = wave(0.5 * w, 2.3 * hz, ph + 2.0, t, g);
    yaw += wy.f;
    dyaw += wy.df;
    if (s_.spin_at >= 0.0) {
      const Ramp sp = smoothstep(t, s_.spin_at, s_.spin_duration);
      yaw += s_.spin_angle * sp.value;
      dyaw += s_.spin_angle * sp.rate;
    }
    const double pitch = s_.pitch0 + wp.f, dpitch = wp.df;
    const double roll = s_.roll0 + wr.f, droll = wr.df;
    out.R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                .toRotationMatrix();
    // Body rate of R = Rz(yaw) Ry(pitch) Rx(roll).
    const double sr = std::sin(roll), cr = std::cos(roll);
    const double sp = std::sin(pitch), cp = std::cos(pitch);
    out.omega = Eigen::Vector3d(droll - dyaw * sp, dpitch * cr + dyaw * cp * sr,
                                -dpitch * sr + dyaw * cp * cr);
    return out;
  }

 private:
  /// Quintic smoothstep of the speed-up: value in [0, 1], its time integral and derivative.
  struct Ramp {
    double value = 0, integral = 0, rate = 0, rate2 = 0;
  };
  /// The speed profile: up at `rest`; with a pause, down at pause_at and up again after it.
  /// Sums of smoothsteps, so value, integral and rates add up exactly.
  Ramp ramp(double t) const {
    Ramp r = smoothstep(t, s_.rest, s_.ramp);
    if (s_.pause_at >= 0.0) {
      const Ramp down = smoothstep(t, s_.pause_at, s_.ramp);
      const Ramp up = smoothstep(t, s_.pause_at + s_.ramp + s_.pause_duration, s_.ramp);
      r.value += up.value - down.value;
      r.integral += up.integral - down.integral;
      r.rate += up.rate - down.rate;
      r.rate2 += up.rate2 - down.rate2;
    }
    return r;
  }
  static Ramp smoothstep(double t, double start, double T) {
    Ramp r;
    const double u = (t - start) / T;
    if (u <= 0.0) return r;
    if (u >= 1.0) {
      r.value = 1.0;
      r.integral = T * 0.5 + (t - start - T);  // integral of the smoothstep over [0, 1] is 1/2
      return r;
    }
    const double u2 = u * u, u3 = u2 * u;
    r.value = u3 * (10 - 15 * u + 6 * u2);
    r.integral = T * u2 * u2 * (2.5 - 3 * u + u2);
    r.rate = 30 * u2 * (1 - u) * (1 - u) / T;
    r.rate2 = 60 * u * (1 - u) * (1 - 2 * u) / (T * T);
    return r;
  }

  /// f(t) = A sin(2 pi hz t + phase) * ramp(t), with exact first and second derivatives.
  struct Wave {
    double f = 0, df = 0, ddf = 0;
  };
  static Wave wave(double A, double hz, double phase, double t, const Ramp& g) {
    Wave w;
    if (A == 0.0 || (g.value == 0.0 && g.rate == 0.0 && g.rate2 == 0.0)) return w;  // no -0
    const double om = 2 * 3.14159265358979323846 * hz;
    const double sn = A * std::sin(om * t + phase), cs = A * std::cos(om * t + phase);
    w.f = sn * g.value;
    w.df = om * cs * g.value + sn * g.rate;
    w.ddf = -om * om * sn * g.value + 2 * om * cs * g.rate + sn * g.rate2;
    return w;
  }

  void curve(double s, Eigen::Vector2d& c, Eigen::Vector2d& c1, Eigen::Vector2d& c2) const {
    using P = TrajectorySettings::Path;
    const double a = s_.a, b = s_.b;
    switch (s_.path) {
      case P::kFixed:
        c.setZero();
        c1 = Eigen::Vector2d(1, 0);  // tangent only fixes the (zero) heading
        c2.setZero();
        return;
      case P::kEllipse: {
        const double r = 0.5 * (a + b), x = s / r;
        c = Eigen::Vector2d(a * std::sin(x), b * (1 - std::cos(x)));
        c1 = Eigen::Vector2d(a / r * std::cos(x), b / r * std::sin(x));
        c2 = Eigen::Vector2d(-a / (r * r) * std::sin(x), b / (r * r) * std::cos(x));
        return;
      }
      case P::kWeave:
        c = Eigen::Vector2d(s, a * (1 - std::cos(b * s)));
        c1 = Eigen::Vector2d(1, a * b * std::sin(b * s));
        c2 = Eigen::Vector2d(0, a * b * b * std::cos(b * s));
        return;
      case P::kLissajous: {
        const double x = s / a;
        c = Eigen::Vector2d(b * (1 - std::cos(2 * x)), a * std::sin(x));
        c1 = Eigen::Vector2d(2 * b / a * std::sin(2 * x), std::cos(x));
        c2 = Eigen::Vector2d(4 * b / (a * a) * std::cos(2 * x), -std::sin(x) / a);
        return;
      }
    }
  }

  TrajectorySettings s_;
};

}  // namespace dlivo::sim
