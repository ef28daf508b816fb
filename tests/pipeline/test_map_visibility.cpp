// The output map's visibility filter in the composed pipeline: on a fixed sensor's office
// sequence with pedestrians, waiting for later scans removes most of the mover points the
// detector let into the map, and takes no static structure with them.
#include <doctest/doctest.h>
#include <dlivo/eval/voxel_metrics.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/generator.hpp>
#include <dlivo/sim/point_union.hpp>

#include <vector>

namespace {

struct MapScore {
  dlivo::eval::VoxelMetrics voxels;
  std::size_t seen_through = 0;  ///< points the filter took back
  std::size_t map_points = 0;
};

MapScore run_fixed_office(bool visibility) {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "fixed";
  spec.seconds = 4.0;
  spec.camera = false;
  spec.seed = 2;
  dlivo::sim::Generator gen(spec);
  std::vector<dlivo::StampedPose> poses;
  for (dlivo::TimeNs t = gen.spec().t0_ns; t <= gen.scan_end_ns(gen.scan_count() - 1);
       t += 5'000'000)
    poses.push_back(gen.pose_at(t));
  auto settings = dlivo::pipeline::default_settings_for(gen.calibration());
  settings.visibility.enabled = visibility;
  dlivo::pipeline::Pipeline<> pipeline(gen.calibration(), settings,
                                       dlivo::pipeline::KnownPoses(poses));
  dlivo::sim::PointUnion truth_static(0.01);
  std::vector<Eigen::Vector3f> map;
  MapScore out;
  auto collect = [&](const dlivo::pipeline::FrameResult& f) {
    for (const auto& p : f.new_map_points) map.push_back(p.p);
    out.seen_through += f.counts.map_seen_through;
  };
  // The reference holds the static returns as measured (placed with the true pose), as
  // dlivo_sim's gt/static_points.pcd does: the metrics then score the filtering, not the noise.
  const Eigen::Isometry3d T_imu_lidar = gen.calibration().lidar.T_imu_lidar;
  dlivo::sim::SimScan scan;
  for (int k = 0; k < gen.scan_count(); ++k) {
    gen.scan(k, scan);
    for (std::size_t i = 0; i < scan.labels.size(); ++i) {
      const dlivo::LidarPoint& pt = scan.scan.points[i];
      if (scan.labels[i] != 0 || !pt.p.allFinite()) continue;
      const dlivo::TimeNs t = scan.scan.start_ns + dlivo::s_to_ns(pt.t);
      truth_static.add(
          (gen.pose_at(t).isometry() * (T_imu_lidar * pt.p.cast<double>())).cast<float>());
    }
    collect(pipeline.process(scan.scan));
  }
  collect(pipeline.finish());
  dlivo::eval::VoxelMetricsSettings vs;
  vs.grid_offset = 0.25;  // the reference's planes sit on round coordinates
  out.voxels = dlivo::eval::voxel_metrics(truth_static.points(), map, vs);
  out.map_points = map.size();
  return out;
}

}  // namespace

TEST_CASE("map points that later scans see through are left out: movers go, structure stays") {
  const MapScore with = run_fixed_office(true);
  const MapScore without = run_fixed_office(false);
  MESSAGE("fixed office 4 s: RNR "
          << 100 * with.voxels.rnr << " % with the filter (" << with.seen_through
          << " points seen through), " << 100 * without.voxels.rnr << " % without; SRR "
          << 100 * with.voxels.srr << " % / " << 100 * without.voxels.srr << " %");
  CHECK(without.seen_through == 0);
  REQUIRE(with.seen_through > 100);
  CHECK(with.map_points + with.seen_through == doctest::Approx(without.map_points).epsilon(0.02));
  // Most of the mover residue goes; the static structure keeps its coverage.
  CHECK(with.voxels.rnr < 0.6 * without.voxels.rnr);
  CHECK(with.voxels.srr <= without.voxels.srr + 0.002);
}
