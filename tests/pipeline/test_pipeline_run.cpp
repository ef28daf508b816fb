// The composed pipeline on short generated sequences: with known poses the labels must find
// the movers and keep the static scene; with odometry the trajectory must follow the truth;
// the sensor traits pick the defaults; the LIO map takes pending points at once or late.
#include <doctest/doctest.h>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/generator.hpp>

#include <cmath>
#include <vector>

namespace {

struct LabelScore {
  std::size_t tp = 0, fp = 0, fn = 0, tn = 0, unknown = 0;
  double precision() const { return tp + fp ? double(tp) / double(tp + fp) : 0.0; }
  double recall() const { return tp + fn ? double(tp) / double(tp + fn) : 0.0; }
};

struct NoFrameHook {
  template <typename Pipeline, typename Frame>
  void operator()(const Pipeline&, const Frame&) const {}
};

/// Runs the pipeline over a generated sequence; labels are scored once all fates are known.
/// on_frame(pipeline, frame result) sees the pipeline after each scan.
template <typename Setup, typename OnFrame = NoFrameHook>
LabelScore run_sequence(const dlivo::sim::SequenceSpec& spec, Setup&& setup,
                        std::vector<dlivo::StampedPose>* estimated = nullptr,
                        std::vector<dlivo::StampedPose>* truth = nullptr, OnFrame&& on_frame = {}) {
  dlivo::sim::Generator gen(spec);
  auto pipeline = setup(gen);
  std::vector<std::vector<std::uint8_t>> labels, gt;
  const auto& imu = gen.imu().noisy;
  std::size_t next_imu = 0;
  dlivo::sim::SimScan sim_scan;
  for (int k = 0; k < gen.scan_count(); ++k) {
    gen.scan(k, sim_scan);
    while (next_imu < imu.size() && imu[next_imu].stamp_ns <= sim_scan.scan.end_ns)
      pipeline.add_imu(imu[next_imu++]);
    const auto& frame = pipeline.process(sim_scan.scan);
    on_frame(pipeline, frame);
    labels.push_back(frame.labels);
    gt.push_back(sim_scan.labels);
    for (const auto& late : frame.late_labels)
      labels[late.scan_id][late.input_index] = static_cast<std::uint8_t>(late.label);
    if (frame.has_pose && estimated) {
      estimated->push_back(frame.pose);
      truth->push_back(gen.pose_at(frame.end_ns));
    }
  }
  for (const auto& late : pipeline.finish().late_labels)
    labels[late.scan_id][late.input_index] = static_cast<std::uint8_t>(late.label);
  LabelScore score;
  for (std::size_t k = 0; k < labels.size(); ++k) {
    REQUIRE(labels[k].size() == gt[k].size());
    for (std::size_t i = 0; i < gt[k].size(); ++i) {
      const bool truth_dynamic = gt[k][i] == 1;
      if (labels[k][i] == 2) {
        ++score.unknown;
      } else if (labels[k][i] == 1) {
        truth_dynamic ? ++score.tp : ++score.fp;
      } else {
        truth_dynamic ? ++score.fn : ++score.tn;
      }
    }
  }
  return score;
}

std::vector<dlivo::StampedPose> true_poses(const dlivo::sim::Generator& gen) {
  std::vector<dlivo::StampedPose> poses;
  for (dlivo::TimeNs t = gen.spec().t0_ns; t <= gen.scan_end_ns(gen.scan_count() - 1);
       t += 5'000'000)
    poses.push_back(gen.pose_at(t));
  return poses;
}

}  // namespace

TEST_CASE("with known poses, movers seen by a fixed sensor are labelled dynamic") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "fixed";
  spec.seconds = 3.0;
  spec.camera = false;
  const LabelScore s = run_sequence(spec, [](dlivo::sim::Generator& gen) {
    return dlivo::pipeline::Pipeline<>(gen.calibration(),
                                       dlivo::pipeline::default_settings_for(gen.calibration()),
                                       dlivo::pipeline::KnownPoses(true_poses(gen)));
  });
  MESSAGE("precision " << s.precision() << " recall " << s.recall() << " unknown " << s.unknown);
  REQUIRE(s.tp + s.fn > 1000);  // the scene has movers in view
  CHECK(s.precision() > 0.8);
  CHECK(s.recall() > 0.55);  // the first second has no history to judge by
}

TEST_CASE("with dynamic detection off, every valid point is static") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "fixed";
  spec.seconds = 1.0;
  spec.camera = false;
  const LabelScore s = run_sequence(spec, [](dlivo::sim::Generator& gen) {
    auto settings = dlivo::pipeline::default_settings_for(gen.calibration());
    settings.dynamic = false;
    return dlivo::pipeline::Pipeline<>(gen.calibration(), settings,
                                       dlivo::pipeline::KnownPoses(true_poses(gen)));
  });
  CHECK(s.tp + s.fp == 0);
  CHECK(s.tn > 10000);
}

TEST_CASE("with odometry, a short handheld walk follows the true trajectory") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "walk";
  spec.seconds = 4.0;
  spec.camera = false;
  std::vector<dlivo::StampedPose> est, truth;
  run_sequence(
      spec,
      [](dlivo::sim::Generator& gen) {
        return dlivo::pipeline::Pipeline<>(
            gen.calibration(), dlivo::pipeline::default_settings_for(gen.calibration()));
      },
      &est, &truth);
  REQUIRE(est.size() > 30);
  // Both trajectories start at the same pose (the world frame is the first body frame up to
  // yaw): compare positions directly; the bound fails if the filter is broken.
  double sq = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) sq += (est[i].p - truth[i].p).squaredNorm();
  const double rmse = std::sqrt(sq / static_cast<double>(est.size()));
  MESSAGE("position RMSE " << rmse << " m over " << est.size() << " scans");
  CHECK(rmse < 0.10);
}

TEST_CASE("sensor traits set the detector's defaults") {
  const auto os1 = dlivo::pipeline::default_settings<dlivo::sensors::Os1_32>();
  const auto mid = dlivo::pipeline::default_settings<dlivo::sensors::Mid360>();
  const auto avia = dlivo::pipeline::default_settings<dlivo::sensors::Avia>();
  CHECK(os1.detector.st_normal.repeating_pattern);
  CHECK_FALSE(mid.detector.st_normal.repeating_pattern);
  CHECK_FALSE(avia.detector.st_normal.repeating_pattern);
  CHECK(os1.detector.short_term.voxel_size ==
        doctest::Approx(dlivo::dynamic::ShortTermMapSettings{}.voxel_size));  // no override
  CHECK(mid.detector.short_term.voxel_size ==
        doctest::Approx(dlivo::sensors::Mid360::kShortTermVoxel));
  CHECK(mid.detector.short_term.voxel_size != doctest::Approx(os1.detector.short_term.voxel_size));
  CHECK(os1.lio_uses_pending);
  CHECK(os1.visibility.near_dynamic_cell == 0.0);  // every new map point waits
  CHECK(mid.visibility.near_dynamic_cell == doctest::Approx(1.0));
  CHECK(avia.visibility.near_dynamic_cell == doctest::Approx(1.0));
  CHECK(os1.detector.memory.grow_steps > 0);  // the memory's growth: repeating patterns only
  CHECK(mid.detector.memory.grow_steps == 0);
  CHECK(avia.detector.memory.grow_steps == 0);
  CHECK(os1.lio_maps_pending);  // pending points enter the LIO map at once: repeating only
  CHECK_FALSE(mid.lio_maps_pending);
  CHECK_FALSE(avia.lio_maps_pending);
}

TEST_CASE("the LIO map takes pending points at once, or only once they are released static") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "walk";
  spec.seconds = 2.0;
  spec.camera = false;
  // The LIO map's points after each frame.
  auto run = [&](bool maps_pending) {
    std::vector<std::size_t> map_points;
    run_sequence(
        spec,
        [&](dlivo::sim::Generator& gen) {
          auto settings = dlivo::pipeline::default_settings_for(gen.calibration());
          REQUIRE(settings.lio_maps_pending);  // the OS1-32 default
          settings.lio_maps_pending = maps_pending;
          return dlivo::pipeline::Pipeline<>(gen.calibration(), settings);
        },
        nullptr, nullptr,
        [&](const auto& pipeline, const auto&) {
          map_points.push_back(pipeline.estimator()->map().num_points());
        });
    return map_points;
  };
  const std::vector<std::size_t> early = run(true), late = run(false);
  REQUIRE(early.size() == late.size());
  auto first_map = [](const std::vector<std::size_t>& m) {
    std::size_t k = 0;
    while (k < m.size() && m[k] == 0) ++k;
    return k;
  };
  MESSAGE("first LIO map at scan " << first_map(early) << " (pending points mapped at once), "
                                   << first_map(late) << " (mapped when released)");
  // The first sweeps decide nothing (fewer than three temporal bins): mapped at once, the
  // map starts with the first scan; otherwise it waits for a scan with decided points.
  CHECK(first_map(early) < first_map(late));
  CHECK(first_map(late) < early.size());
  // The same scene either way, but released points are not mapped a second time: the early
  // map ends smaller (0.93 of the late one on this walk; inserting the released points again
  // takes it to 1.01).
  const double ratio = static_cast<double>(early.back()) / static_cast<double>(late.back());
  MESSAGE("LIO map points at the end: " << early.back() << " against " << late.back());
  CHECK(ratio > 0.85);
  CHECK(ratio < 0.98);
}
