// The named scenes (office, corridor, poster_wall, street): static layout, textures, the
// pedestrians and cars that move in them, and the sensor path of each motion.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/sim/actors.hpp>
#include <dlivo/sim/detail/scene_builders.hpp>
#include <dlivo/sim/random.hpp>
#include <dlivo/sim/trajectory.hpp>
#include <dlivo/sim/world.hpp>

namespace dlivo::sim {

struct LayoutOptions {
  std::string scene = "office";  ///< office, corridor, poster_wall, street
  /// fixed, walk, drive (drive: street only); walk-rest (a walk that stops 2 s after the
  /// speed-up and stays at rest to the end), walk-spin (a walk with a sudden 90 degree turn in
  /// 0.3 s, peak 9.8 rad/s, 1.5 s after the speed-up) for robustness runs.
  std::string motion = "walk";
  double seconds = 10.0;   ///< sequence length [s]; movers and long scenes cover it
  std::uint64_t seed = 1;  ///< random seed of movers, noise and textures
  bool movers = true;      ///< pedestrians (and cars outdoors)
  bool crowd = false;      ///< extra pedestrians crossing close in front of the sensor
  /// a stream of pedestrians walking one way around the sensor, filling much of every scan
  bool dense_crowd = false;
};

/// A scene in the world frame (origin = body at t = 0, yaw 0 along +x, z up) with its movers
/// and the sensor trajectory.
struct Layout {
  World world;
  TrajectorySettings trajectory;
  double sensor_height = 1.3;  ///< body height above the floor at the start [m]
};

namespace detail {

/// Pedestrians crossing close in front of the sensor, in groups, spread over the sequence.
inline void add_crowd(Layout& out, const LayoutOptions& o, Rng& rng) {
  const Trajectory traj(out.trajectory);
  const int events = std::max(4, static_cast<int>(std::ceil(o.seconds / 0.8)));
  const double ground = -out.sensor_height;
  const double cruise =
      out.trajectory.path == TrajectorySettings::Path::kFixed ? 0.0 : out.trajectory.speed;
  for (int e = 0; e < events; ++e) {
    const double te = 0.5 + (o.seconds - 0.5) * (e + rng.uniform(0.2, 0.8)) / events;
    const TrajectoryState s = traj.at(te);
    Eigen::Vector2d ahead = s.R.col(0).head<2>();
    if (ahead.squaredNorm() < 1e-6) ahead = Eigen::Vector2d(1, 0);
    ahead.normalize();
    const Eigen::Vector2d side(-ahead.y(), ahead.x());
    const double dist = rng.uniform(1.0, 2.5) + 1.5 * cruise;
    const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const int group = rng.integer(2, 4);
    const double speed = rng.uniform(0.9, 1.6);
    for (int g = 0; g < group; ++g) {
      Mover m = make_pedestrian_body(rng, rng.uniform(1.6, 1.9));
      const Eigen::Vector2d c = s.p.head<2>() + (dist + 0.7 * g) * ahead;
      const double half = 6.0, lag = 0.4 * g;
      m.knot_t = {te - half / speed + lag, te + half / speed + lag};
      m.knot_xy = {c - sign * half * side, c + sign * half * side};
      m.ground_z = ground;
      m.finalize();
      out.world.movers.push_back(std::move(m));
    }
  }
}

/// A dense crowd (a concourse at rush hour): a stream of pedestrians walking one way, across
/// the start heading (within +-17 degrees), past and around the sensor for the whole sequence,
/// so that movers fill most of every scan and much of every image. Nobody walks through the
/// sensor: paths that come closer than `clearance` are drawn again.
inline void add_dense_crowd(Layout& out, const LayoutOptions& o, Rng& rng) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double rate = 30.0;      // pedestrians per second passing near the sensor
  constexpr double ring = 4.0;       // they pass within this distance of it [m]
  constexpr double half = 5.0;       // each walks 2 x half metres centred on that point
  constexpr double clearance = 0.8;  // closest approach to the sensor [m]
  const Trajectory traj(out.trajectory);
  const double ground = -out.sensor_height;
  const double flow_heading = (rng.uniform() < 0.5 ? 0.5 : -0.5) * kPi;
  const int count = std::max(1, static_cast<int>(std::ceil(o.seconds * rate)));
  for (int i = 0; i < count; ++i) {
    for (int attempt = 0; attempt < 32; ++attempt) {
      const double te = o.seconds * (i + rng.uniform()) / count;
      const double r = std::sqrt(rng.uniform(clearance * clearance, ring * ring));  // area-uniform
      const double a = rng.uniform(0.0, 2 * kPi);
      const double h = flow_heading + rng.uniform(-0.3, 0.3);
      const double speed = rng.uniform(1.0, 1.5);
      const Eigen::Vector2d c =
          traj.at(te).p.head<2>() + r * Eigen::Vector2d(std::cos(a), std::sin(a));
      const Eigen::Vector2d dir(std::cos(h), std::sin(h));
      const double t0 = te - half / speed, t1 = te + half / speed;
      bool clear = true;
      for (double t = std::max(0.0, t0); t <= std::min(o.seconds, t1) && clear; t += 0.05) {
        const Eigen::Vector2d xy = c + (t - te) * speed * dir;
        clear = (xy - traj.at(t).p.head<2>()).norm() >= clearance;
      }
      if (!clear) continue;
      Mover m = make_pedestrian_body(rng, rng.uniform(1.55, 1.9));
      m.knot_t = {t0, t1};
      m.knot_xy = {c - half * dir, c + half * dir};
      m.ground_z = ground;
      m.finalize();
      out.world.movers.push_back(std::move(m));
      break;
    }
  }
}

inline void walk_settings(TrajectorySettings& t, Rng& rng) {
  t.rest = 1.2;
  t.ramp = 1.0;
  t.speed = rng.uniform(1.0, 1.2);
  t.bob_amplitude = 0.02;
  t.bob_hz = 1.8;
  t.wiggle_amplitude = 0.05;
  t.wiggle_phase = rng.uniform(0, 6.283185307179586);
  t.roll0 = rng.uniform(-0.02, 0.02);
  t.pitch0 = rng.uniform(-0.02, 0.02);
}

}  // namespace detail

/// Build the layout of `o.scene` for `o.motion`; fully determined by the options.
inline Layout make_layout(const LayoutOptions& o) {
  DLIVO_ENSURE(o.seconds > 0.0, "layout: seconds must be positive");
  const bool walk = o.motion == "walk" || o.motion == "walk-rest" || o.motion == "walk-spin";
  DLIVO_ENSURE(
      walk || o.motion == "fixed" || o.motion == "drive",
      "layout: unknown motion '" + o.motion + "' (fixed, walk, walk-rest, walk-spin, drive)");
  DLIVO_ENSURE(o.motion != "drive" || o.scene == "street",
               "layout: motion drive needs scene street (indoor scenes have no road)");
  Rng rng(o.seed, stream::kScene);
  Rng mover_rng(o.seed, stream::kMovers);
  Layout out;
  detail::SceneFrame frame;  // scene-frame start of the sensor and patrol routes
  TrajectorySettings& t = out.trajectory;
  if (walk) detail::walk_settings(t, rng);
  if (o.motion == "fixed") {
    t.roll0 = rng.uniform(-0.02, 0.02);
    t.pitch0 = rng.uniform(-0.02, 0.02);
  }
  const double travel = (o.motion == "drive" ? 9.0 : 1.3) * o.seconds;  // upper bound [m]
  if (o.scene == "office") {
    frame = detail::build_office(out.world.scene, rng);
    if (walk) {
      t.path = TrajectorySettings::Path::kEllipse;
      t.a = 3.5;
      t.b = 2.5;
    }
  } else if (o.scene == "corridor") {
    frame = detail::build_corridor(out.world.scene, rng, travel);
    if (walk) {
      t.path = TrajectorySettings::Path::kWeave;
      t.a = 0.15;
      t.b = 2 * 3.14159265358979323846 / 12.0;
      frame.start.y() -= 0.15;  // centre the weave on the corridor axis
    }
  } else if (o.scene == "poster_wall") {
    frame = detail::build_poster_wall(out.world.scene, rng);
    if (walk) {
      t.path = TrajectorySettings::Path::kLissajous;
      t.a = 2.0;
      t.b = 0.4;
      t.heading_follows_path = false;  // keep facing the wall while stepping sideways
      t.speed = 1.2;                   // path parameter rate; the mean speed is ~0.85 m/s
    }
  } else if (o.scene == "street") {
    frame = detail::build_street(out.world.scene, rng, travel);
    if (walk) {
      t.path = TrajectorySettings::Path::kWeave;
      t.a = 0.2;
      t.b = 2 * 3.14159265358979323846 / 15.0;
      frame.start = frame.sidewalk_start;
    } else if (o.motion == "drive") {
      t.path = TrajectorySettings::Path::kWeave;
      t.a = 0.4;
      t.b = 2 * 3.14159265358979323846 / 80.0;
      t.speed = rng.uniform(6.0, 9.0);
      t.rest = 1.0;
      t.ramp = 2.5;
      t.wiggle_amplitude = 0.01;
      t.wiggle_hz = 0.8;
      frame.start = frame.road_start;
      frame.height = 1.9;  // roof mount
      frame.ground = 0.0;
    }
  } else {
    DLIVO_ENSURE(false,
                 "layout: unknown scene '" + o.scene + "' (office, corridor, poster_wall, street)");
  }
  if (o.motion == "walk-rest") {
    t.pause_at = t.rest + t.ramp + 2.0;
    t.pause_duration = 2.0 * o.seconds;  // to the end of the sequence
  }
  if (o.motion == "walk-spin") {
    t.spin_at = t.rest + t.ramp + 1.5;
    t.spin_duration = 0.3;
    t.spin_angle = 0.5 * 3.14159265358979323846;
  }
  out.sensor_height = frame.height - frame.ground;
  if (o.movers) detail::add_scene_movers(out.world.movers, frame, o.seconds, mover_rng);

  // Move everything so the world origin is the body at t = 0 (its yaw is 0 by construction).
  const Eigen::Vector3d origin(frame.start.x(), frame.start.y(), frame.height);
  out.world.scene.translate(-origin);
  for (Mover& m : out.world.movers) {
    for (auto& xy : m.knot_xy) xy -= origin.head<2>();
    m.ground_z -= origin.z();
  }
  if (o.movers && o.crowd) detail::add_crowd(out, o, mover_rng);
  if (o.movers && o.dense_crowd) detail::add_dense_crowd(out, o, mover_rng);
  out.world.scene.finalize();
  return out;
}

}  // namespace dlivo::sim
