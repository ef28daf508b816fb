// The run summary: totals, per-stage median times, warnings; printed and written as JSON.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/pipeline/frame_result.hpp>
#include <dlivo/pipeline/settings.hpp>
#include <dlivo/pipeline/stage_timing.hpp>
#include <dlivo/version.hpp>

#include "resident_memory.hpp"
#include "run_outputs.hpp"

namespace dlivo_run {

class Summary {
 public:
  Summary(const std::filesystem::path& input, const std::filesystem::path& out,
          const dlivo::pipeline::PipelineSettings& settings, bool known_poses)
      : input_(input), out_(out), settings_(settings), known_poses_(known_poses) {}

  void note_scan_info(const std::filesystem::path& file, const dlivo::io::PcdScanInfo& info) {
    nan_points_ += info.nan_points;
    if (!info.has_time && !warned_no_time_) {
      warned_no_time_ = true;
      warnings_.push_back(file.string() +
                          ": no per-point time field; motion compensation is off for such scans");
    }
  }

  void add_frame(const dlivo::pipeline::FrameResult& f, const dlivo::pipeline::FrameTiming& t) {
    ++frames_;
    peak_rss_mib_ = std::max(peak_rss_mib_, resident_mib());
    if (f.has_pose) {
      ++posed_;
      if (first_stamp_ < 0) first_stamp_ = f.end_ns;
      last_stamp_ = f.end_ns;
    }
    for (std::size_t s = 0; s < t.ms.size(); ++s) stage_ms_[s].push_back(t.ms[s]);
    total_ms_.push_back(t.total());
    points_ += f.counts.input;
    valid_ += f.counts.valid;
    dynamic_ += f.counts.dynamic;
    pending_now_ = f.counts.pending;
    add_counts(f.counts);
    if (f.camera.has_image) ++images_;
    if (f.camera.vio_ran) {
      vio_targets_.push_back(static_cast<double>(f.camera.vio.targets));
      if (f.camera.vio.updated) ++vio_updates_;
      if (f.camera.vio.rejected) ++vio_rejected_;
      visual_map_points_ = f.camera.vio.map_points;
    }
    last_counts_ = f.counts;
  }

  /// What the pipeline's finish() decided after the last frame.
  void add_final(const dlivo::pipeline::FrameResult& last) { add_counts(last.counts); }

  std::string status_line() const {
    char buf[128];
    std::snprintf(buf, sizeof(buf), "dyn %zu  pend %zu  res %zu  %.1f ms", last_counts_.dynamic,
                  last_counts_.pending, last_counts_.residuals,
                  total_ms_.empty() ? 0.0 : total_ms_.back());
    return buf;
  }

  template <typename PipelineT>
  void finish(const PipelineT& pipeline, const RunOutputs& outputs, double wall_s,
              bool interrupted);

  void write_json(const std::filesystem::path& path) const {
    std::ofstream f(path);
    DLIVO_ENSURE(f.good(), path.string() + ": cannot open for writing");
    f << json_.dump(2) << '\n';
  }

  void print(std::ostream& os) const {
    const auto& j = json_;
    os << "dlivo_run summary\n";
    os << "  input         " << j["input"].get<std::string>() << "\n";
    os << "  output        " << j["output"].get<std::string>() << "\n";
    os << "  mode          " << j["mode"].get<std::string>() << "\n";
    os << "  scans         " << j["scans"] << " (" << j["scans_with_pose"] << " with a pose)"
       << (j["interrupted"].get<bool>() ? "  INTERRUPTED" : "") << "\n";
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "  points        %zu read, %zu valid, %zu dynamic, %zu discarded (%zu seen again "
                  "in place later: relabelled static)\n",
                  points_, valid_, dynamic_, discarded_, seen_again_);
    os << buf;
    os << "  static map    " << j["map_points"] << " points (" << j["camera_colored_map_points"]
       << " coloured from images; " << j["map_points_seen_through"]
       << " seen through later: left out, labelled dynamic) -> static_map.ply, map_preview.png\n";
    if (j["images_used"].get<std::size_t>() > 0)
      os << "  camera        " << j["images_used"] << " images, " << j["vio_updates"]
         << " VIO updates (" << j["vio_rejected_updates"] << " rejected), "
         << j["vio_patches_median"] << " patches per update (median)\n";
    std::snprintf(buf, sizeof(buf),
                  "  time          %.2f s wall, %.1f ms per scan (median), %.1fx real time\n",
                  j["wall_seconds"].get<double>(), j["timing_ms_median"]["total"].get<double>(),
                  j["realtime_factor"].get<double>());
    os << buf;
    os << "  stages (median ms):";
    for (const char* name : dlivo::pipeline::kStageNames) {
      std::snprintf(buf, sizeof(buf), " %s %.2f", name, j["timing_ms_median"][name].get<double>());
      os << buf;
    }
    os << "\n";
    if (!warnings_.empty()) os << "  warnings      " << warnings_.size() << " (on stderr)\n";
  }

  /// The warnings on stderr, one line each (also with --quiet: faults are never silent).
  void print_warnings(std::FILE* f) const {
    for (const auto& w : warnings_) std::fprintf(f, "dlivo_run: warning: %s\n", w.c_str());
  }

  nlohmann::json& json() { return json_; }
  void warn(const std::string& w) { warnings_.push_back(w); }

 private:
  void add_counts(const dlivo::pipeline::FrameCounts& c) {
    dynamic_ += c.late_dynamic + c.map_seen_through;  // seen-through points turn dynamic
    dynamic_ -= std::min(dynamic_, c.seen_again);     // seen-again points turn static
    seen_again_ += c.seen_again;
    late_static_ += c.late_static;
    discarded_ += c.discarded;
    camera_colored_ += c.camera_colored;
    seen_through_ += c.map_seen_through;
  }

  std::filesystem::path input_, out_;
  dlivo::pipeline::PipelineSettings settings_;
  bool known_poses_;
  std::size_t frames_ = 0, posed_ = 0, points_ = 0, valid_ = 0, dynamic_ = 0;
  std::size_t late_static_ = 0, discarded_ = 0, pending_now_ = 0, nan_points_ = 0;
  std::size_t seen_through_ = 0, seen_again_ = 0;
  dlivo::TimeNs first_stamp_ = -1, last_stamp_ = -1;
  std::array<std::vector<double>, dlivo::pipeline::kStageNames.size()> stage_ms_;
  std::vector<double> total_ms_;
  std::size_t camera_colored_ = 0, images_ = 0, vio_updates_ = 0, vio_rejected_ = 0;
  std::size_t visual_map_points_ = 0;
  std::vector<double> vio_targets_;
  dlivo::pipeline::FrameCounts last_counts_;
  std::vector<std::string> warnings_;
  bool warned_no_time_ = false;
  double peak_rss_mib_ = 0.0;
  nlohmann::json json_;
};

template <typename PipelineT>
void Summary::finish(const PipelineT& pipeline, const RunOutputs& outputs, double wall_s,
                     bool interrupted) {
  using dlivo::pipeline::median;
  const double sequence_s = posed_ > 1 ? dlivo::seconds_between(first_stamp_, last_stamp_) +
                                             1.0 / pipeline.calibration().lidar.rate_hz
                                       : 0.0;
  nlohmann::json timing;
  for (std::size_t s = 0; s < stage_ms_.size(); ++s)
    timing[dlivo::pipeline::kStageNames[s]] = median(stage_ms_[s]);
  timing["total"] = median(total_ms_);
  if (nan_points_ > 0)
    warnings_.push_back(std::to_string(nan_points_) + " non-finite points were skipped");
  // Every fault the run met, named (pipeline/frame_result.hpp health_warnings).
  const dlivo::pipeline::PipelineHealth health = pipeline.health();
  for (const std::string& w : dlivo::pipeline::health_warnings(health)) warnings_.push_back(w);
  const auto& h = health.estimator;
  nlohmann::json health_json = {
      {"imu_gaps", h.imu_gaps},
      {"longest_imu_gap_s", h.longest_imu_gap},
      {"imu_rejected", h.imu_rejected},
      {"lidar_gaps", h.lidar_gaps},
      {"longest_lidar_gap_s", h.longest_lidar_gap},
      {"scans_rejected", h.scans_rejected},
      {"empty_scans", h.empty_scans},
      {"nonfinite_points", h.nonfinite_points},
      {"skipped_updates", h.skipped_updates},
      {"inconsistent_scans", h.inconsistent_scans},
      {"divergences", h.divergences},
      {"restarts", h.restarts},
      {"map_resets", h.map_resets},
      {"last_divergence", h.last_divergence},
      {"camera_gaps", health.camera_gaps},
      {"longest_camera_gap_s", health.longest_camera_gap},
      {"camera_only_frames", health.camera_only_frames},
      {"camera_only_updates", health.camera_only_updates},
      {"peak_rss_mib", peak_rss_mib_},
      // The output map's voxel keys: the one structure that grows with the mapped surface.
      {"output_map_index_mib",
       static_cast<double>(pipeline.output_map().memory_bytes()) / 1048576.0},
      {"output_map_voxels_in_memory", pipeline.output_map().voxels_in_memory()},
  };
  json_ = {
      {"dlivo_version", dlivo::kVersion},
      {"input", input_.string()},
      {"output", out_.string()},
      {"mode", known_poses_ ? "known poses" : "odometry"},
      {"dynamic_detection", settings_.dynamic},
      {"time_delayed", settings_.time_delayed},
      {"visibility_filter", settings_.dynamic && settings_.visibility.enabled},
      {"vio", settings_.vio},
      {"dynamic_patch_mask", settings_.camera_roles.dynamic_patch_mask},
      {"pending_surface_range_m", dlivo::pipeline::pending_surface_range(
                                      settings_.camera_roles, settings_.detector.neighbourhood)},
      {"interrupted", interrupted},
      {"scans", frames_},
      {"scans_with_pose", posed_},
      {"points", points_},
      {"valid_points", valid_},
      {"dynamic_points", dynamic_},
      {"late_static_points", late_static_},
      {"discarded_points", discarded_},
      {"map_points", outputs.map_points()},
      {"camera_colored_map_points", camera_colored_},
      {"map_points_seen_through", seen_through_},
      {"dynamic_points_seen_again", seen_again_},
      {"images_used", images_},
      {"vio_updates", vio_updates_},
      {"vio_rejected_updates", vio_rejected_},
      {"vio_patches_median", median(vio_targets_)},
      {"visual_map_points", visual_map_points_},
      {"wall_seconds", wall_s},
      {"sequence_seconds", sequence_s},
      {"realtime_factor", wall_s > 0 ? sequence_s / wall_s : 0.0},
      {"timing_ms_median", timing},
      {"health", health_json},
      {"warnings", warnings_},
  };
}

}  // namespace dlivo_run
