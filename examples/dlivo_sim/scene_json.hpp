// gt/scene.json of a synthetic sequence: the spec, the conventions, the rig, the trajectory
// settings, every static primitive and mover, and summary statistics.
#pragma once

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <string>

#include <dlivo/sim/generator.hpp>

namespace dlivo_sim {

inline const char* kConventions =
    "world W: gravity-aligned, z up, gravity = (0, 0, -g). The origin is the body position at "
    "t = 0 and the body yaw at t = 0 is zero (roll/pitch need not be). body B: the IMU frame, x "
    "forward, y left, z up; GT poses are T_WB. LiDAR L: p_B = T_imu_lidar * p_L. camera C: "
    "optical frame (x right, y down, z forward), p_B = T_imu_cam * p_C. IMU: w_RS_S = angular "
    "velocity of B w.r.t. W in B; a_RS_S = specific force R_WB^T (a_W - g_W), so a level sensor "
    "at rest reads +g on z. time: integer nanoseconds from t0_ns; LiDAR scan k covers "
    "[t0 + k*100 ms, t0 + (k+1)*100 ms); the camera frame and GT pose of scan k are at its end. "
    "PCD field t = seconds since the scan start. labels/<scan start>.bin: uint8 per point, 0 "
    "static, 1 dynamic (on a mover); instances/<scan start>.bin: 0 static, mover index + 1. "
    "static_points.pcd / dynamic_points.pcd: noiseless hits in W at their own time, the first "
    "per 1 cm voxel of their float coordinates.";

inline nlohmann::json to_json(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}
inline nlohmann::json to_json(const Eigen::Vector3f& v) {
  return {v.x(), v.y(), v.z()};
}
inline nlohmann::json to_json(const Eigen::Isometry3d& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return rows;
}

inline nlohmann::json texture_json(const dlivo::sim::Texture& t) {
  static const char* kinds[] = {"solid", "checker", "stripes", "tiles", "noise", "posters"};
  return {{"kind", kinds[static_cast<int>(t.kind)]},
          {"c0", to_json(t.c0)},
          {"c1", to_json(t.c1)},
          {"scale", t.scale},
          {"seed", t.seed},
          {"axis", t.axis}};
}

inline nlohmann::json shape_json(const dlivo::sim::Shape& s) {
  return {{"type", s.type == dlivo::sim::Shape::Type::kBox ? "box" : "cylinder_z"},
          {"lo", to_json(s.lo)},
          {"hi", to_json(s.hi)}};
}

inline nlohmann::json scene_json(const dlivo::sim::Generator& gen, double mean_points,
                                 double dynamic_fraction) {
  using nlohmann::json;
  const auto& spec = gen.spec();
  const auto& calib = gen.calibration();
  const auto& ts = gen.trajectory().settings();
  static const char* paths[] = {"fixed", "ellipse", "weave", "lissajous"};
  static const char* tags[] = {"floor", "ceiling", "wall", "object"};
  json j;
  j["scene"] = spec.scene;
  j["lidar"] = spec.lidar;
  j["motion"] = spec.motion;
  j["seconds"] = spec.seconds;
  j["seed"] = spec.seed;
  j["dynamic"] = spec.movers;
  j["crowd"] = spec.crowd;
  j["dense_crowd"] = spec.dense_crowd;
  j["t0_ns"] = spec.t0_ns;
  j["n_scans"] = gen.scan_count();
  j["gt_voxel"] = 0.01;
  j["conventions"] = kConventions;
  j["trajectory"] = {{"path", paths[static_cast<int>(ts.path)]},
                     {"a", ts.a},
                     {"b", ts.b},
                     {"heading_follows_path", ts.heading_follows_path},
                     {"speed", ts.speed},
                     {"rest", ts.rest},
                     {"ramp", ts.ramp},
                     {"roll0", ts.roll0},
                     {"pitch0", ts.pitch0},
                     {"bob_amplitude", ts.bob_amplitude},
                     {"bob_hz", ts.bob_hz},
                     {"wiggle_amplitude", ts.wiggle_amplitude},
                     {"wiggle_hz", ts.wiggle_hz},
                     {"wiggle_phase", ts.wiggle_phase},
                     {"sensor_height", gen.layout().sensor_height}};
  j["T_imu_lidar"] = to_json(calib.lidar.T_imu_lidar);
  if (calib.camera) {
    const auto& c = *calib.camera;
    j["T_imu_cam"] = to_json(c.T_imu_cam);
    j["camera"] = {
        {"width", c.width}, {"height", c.height},        {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
        {"cy", c.cy},       {"distortion", c.distortion}};
  }
  j["imu"] = {{"rate_hz", calib.imu.rate_hz},
              {"gyro_noise", calib.imu.gyro_noise},
              {"accel_noise", calib.imu.accel_noise},
              {"gyro_bias_walk", calib.imu.gyro_bias_walk},
              {"accel_bias_walk", calib.imu.accel_bias_walk}};
  j["lidar_params"] = {{"min_range", calib.lidar.min_range},
                       {"max_range", calib.lidar.max_range},
                       {"sigma", gen.range_noise()},
                       {"rays_per_scan", gen.lidar().rays_per_scan()}};
  const auto& scene = gen.world().scene;
  json textures = json::array(), prims = json::array();
  for (const auto& t : scene.textures()) textures.push_back(texture_json(t));
  for (const auto& p : scene.primitives()) {
    json e = shape_json(p.shape);
    e["texture"] = p.texture;
    e["tag"] = tags[static_cast<int>(p.tag)];
    prims.push_back(e);
  }
  j["textures"] = textures;
  j["primitives"] = prims;
  json movers = json::array();
  for (const auto& m : gen.world().movers) {
    json parts = json::array();
    for (const auto& part : m.parts) {
      json e = shape_json(part.shape);
      e["texture"] = part.texture;
      e["rest"] = to_json(part.rest);
      e["pivot"] = to_json(part.pivot);
      e["swing"] = part.swing;
      parts.push_back(e);
    }
    json knots_xy = json::array();
    for (const auto& xy : m.knot_xy) knots_xy.push_back({xy.x(), xy.y()});
    json tex = json::array();
    for (const auto& t : m.textures) tex.push_back(texture_json(t));
    movers.push_back(
        {{"kind", m.kind == dlivo::sim::Mover::Kind::kPedestrian ? "pedestrian" : "car"},
         {"knots_t", m.knot_t},
         {"knots_xy", knots_xy},
         {"ground_z", m.ground_z},
         {"stride", m.stride},
         {"parts", parts},
         {"textures", tex}});
  }
  j["movers"] = movers;
  j["points_per_scan_mean"] = mean_points;
  j["dynamic_point_fraction"] = dynamic_fraction;
  return j;
}

}  // namespace dlivo_sim
