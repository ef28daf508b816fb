// dlivo_run: runs the dynamic-aware LIVO pipeline over a recorded sequence (or the built-in
// synthetic one) and writes the trajectory, per-point labels, the static map and timings.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include <dlivo/io/sequence.hpp>
#if DLIVO_HAVE_ROSBAG
#include <dlivo/io/rosbag.hpp>
#endif
#include <dlivo/io/tum.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/version.hpp>

#include "demo_sequence.hpp"
#include "map_preview.hpp"
#include "progress.hpp"
#include "run_outputs.hpp"
#include "signals.hpp"
#include "summary.hpp"

namespace {

struct Options {
  std::string input;
  std::string out;
  std::string poses;
  bool no_dynamic = false;
  bool no_td = false;
  bool no_sparse_read = false;
  bool no_ground_rule = false;
  bool no_visibility = false;
  bool no_seen_again = false;
  bool no_vio = false;
  bool no_dynamic_patch_mask = false;
  bool pending_masks_patches = false;
  double pending_surface_range = -1.0;
  bool late_lio_map = false;
  double vio_sigma = -1.0;
  bool quiet = false;
  long max_scans = -1;
  std::string time_field;
  std::string time_unit = "auto";
  std::string time_reference = "auto";
  double demo_seconds = 8.0;
  std::string config;
  std::string lidar_topic;
  std::string imu_topic;
  std::string camera_topic;
  bool list_topics = false;
};

dlivo::io::PcdTimeOptions time_options(const Options& o) {
  using dlivo::io::PcdTimeReference;
  using dlivo::io::PcdTimeUnit;
  dlivo::io::PcdTimeOptions t;
  t.field = o.time_field;
  if (o.time_unit == "s") t.unit = PcdTimeUnit::kSeconds;
  if (o.time_unit == "ms") t.unit = PcdTimeUnit::kMilliseconds;
  if (o.time_unit == "us") t.unit = PcdTimeUnit::kMicroseconds;
  if (o.time_unit == "ns") t.unit = PcdTimeUnit::kNanoseconds;
  if (o.time_reference == "relative") t.reference = PcdTimeReference::kScanStart;
  if (o.time_reference == "absolute") t.reference = PcdTimeReference::kAbsolute;
  return t;
}

dlivo::TimeNs image_stamp_of(const dlivo::io::SequenceReader& reader, std::size_t i) {
  return reader.camera_index()[i].stamp_ns;
}
bool is_bag(const std::filesystem::path& input) {
  return input.extension() == ".bag" && std::filesystem::is_regular_file(input);
}

#if DLIVO_HAVE_ROSBAG
dlivo::TimeNs image_stamp_of(const dlivo::io::BagReader& reader, std::size_t i) {
  return reader.image_stamp(i);
}

int list_topics(const std::filesystem::path& bag) {
  const auto topics = dlivo::io::BagReader::list_topics(bag);
  std::printf("%-40s %-36s %8s  %s\n", "topic", "type", "messages", "dlivo reads it as");
  for (const auto& t : topics) {
    const char* use = t.role == dlivo::io::BagTopicRole::kNone ? "-"
                      : t.layout_ok                            ? dlivo::io::to_string(t.role)
                                    : "(unknown definition: md5 differs)";
    std::printf("%-40s %-36s %8zu  %s\n", t.name.c_str(), t.type.c_str(), t.count, use);
  }
  return 0;
}
#endif

/// Where the feeding stands: the next IMU sample and image to hand to the pipeline.
struct FeedCursor {
  std::size_t imu = 0, image = 0;
};

/// Feeds the IMU samples stamped up to `imu_until` and the images up to `image_until`
/// (inclusive) in time order: in a LiDAR dropout the pipeline uses each image on the IMU that
/// reaches it (camera-only frames), so neither may run ahead. Image decoding counts as reading.
template <typename Reader, typename PipelineT>
void feed_until(Reader& reader, PipelineT& pipeline, FeedCursor& next, dlivo::TimeNs imu_until,
                dlivo::TimeNs image_until, dlivo::pipeline::FrameTiming& io_timing) {
  const std::vector<dlivo::ImuSample>& imu = reader.imu();
  const std::size_t images = reader.has_camera() ? reader.num_images() : 0;
  using dlivo::pipeline::due;
  dlivo::pipeline::feed_by_stamp(
      [&] { return next.imu < imu.size() ? due(imu[next.imu].stamp_ns, imu_until) : std::nullopt; },
      [&] {
        return next.image < images ? due(image_stamp_of(reader, next.image), image_until)
                                   : std::nullopt;
      },
      [&] { pipeline.add_imu(imu[next.imu++]); },
      [&] {
        dlivo::Image image;
        {
          dlivo::pipeline::ScopedStage stage(io_timing, dlivo::pipeline::Stage::kRead);
          image = reader.load_image(next.image);
        }
        image.stamp_ns = image_stamp_of(reader, next.image++);
        pipeline.add_image(image);
      });
}

/// The main loop over any reader with SequenceReader's read surface (calibration(), imu(),
/// num_scans(), load_scan(i, scan, info), scan_path(i), has_camera(), camera_index(),
/// load_image(i)): a recorded folder today, a ROS bag reader the same way.
template <typename Reader>
int run_with(Reader& reader, const Options& o, const std::filesystem::path& input,
             std::chrono::steady_clock::time_point wall_start) {
  namespace fs = std::filesystem;
  using dlivo::pipeline::Stage;

  std::optional<dlivo::pipeline::KnownPoses> known;
  if (!o.poses.empty()) known.emplace(dlivo::io::read_tum(o.poses));
  DLIVO_ENSURE(known || !reader.imu().empty(),
               input.string() +
                   ": imu0/data.csv holds no samples; odometry needs an IMU "
                   "(or give --poses TUM to run with known poses)");

  dlivo::pipeline::PipelineSettings settings =
      dlivo::pipeline::default_settings_for(reader.calibration());
  settings.dynamic = !o.no_dynamic;
  settings.time_delayed = !o.no_td;
  settings.detector.read_sparse_at_last_retry = !o.no_sparse_read;
  settings.detector.ground.enabled = !o.no_ground_rule;
  settings.visibility.enabled = !o.no_visibility;
  settings.seen_again.enabled = !o.no_seen_again;
  settings.vio = !o.no_vio && reader.has_camera();
  settings.camera_roles.dynamic_patch_mask = !o.no_dynamic_patch_mask;
  settings.camera_roles.pending_masks_patches = o.pending_masks_patches;
  settings.camera_roles.pending_surface_range = o.pending_surface_range;
  if (o.late_lio_map) settings.lio_maps_pending = false;
  if (o.vio_sigma > 0) settings.camera.vio.update.intensity_sigma = o.vio_sigma;
  dlivo::pipeline::Pipeline<> pipeline(reader.calibration(), settings, std::move(known));

  // A point may wait out its retries in the queue and then the visibility test, which can
  // relabel it (dynamic when seen through, static when seen again in place, both within the
  // same wait): its scan's labels stay open until both are over.
  const int visibility_wait = settings.visibility.enabled ? settings.visibility.hold_frames : 0;
  const std::size_t label_window =
      static_cast<std::size_t>(settings.detector.queue.max_retries + visibility_wait) + 3;
  dlivo_run::RunOutputs outputs(o.out, label_window);
  dlivo_run::Summary summary(input, o.out, settings, pipeline.uses_known_poses());

  std::size_t scans = reader.num_scans();
  if (o.max_scans >= 0) scans = std::min(scans, static_cast<std::size_t>(o.max_scans));
  dlivo_run::ProgressBar progress(scans, !o.quiet);
  dlivo_run::install_stop_handlers();

  FeedCursor next;
  const dlivo::TimeNs image_tolerance = dlivo::s_to_ns(settings.camera.image_time_tolerance);
  dlivo_run::MapPreview preview;
  dlivo::LidarScan scan;
  for (std::size_t i = 0; i < scans && !dlivo_run::stop_requested(); ++i) {
    dlivo::pipeline::FrameTiming io_timing;
    dlivo::io::PcdScanInfo info;
    {
      dlivo::pipeline::ScopedStage stage(io_timing, Stage::kRead);
      reader.load_scan(i, scan, &info);
    }
    summary.note_scan_info(reader.scan_path(i), info);
    feed_until(reader, pipeline, next, scan.end_ns, scan.end_ns + image_tolerance, io_timing);
    const dlivo::pipeline::FrameResult& frame = pipeline.process(scan);
    dlivo::pipeline::FrameTiming timing = frame.timing;
    timing[Stage::kRead] = io_timing[Stage::kRead];
    {
      dlivo::pipeline::ScopedStage stage(timing, Stage::kWrite);
      outputs.write_frame(frame);
    }
    outputs.write_timing(frame.start_ns, timing);
    if (frame.has_pose) preview.add_pose(frame.pose.p);
    for (const auto& p : frame.new_map_points) preview.add_point(p);
    summary.add_frame(frame, timing);
    progress.update(i + 1, summary.status_line());
  }
  const bool interrupted = dlivo_run::stop_requested() != 0;
  const dlivo::pipeline::FrameResult& last = pipeline.finish();
  outputs.write_final(last);
  for (const auto& p : last.new_map_points) preview.add_point(p);
  summary.add_final(last);
  outputs.close();
  progress.finish();
  // Also after Ctrl-C: the loop stops between frames and everything below still runs.
  if (!preview.write(fs::path(o.out) / "map_preview.png"))
    summary.warn("no pose was estimated: map_preview.png not written");

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  summary.finish(pipeline, outputs, wall_s, interrupted);
  summary.write_json(fs::path(o.out) / "summary.json");
  if (!o.quiet) summary.print(std::cout);
  summary.print_warnings(stderr);
  return interrupted ? 130 : 0;
}

int run(const Options& o) {
  namespace fs = std::filesystem;
  const auto wall_start = std::chrono::steady_clock::now();
  fs::path input = o.input;
  DLIVO_ENSURE(o.list_topics || !o.out.empty(), "--out DIR is required");
  if (input.empty()) {
    input = fs::path(o.out) / "sequence";
    if (!o.quiet)
      std::fprintf(stderr,
                   "dlivo_run: no input given; generating the built-in sequence (%s) in %s\n",
                   dlivo_run::kDemoDescription, input.string().c_str());
    dlivo_run::write_demo_sequence(input, o.demo_seconds);
  }
#if DLIVO_HAVE_ROSBAG
  if (is_bag(input)) {
    if (o.list_topics) return list_topics(input);
    dlivo::io::BagReaderOptions bag_options;
    bag_options.config = o.config;
    bag_options.time = time_options(o);
    bag_options.topics.lidar = o.lidar_topic;
    bag_options.topics.imu = o.imu_topic;
    bag_options.topics.camera = o.camera_topic;
    DLIVO_ENSURE(!o.config.empty(),
                 input.string() +
                     ": a bag needs --config YAML (calib.yaml format with an optional topics: "
                     "section; see docs/rosbag.md and configs/)");
    dlivo::io::BagReader bag(input, bag_options);
    return run_with(bag, o, input, wall_start);
  }
#else
  DLIVO_ENSURE(!is_bag(input),
               input.string() +
                   ": this dlivo_run was built without ROS1 bag support (configure with the "
                   "Debian ROS1 packages, see docs/rosbag.md), or convert the bag to a "
                   "sequence folder");
#endif
  DLIVO_ENSURE(!o.list_topics, input.string() + ": --list-topics needs a ROS1 bag (.bag)");
  dlivo::io::SequenceReaderOptions reader_options;
  reader_options.time = time_options(o);
  dlivo::io::SequenceReader reader(input, reader_options);
  return run_with(reader, o, input, wall_start);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "dlivo_run: dynamic-aware LiDAR-inertial-visual odometry over a sequence folder.\n"
      "Without INPUT it generates and runs a built-in synthetic dynamic sequence."};
  app.add_option("input", o.input,
                 "sequence folder (imu0/, lidar0/, cam0/, calib.yaml), or a ROS1 .bag with "
                 "--config");
  app.add_option("--config", o.config,
                 "bag input: calibration YAML (calib.yaml format) with an optional topics: "
                 "{lidar, imu, camera} section (configs/ has the supported sensor setups)");
  app.add_option("--lidar-topic", o.lidar_topic, "bag input: LiDAR topic (default: by type)");
  app.add_option("--imu-topic", o.imu_topic, "bag input: IMU topic (default: by type)");
  app.add_option("--camera-topic", o.camera_topic,
                 "bag input: camera topic (default: by type; 'none' ignores the camera)");
  app.add_flag("--list-topics", o.list_topics,
               "bag input: print the bag's topics and what dlivo would read them as, then exit");
  app.add_option("--out", o.out,
                 "output folder (created; files are overwritten; required unless --list-topics)");
  app.add_option("--poses", o.poses,
                 "known body poses (TUM file): skip odometry, clean the map with these poses");
  app.add_flag("--no-dynamic", o.no_dynamic, "no dynamic detection: every point is static");
  app.add_flag("--no-td", o.no_td, "no time-delayed re-evaluation: unknown points decided at once");
  app.add_flag("--no-sparse-read", o.no_sparse_read,
               "the paper's rule: a queued point still short of K neighbours at its last retry "
               "is discarded (by default it is read from the neighbours it has, and kept if "
               "stable)");
  app.add_flag("--no-ground-rule", o.no_ground_rule,
               "a queued point still undecided at its last retry is discarded even when it lies on "
               "the ground (by default the lowest, flat surface of its column, well below the "
               "sensor, is static at its next retry once the short-term map holds half a second)");
  app.add_flag("--no-visibility", o.no_visibility,
               "map points do not wait for later scans to confirm them (none is dropped when "
               "seen through, and no dynamic point is relabelled static when seen again)");
  app.add_flag("--no-seen-again", o.no_seen_again,
               "dynamic points are not relabelled static when later scans see them again in "
               "place");
  app.add_flag("--no-vio", o.no_vio, "no photometric (camera) update; the map is still coloured");
  app.add_flag("--no-dynamic-patch-mask", o.no_dynamic_patch_mask,
               "ablation: the camera branch treats every LiDAR point as static (movers give "
               "depth, map points and patches; the LIO still leaves them out)");
  app.add_flag("--pending-masks-patches", o.pending_masks_patches,
               "points still pending a decision mask the photometric patches they touch, as "
               "dynamic points do (by default they mask only the colouring)");
  app.add_option("--pending-surface-range", o.pending_surface_range,
                 "pending points at least this far from the LiDAR [m] give the camera depth and "
                 "visual map points (they still mask the colouring); negative: the range where "
                 "the S-T neighbour threshold starts growing with range (11.7 m by default); "
                 "1e9: never")
      ->capture_default_str();
  app.add_flag("--late-lio-map", o.late_lio_map,
               "points pending a decision enter the LIO map only once released static (the "
               "default on non-repetitive LiDARs; on spinning ones the LIO maps them at once, "
               "and the output map waits for the decision either way)");
  app.add_option("--vio-sigma", o.vio_sigma,
                 "photometric noise per pixel [intensity, 0..255] (default 10): larger trusts "
                 "the camera less against the LiDAR")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-scans", o.max_scans, "process at most this many scans");
  app.add_option("--time-field", o.time_field,
                 "per-point time field of the PCD files (default: auto: t, time, timestamp, "
                 "offset_time)");
  app.add_option("--time-unit", o.time_unit, "unit of that field: auto|s|ms|us|ns")
      ->check(CLI::IsMember({"auto", "s", "ms", "us", "ns"}));
  app.add_option("--time-reference", o.time_reference,
                 "what the field counts from: auto|relative (scan start)|absolute")
      ->check(CLI::IsMember({"auto", "relative", "absolute"}));
  app.add_option("--demo-seconds", o.demo_seconds, "length of the built-in sequence [s]");
  app.add_flag("-q,--quiet", o.quiet, "no progress bar and no summary on the terminal");
  app.set_version_flag("--version", std::string("dlivo ") + dlivo::kVersion);
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\ndlivo_run: error: %s\n", e.what());
    return 1;
  }
}
