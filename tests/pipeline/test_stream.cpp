// The streaming front: data pushed out of order within the window gives exactly the frames of
// in-order feeding; data later than what was already processed is dropped and counted.
#include <doctest/doctest.h>
#include <dlivo/eval/ate.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/generator.hpp>

#include <algorithm>
#include <random>
#include <vector>

namespace {

using Pipe = dlivo::pipeline::Pipeline<>;

struct StreamRun {
  std::vector<dlivo::StampedPose> poses;
  std::vector<std::vector<std::uint8_t>> labels;
};

dlivo::sim::SequenceSpec stream_spec() {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "walk";
  spec.seconds = 1.5;
  spec.camera = true;
  spec.seed = 3;
  return spec;
}

void keep_frame(StreamRun& run, const dlivo::pipeline::FrameResult& f) {
  if (f.has_pose) run.poses.push_back(f.pose);
  run.labels.push_back(f.labels);
}

/// In-order reference: IMU and images up to each scan end, then the scan (as dlivo_run does).
StreamRun run_in_order(const dlivo::sim::Sequence& seq) {
  Pipe pipe(seq.calibration, dlivo::pipeline::default_settings_for(seq.calibration));
  StreamRun run;
  std::size_t next_imu = 0;
  for (std::size_t k = 0; k < seq.scans.size(); ++k) {
    const auto& scan = seq.scans[k].scan;
    while (next_imu < seq.imu.noisy.size() && seq.imu.noisy[next_imu].stamp_ns <= scan.end_ns)
      pipe.add_imu(seq.imu.noisy[next_imu++]);
    if (k < seq.images.size()) pipe.add_image(seq.images[k]);
    keep_frame(run, pipe.process(scan));
  }
  return run;
}

struct Arrival {
  dlivo::TimeNs at;  // when the host receives it
  int kind;          // 0 imu, 1 scan, 2 image
  std::size_t index;
};

/// Push every item of `seq` into the stream in the order of its arrival time, then flush.
template <typename OnFrame, typename OnLate>
void replay(dlivo::pipeline::Stream<Pipe>& stream, const dlivo::sim::Sequence& seq,
            std::vector<Arrival> arrivals, OnFrame&& on_frame, OnLate&& on_late) {
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const Arrival& a, const Arrival& b) { return a.at < b.at; });
  dlivo::LidarScan scan;
  dlivo::Image image;
  for (const Arrival& a : arrivals) {
    if (a.kind == 0) stream.push_imu(seq.imu.noisy[a.index], on_frame, on_late);
    if (a.kind == 1) {
      scan = seq.scans[a.index].scan;
      stream.push_scan(scan, on_frame, on_late);
    }
    if (a.kind == 2) {
      image = seq.images[a.index];
      stream.push_image(image, on_frame, on_late);
    }
  }
  stream.flush(on_frame);
}

}  // namespace

TEST_CASE("a stream with jittered, reordered arrivals gives the in-order frames exactly") {
  const dlivo::sim::Sequence seq = dlivo::sim::generate(stream_spec());
  REQUIRE(!seq.images.empty());
  const StreamRun reference = run_in_order(seq);
  REQUIRE(reference.poses.size() > 5);

  // Arrival times: IMU with up to 8 ms jitter (so samples swap places), scans 15 ms after
  // their end, images 30 ms after their stamp (the camera is the slowest link).
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> jitter_ms(0, 8);
  std::vector<Arrival> arrivals;
  for (std::size_t i = 0; i < seq.imu.noisy.size(); ++i)
    arrivals.push_back({seq.imu.noisy[i].stamp_ns + jitter_ms(rng) * 1'000'000, 0, i});
  for (std::size_t k = 0; k < seq.scans.size(); ++k)
    arrivals.push_back({seq.scans[k].scan.end_ns + 15'000'000, 1, k});
  for (std::size_t k = 0; k < seq.images.size(); ++k)
    arrivals.push_back({seq.images[k].stamp_ns + 30'000'000, 2, k});

  Pipe pipe(seq.calibration, dlivo::pipeline::default_settings_for(seq.calibration));
  dlivo::pipeline::StreamSettings settings;
  settings.reorder_window_ns = 60'000'000;
  dlivo::pipeline::Stream<Pipe> stream(pipe, settings);
  StreamRun streamed;
  int late = 0;
  auto on_frame = [&](const dlivo::pipeline::FrameResult& f) { keep_frame(streamed, f); };
  auto on_late = [&](dlivo::pipeline::StreamItem, dlivo::TimeNs) { ++late; };
  replay(stream, seq, arrivals, on_frame, on_late);

  CHECK(late == 0);
  CHECK(stream.stats().reordered > 0);  // the jitter really did reorder the IMU
  CHECK(stream.stats().frames_out == seq.scans.size());
  REQUIRE(streamed.poses.size() == reference.poses.size());
  for (std::size_t i = 0; i < reference.poses.size(); ++i) {
    CHECK(streamed.poses[i].stamp_ns == reference.poses[i].stamp_ns);
    CHECK((streamed.poses[i].p - reference.poses[i].p).norm() == doctest::Approx(0.0));
  }
  REQUIRE(streamed.labels.size() == reference.labels.size());
  for (std::size_t k = 0; k < reference.labels.size(); ++k)
    CHECK(streamed.labels[k] == reference.labels[k]);
}

TEST_CASE("data later than the processed time is dropped and reported, never fed") {
  const dlivo::sim::Sequence seq = dlivo::sim::generate(stream_spec());
  Pipe pipe(seq.calibration, dlivo::pipeline::default_settings_for(seq.calibration));
  dlivo::pipeline::Stream<Pipe> stream(pipe);
  std::vector<dlivo::pipeline::StreamItem> late;
  std::size_t frames = 0;
  auto on_frame = [&](const dlivo::pipeline::FrameResult&) { ++frames; };
  auto on_late = [&](dlivo::pipeline::StreamItem item, dlivo::TimeNs) { late.push_back(item); };
  // IMU (past the margin) and images up to the end of scan 1, then scans 0 and 1: both are
  // processed at once.
  const dlivo::TimeNs imu_until = seq.scans[1].scan.end_ns + 20'000'000;
  std::size_t i = 0;
  for (; i < seq.imu.noisy.size() && seq.imu.noisy[i].stamp_ns <= imu_until; ++i)
    stream.push_imu(seq.imu.noisy[i], on_frame, on_late);
  dlivo::Image image = seq.images[0];
  stream.push_image(image, on_frame, on_late);
  image = seq.images[1];
  stream.push_image(image, on_frame, on_late);
  dlivo::LidarScan scan = seq.scans[0].scan;
  stream.push_scan(scan, on_frame, on_late);
  scan = seq.scans[1].scan;
  stream.push_scan(scan, on_frame, on_late);
  CHECK(frames == 2);
  // Now a duplicate of scan 0, an IMU sample and an image from before the processed time.
  scan = seq.scans[0].scan;
  stream.push_scan(scan, on_frame, on_late);
  stream.push_imu(seq.imu.noisy[3], on_frame, on_late);
  image = seq.images[0];
  stream.push_image(image, on_frame, on_late);
  CHECK(frames == 2);
  REQUIRE(late.size() == 3);
  CHECK(late[0] == dlivo::pipeline::StreamItem::kScan);
  CHECK(late[1] == dlivo::pipeline::StreamItem::kImu);
  CHECK(late[2] == dlivo::pipeline::StreamItem::kImage);
  CHECK(stream.stats().late_scans == 1);
  CHECK(stream.stats().late_imu == 1);
  CHECK(stream.stats().late_images == 1);
}

TEST_CASE("a stalled IMU does not stall the map: the window releases the scan") {
  const dlivo::sim::Sequence seq = dlivo::sim::generate(stream_spec());
  Pipe pipe(seq.calibration, dlivo::pipeline::default_settings_for(seq.calibration));
  dlivo::pipeline::StreamSettings settings;
  settings.reorder_window_ns = 50'000'000;
  dlivo::pipeline::Stream<Pipe> stream(pipe, settings);
  std::size_t frames = 0;
  auto on_frame = [&](const dlivo::pipeline::FrameResult&) { ++frames; };
  auto on_late = [](dlivo::pipeline::StreamItem, dlivo::TimeNs) {};
  // IMU only up to the middle of scan 0; then image and scan 0, image and scan 1 arrive.
  dlivo::Image image = seq.images[0];
  stream.push_image(image, on_frame, on_late);
  for (std::size_t i = 0; i < seq.imu.noisy.size() &&
                          seq.imu.noisy[i].stamp_ns <= seq.scans[0].scan.start_ns + 50'000'000;
       ++i)
    stream.push_imu(seq.imu.noisy[i], on_frame, on_late);
  dlivo::LidarScan scan = seq.scans[0].scan;
  stream.push_scan(scan, on_frame, on_late);
  CHECK(frames == 0);  // waiting for the IMU to cover its end
  image = seq.images[1];
  stream.push_image(image, on_frame, on_late);
  scan = seq.scans[1].scan;
  stream.push_scan(scan, on_frame, on_late);
  CHECK(frames == 1);  // data 100 ms newer than its end arrived: scan 0 is past the window
  stream.flush(on_frame);
  CHECK(frames == 2);
}

TEST_CASE("in a LiDAR dropout the stream hands each image over among the IMU samples") {
  dlivo::sim::SequenceSpec spec = stream_spec();
  spec.seconds = 2.5;
  const dlivo::sim::Sequence seq = dlivo::sim::generate(spec);
  // Scans 12-17 (starting 1.2-1.7 s) and from 22 on (2.2 s, the end) never arrive; the IMU
  // and the camera go on.
  auto dropped = [](std::size_t k) { return (k >= 12 && k <= 17) || k >= 22; };
  std::vector<Arrival> arrivals;
  for (std::size_t i = 0; i < seq.imu.noisy.size(); ++i)
    arrivals.push_back({seq.imu.noisy[i].stamp_ns, 0, i});
  for (std::size_t k = 0; k < seq.scans.size(); ++k)
    if (!dropped(k)) arrivals.push_back({seq.scans[k].scan.end_ns + 15'000'000, 1, k});
  for (std::size_t k = 0; k < seq.images.size(); ++k)
    arrivals.push_back({seq.images[k].stamp_ns + 30'000'000, 2, k});

  Pipe pipe(seq.calibration, dlivo::pipeline::default_settings_for(seq.calibration));
  dlivo::pipeline::Stream<Pipe> stream(pipe);
  std::vector<dlivo::StampedPose> est, gap;
  auto on_frame = [&](const dlivo::pipeline::FrameResult& f) {
    for (const dlivo::StampedPose& p : f.gap_poses) {
      gap.push_back(p);
      est.push_back(p);
    }
    if (f.has_pose) est.push_back(f.pose);
  };
  auto on_late = [](dlivo::pipeline::StreamItem, dlivo::TimeNs) { FAIL("nothing is late"); };
  replay(stream, seq, arrivals, on_frame, on_late);
  const std::size_t before_finish = gap.size();
  for (const dlivo::StampedPose& p : pipe.finish().gap_poses) {  // the dropout at the end
    gap.push_back(p);
    est.push_back(p);
  }

  // The images of scans 12-16 (1.3-1.7 s) have no scan of their own; image 17, stamped at
  // scan 18's start, is in that scan's window (which takes its own, later image). After the
  // last scan (21), images 22-24 (2.3-2.5 s) as far as the IMU reaches them.
  REQUIRE(before_finish == 5);
  for (std::size_t i = 0; i < gap.size(); ++i) {
    const std::size_t image = i < 5 ? 12 + i : 22 + (i - 5);
    REQUIRE(image < seq.images.size());
    CHECK(gap[i].stamp_ns == seq.images[image].stamp_ns);
  }
  CHECK(gap.size() >= 7);
  CHECK(pipe.health().camera_only_frames == static_cast<int>(gap.size()));
  CHECK(pipe.health().camera_only_updates > 0);
  // Poses in time order, and the gap's as close to the truth as the scans'.
  for (std::size_t i = 1; i < est.size(); ++i) CHECK(est[i].stamp_ns > est[i - 1].stamp_ns);
  const dlivo::eval::AteResult ate = dlivo::eval::compute_ate(seq.poses, est);
  MESSAGE("stream through a 0.6 s LiDAR dropout and one at the end: "
          << gap.size() << " camera-only of " << ate.pairs.size() << " poses, ATE "
          << ate.stats.rmse << " m, max " << ate.stats.max << " m");
  CHECK(ate.pairs.size() == est.size());
  CHECK(ate.stats.max < 0.03);
}
