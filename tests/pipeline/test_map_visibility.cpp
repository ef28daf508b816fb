// The output map's visibility filter in the composed pipeline: on a fixed sensor's office
// sequence with pedestrians, waiting for later scans removes most of the mover points the
// detector let into the map, takes no static structure with them, and relabels them dynamic;
// dynamic points that later scans see again in place are relabelled static.
#include <doctest/doctest.h>
#include <dlivo/eval/voxel_metrics.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/generator.hpp>
#include <dlivo/sim/point_union.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace {

struct MapScore {
  dlivo::eval::VoxelMetrics voxels;
  std::size_t seen_through = 0;  ///< points the filter took back
  std::size_t map_points = 0;
  std::size_t relabelled = 0;            ///< late labels turning a static point dynamic
  std::size_t relabelled_movers = 0;     ///< of those, points of a mover in the ground truth
  std::size_t relabel_errors = 0;        ///< late dynamic labels of points not labelled static
  std::size_t seen_again = 0;            ///< FrameCounts::seen_again, summed
  std::size_t relabelled_static = 0;     ///< late labels turning a dynamic point static
  std::size_t relabelled_structure = 0;  ///< of those, static points in the ground truth
  double f1 = 0.0;                       ///< of the final dynamic labels against the truth
};

/// F1 of the dynamic label (1) against the truth (non-zero: a mover's point).
double dynamic_f1(const std::vector<std::vector<std::uint8_t>>& labels,
                  const std::vector<std::vector<std::uint8_t>>& truth) {
  double tp = 0, fp = 0, fn = 0;
  for (std::size_t k = 0; k < labels.size(); ++k)
    for (std::size_t i = 0; i < labels[k].size(); ++i) {
      const bool dynamic = labels[k][i] == 1, mover = truth[k][i] != 0;
      tp += dynamic && mover;
      fp += dynamic && !mover;
      fn += !dynamic && mover;
    }
  return 2 * tp / (2 * tp + fp + fn);
}

/// `near_dynamic_cell` / `near_pending`: the narrower waiting rule (0: every new point waits).
MapScore run_fixed_office(bool visibility, double near_dynamic_cell = 0.0,
                          bool near_pending = false, bool seen_again = true) {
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
  settings.visibility.near_dynamic_cell = near_dynamic_cell;
  settings.visibility.near_pending = near_pending;
  settings.seen_again.enabled = seen_again;
  dlivo::pipeline::Pipeline<> pipeline(gen.calibration(), settings,
                                       dlivo::pipeline::KnownPoses(poses));
  dlivo::sim::PointUnion truth_static(0.01);
  std::vector<Eigen::Vector3f> map;
  MapScore out;
  std::vector<std::vector<std::uint8_t>> labels, truth;
  auto collect = [&](const dlivo::pipeline::FrameResult& f) {
    for (const auto& p : f.new_map_points) map.push_back(p.p);
    out.seen_through += f.counts.map_seen_through;
    out.seen_again += f.counts.seen_again;
    // The queue's late fates come first; a seen-through point is one labelled static.
    for (const auto& late : f.late_labels) {
      std::uint8_t& label = labels.at(late.scan_id).at(late.input_index);
      if (late.label == dlivo::PointLabel::kDynamic && label == 0) {
        ++out.relabelled;
        out.relabelled_movers += truth[late.scan_id][late.input_index] != 0;
      } else if (late.label == dlivo::PointLabel::kDynamic && label != 2) {
        ++out.relabel_errors;
      } else if (late.label == dlivo::PointLabel::kStatic && label == 1) {
        ++out.relabelled_static;
        out.relabelled_structure += truth[late.scan_id][late.input_index] == 0;
      }
      label = static_cast<std::uint8_t>(late.label);
    }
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
    truth.push_back(scan.labels);
    const dlivo::pipeline::FrameResult& frame = pipeline.process(scan.scan);
    labels.push_back(frame.labels);
    collect(frame);
  }
  collect(pipeline.finish());
  dlivo::eval::VoxelMetricsSettings vs;
  vs.grid_offset = 0.25;  // the reference's planes sit on round coordinates
  out.voxels = dlivo::eval::voxel_metrics(truth_static.points(), map, vs);
  out.map_points = map.size();
  out.f1 = dynamic_f1(labels, truth);
  return out;
}

/// The default run (every filter on), shared by the tests below.
const MapScore& default_run() {
  static const MapScore score = run_fixed_office(true);
  return score;
}

}  // namespace

TEST_CASE("map points that later scans see through are left out: movers go, structure stays") {
  const MapScore& with = default_run();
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

TEST_CASE("a map point seen through later is relabelled dynamic in its own scan's labels") {
  const MapScore& with = default_run();
  MESSAGE("fixed office 4 s: " << with.relabelled << " static points relabelled dynamic, "
                               << with.relabelled_movers << " of them on a mover");
  REQUIRE(with.seen_through > 100);
  // Every point taken back from the map, and no other, turns dynamic in its scan's labels.
  CHECK(with.relabelled == with.seen_through);
  CHECK(with.relabel_errors == 0);
  // They are the movers the detector let through, not structure.
  CHECK(with.relabelled_movers >= 0.9 * static_cast<double>(with.relabelled));
}

TEST_CASE("the narrower waiting rule tests only points near movers; near_pending widens it") {
  const MapScore& every = default_run();
  const MapScore near_dynamic = run_fixed_office(true, 1.0);
  const MapScore near_both = run_fixed_office(true, 1.0, true);
  MESSAGE("fixed office 4 s, points seen through: "
          << every.seen_through << " (every point waits), " << near_dynamic.seen_through
          << " (near dynamic points), " << near_both.seen_through
          << " (near dynamic or pending points)");
  // Points far from this frame's movers no longer wait, so fewer are caught; waiting near
  // undecided points too catches some of those back.
  CHECK(near_dynamic.seen_through > 0);
  CHECK(near_dynamic.seen_through < every.seen_through);
  CHECK(near_both.seen_through > near_dynamic.seen_through);
  CHECK(near_both.seen_through <= every.seen_through);
}

TEST_CASE("a dynamic point that later scans see again in place is relabelled static") {
  const MapScore& with = default_run();
  const MapScore without = run_fixed_office(true, 0.0, false, false);
  MESSAGE("fixed office 4 s: " << with.relabelled_static << " dynamic points relabelled static, "
                               << with.relabelled_structure << " of them structure; dynamic F1 "
                               << with.f1 << " (" << without.f1 << " without)");
  CHECK(without.seen_again == 0);
  CHECK(without.relabelled_static == 0);
  REQUIRE(with.seen_again > 100);
  // The late labels are exactly the counted ones, and most are structure (80 % here; the
  // others are mover points on the surface a later static return finds in their place, such
  // as a foot on the floor, or that the detector labels static in the next scans too).
  CHECK(with.relabelled_static == with.seen_again);
  CHECK(with.relabelled_structure >= 0.75 * static_cast<double>(with.relabelled_static));
  CHECK(with.f1 > without.f1);
  // Labels only: the maps are the same.
  CHECK(with.map_points == without.map_points);
  CHECK(with.seen_through == without.seen_through);
}

TEST_CASE("a seen-again rule that needs no sighting is refused, not quietly raised to one") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "fixed";
  spec.seconds = 1.0;
  spec.camera = false;
  dlivo::sim::Generator gen(spec);
  auto settings = dlivo::pipeline::default_settings_for(gen.calibration());
  settings.seen_again.min_seen = 0;
  try {
    dlivo::pipeline::Pipeline<> pipeline(gen.calibration(), settings);
    FAIL("a pipeline with seen_again.min_seen = 0 was built");
  } catch (const dlivo::Error& e) {
    CHECK(std::string(e.what()).find("seen_again.min_seen") != std::string::npos);
  }
  settings.seen_again.min_seen = 1;
  CHECK_NOTHROW(dlivo::pipeline::Pipeline<>(gen.calibration(), settings));
}
