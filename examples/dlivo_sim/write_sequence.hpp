// Writes a synthetic sequence folder (calib.yaml, imu0/, lidar0/, cam0/) with exact ground
// truth in gt/; shared by dlivo_sim and dlivo_run's built-in sequence.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <dlivo/io/csv.hpp>
#include <dlivo/io/labels.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/io/png.hpp>
#include <dlivo/io/sequence.hpp>
#include <dlivo/io/tum.hpp>
#include <dlivo/sim.hpp>
#include <dlivo/sim/faults.hpp>

#include "dlivo_sim/scene_json.hpp"

namespace dlivo_sim {

namespace fs = std::filesystem;

inline void write_imu_states(const fs::path& path,
                             const std::vector<dlivo::sim::ImuState>& states) {
  std::ofstream out(path);
  DLIVO_ENSURE(out.good(), path.string() + ": cannot open for writing");
  out << "#timestamp [ns],p_x,p_y,p_z,q_x,q_y,q_z,q_w,v_x,v_y,v_z,bg_x,bg_y,bg_z,ba_x,ba_y,ba_z\n";
  char line[512];
  for (const auto& s : states) {
    std::snprintf(line, sizeof line,
                  "%lld,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,"
                  "%.12g,%.12g,%.12g,%.12g\n",
                  static_cast<long long>(s.stamp_ns), s.p.x(), s.p.y(), s.p.z(), s.q.x(), s.q.y(),
                  s.q.z(), s.q.w(), s.v.x(), s.v.y(), s.v.z(), s.bg.x(), s.bg.y(), s.bg.z(),
                  s.ba.x(), s.ba.y(), s.ba.z());
    out << line;
  }
  DLIVO_ENSURE(out.good(), path.string() + ": write failed");
}

inline std::vector<dlivo::StampedPose> imu_rate_poses(
    const std::vector<dlivo::sim::ImuState>& states) {
  std::vector<dlivo::StampedPose> poses;
  poses.reserve(states.size());
  for (const auto& s : states) poses.push_back({s.stamp_ns, s.q, s.p});
  return poses;
}

/// Generates the sequence of `spec` into `out_dir`, with the sensor faults of `fault` in the
/// recorded streams (gt/ keeps the clean truth of every scan); returns the one-line summary.
inline std::string write_sequence(const dlivo::sim::SequenceSpec& spec, const fs::path& out_dir,
                                  const dlivo::sim::FaultSpec& fault = {}) {
  DLIVO_ENSURE(fault.ordered(), "write_sequence: a sequence folder needs increasing stamps");
  const auto start = std::chrono::steady_clock::now();
  dlivo::sim::Generator gen(spec);
  dlivo::io::SequenceWriter writer(out_dir, gen.calibration());
  const fs::path gt = writer.gt_folder();
  fs::create_directories(gt / "instances");
  if (gen.has_camera()) fs::create_directories(gt / "cam0_instances");

  const auto& imu = gen.imu();
  const std::vector<dlivo::ImuSample> recorded =
      dlivo::sim::faulty_imu(imu.noisy, spec.t0_ns, fault);
  std::size_t imu_next = 0;
  auto add_imu_until = [&](dlivo::TimeNs stamp) {
    while (imu_next < recorded.size() && recorded[imu_next].stamp_ns <= stamp)
      writer.add_imu(recorded[imu_next++]);
  };

  // The reference maps hold what the sensor measured (noisy returns placed with the true pose
  // at their own time), as a static reference map recorded by the same sensor would: the
  // voxel metrics (SRR / RNR) then score the dynamic filtering, not the sensor's range noise.
  // The noiseless surface hits are kept too, in *_clean.pcd.
  dlivo::sim::PointUnion static_points(0.01), dynamic_points(0.01);
  dlivo::sim::PointUnion static_clean(0.01), dynamic_clean(0.01);
  const Eigen::Isometry3d T_imu_lidar = gen.calibration().lidar.T_imu_lidar;
  dlivo::sim::SimScan scan;
  dlivo::Image image, instance_image;
  std::vector<std::uint8_t> instances;
  // The image of scan k, and beside it in gt/cam0_instances/<stamp>.png what each pixel
  // shows: 0 static scene or nothing, else the mover's index + 1 (what dlivo_eval scores the
  // colours of a map by).
  auto add_image = [&](int k) {
    gen.image(k, image, &instances);
    writer.add_image(image);
    instance_image.stamp_ns = image.stamp_ns;
    instance_image.width = image.width;
    instance_image.height = image.height;
    instance_image.channels = 1;
    instance_image.data = instances;
    dlivo::io::write_png(gt / "cam0_instances" / (std::to_string(image.stamp_ns) + ".png"),
                         instance_image);
  };
  std::vector<dlivo::StampedPose> poses;
  std::size_t total_points = 0, dynamic = 0;
  const int n = gen.scan_count();
  for (int k = 0; k < n; ++k) {
    gen.scan(k, scan);
    add_imu_until(scan.scan.end_ns);
    const double t_scan = gen.seconds_of(scan.scan.start_ns);
    if (fault.lidar_dropout.contains(t_scan)) {  // nothing recorded; the truth pose stays
      if (gen.has_camera() && dlivo::sim::keeps_image(fault, gen.seconds_of(scan.scan.end_ns))) {
        add_image(k);
      }
      poses.push_back(gen.pose_at(scan.scan.end_ns));
      continue;
    }
    dlivo::sim::corrupt_scan(fault, t_scan, scan);
    writer.add_scan(scan.scan);
    const std::string name = std::to_string(scan.scan.start_ns) + ".bin";
    dlivo::io::write_labels(gt / "labels" / name, scan.labels);
    // Instances are not labels (values above 2): written raw, one byte per point.
    std::ofstream inst(gt / "instances" / name, std::ios::binary);
    inst.write(reinterpret_cast<const char*>(scan.instances.data()),
               static_cast<std::streamsize>(scan.instances.size()));
    DLIVO_ENSURE(inst.good(), (gt / "instances" / name).string() + ": write failed");
    for (std::size_t i = 0; i < scan.labels.size(); ++i) {
      const dlivo::LidarPoint& pt = scan.scan.points[i];
      if (!pt.p.allFinite()) continue;  // an injected bad point measured nothing
      const dlivo::TimeNs t = scan.scan.start_ns + dlivo::s_to_ns(pt.t);
      const Eigen::Vector3d p_w = gen.pose_at(t).isometry() * (T_imu_lidar * pt.p.cast<double>());
      (scan.labels[i] ? dynamic_points : static_points).add(p_w.cast<float>());
      (scan.labels[i] ? dynamic_clean : static_clean).add(scan.world_clean[i]);
    }
    total_points += scan.labels.size();
    for (auto l : scan.labels) dynamic += l;
    if (gen.has_camera() && dlivo::sim::keeps_image(fault, gen.seconds_of(scan.scan.end_ns))) {
      add_image(k);
    }
    poses.push_back(gen.pose_at(scan.scan.end_ns));
  }
  add_imu_until(imu.noisy.empty() ? 0 : imu.noisy.back().stamp_ns);
  writer.close();

  dlivo::io::write_tum(gt / "trajectory.tum", poses);
  dlivo::io::write_tum(gt / "trajectory_imu.tum", imu_rate_poses(imu.states));
  dlivo::io::write_imu_csv(gt / "imu_clean.csv", imu.clean);
  write_imu_states(gt / "imu_states.csv", imu.states);
  dlivo::io::write_pcd_xyz(gt / "static_points.pcd", static_points.points());
  dlivo::io::write_pcd_xyz(gt / "dynamic_points.pcd", dynamic_points.points());
  dlivo::io::write_pcd_xyz(gt / "static_points_clean.pcd", static_clean.points());
  dlivo::io::write_pcd_xyz(gt / "dynamic_points_clean.pcd", dynamic_clean.points());
  const double mean_points = n > 0 ? static_cast<double>(total_points) / n : 0.0;
  const double dyn_share = total_points > 0 ? static_cast<double>(dynamic) / total_points : 0.0;
  std::ofstream json(gt / "scene.json");
  json << dlivo_sim::scene_json(gen, mean_points, dyn_share).dump(1) << "\n";
  DLIVO_ENSURE(json.good(), (gt / "scene.json").string() + ": write failed");

  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char summary[512];
  std::snprintf(
      summary, sizeof summary,
      "dlivo_sim: %s/%s/%s %.1f s seed %llu: %d scans (%.0f points/scan, %.1f %% dynamic), %zu "
      "IMU, %d images, GT %zu static + %zu dynamic points -> %s in %.1f s",
      spec.scene.c_str(), spec.lidar.c_str(), spec.motion.c_str(), spec.seconds,
      static_cast<unsigned long long>(spec.seed), n, mean_points, 100.0 * dyn_share,
      recorded.size(), gen.has_camera() ? n : 0, static_points.size(), dynamic_points.size(),
      out_dir.string().c_str(), secs);
  return summary;
}

}  // namespace dlivo_sim
