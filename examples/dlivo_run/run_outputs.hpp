// The files dlivo_run writes, incrementally: each finished frame is on disk before the next
// one starts, so a crash or Ctrl-C loses at most the frame in progress. The label files of
// the last scans stay open: late fates revise them in place.
#pragma once

#include <algorithm>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/io/labels.hpp>
#include <dlivo/io/ply.hpp>
#include <dlivo/io/tum.hpp>
#include <dlivo/map/colored_map.hpp>
#include <dlivo/pipeline/frame_result.hpp>

#include "resident_memory.hpp"

namespace dlivo_run {

namespace fs = std::filesystem;

class RunOutputs {
 public:
  /// `label_window`: scans whose labels may still change (delayed decisions); their files are
  /// written at once with pending points as unknown and rewritten when a fate arrives.
  RunOutputs(const fs::path& dir, std::size_t label_window) : dir_(dir), window_(label_window) {
    std::error_code ec;
    fs::create_directories(dir_ / "labels", ec);
    DLIVO_ENSURE(!ec, dir_.string() + ": cannot create the output folder: " + ec.message());
    trajectory_.open(dir_ / "trajectory.tum");
    map_.open(dir_ / "static_map.ply", /*color_times=*/true);
    timing_.open(dir_ / "timing.csv");
    DLIVO_ENSURE(timing_.good(), (dir_ / "timing.csv").string() + ": cannot open for writing");
    timing_ << "scan_stamp_ns";
    for (const char* name : dlivo::pipeline::kStageNames) timing_ << ',' << name << "_ms";
    timing_ << ",total_ms,rss_mib\n";
    timing_.flush();
  }

  const fs::path& dir() const { return dir_; }

  /// Writes one finished frame's trajectory, labels and map points.
  void write_frame(const dlivo::pipeline::FrameResult& frame) {
    for (const dlivo::StampedPose& p : frame.gap_poses) trajectory_.append(p);
    if (frame.has_pose) trajectory_.append(frame.pose);
    apply_late_labels(frame.late_labels);
    recent_.push_back({frame.scan_id, frame.labels,
                       dlivo::io::RevisableLabelFile(label_path(frame.start_ns), frame.labels)});
    while (recent_.size() > window_) {
      recent_.front().file.close();
      recent_.pop_front();
    }
    for (const auto& p : frame.new_map_points) map_.append(p.p, p.rgb, color_time(p));
    map_.flush();
    ++frames_;
  }

  /// The frame's row of timing.csv, after write_frame so that its write stage is measured.
  void write_timing(dlivo::TimeNs start_ns, const dlivo::pipeline::FrameTiming& timing) {
    timing_ << start_ns;
    for (double ms : timing.ms) timing_ << ',' << ms;
    timing_ << ',' << timing.total() << ',' << resident_mib() << '\n';
    timing_.flush();
  }

  /// What the pipeline's finish() decides after the last frame: late labels and the last
  /// output-map points.
  void write_final(const dlivo::pipeline::FrameResult& last) {
    for (const dlivo::StampedPose& p : last.gap_poses) trajectory_.append(p);
    apply_late_labels(last.late_labels);
    for (const auto& p : last.new_map_points) map_.append(p.p, p.rgb, color_time(p));
    map_.flush();
  }

  void close() {
    for (ScanLabels& s : recent_) s.file.close();
    map_.close();
    timing_.close();
  }

  std::size_t frames() const { return frames_; }
  std::size_t map_points() const { return map_.size(); }

 private:
  /// A scan whose labels may still change: its file stays open and is revised in place.
  struct ScanLabels {
    std::uint64_t scan_id;
    std::vector<std::uint8_t> labels;
    dlivo::io::RevisableLabelFile file;
  };

  fs::path label_path(dlivo::TimeNs start_ns) const {
    return dir_ / "labels" / (std::to_string(start_ns) + ".bin");
  }

  /// The stamp of the image a map point's colour came from [s]; 0 for the intensity gray.
  static double color_time(const dlivo::map::ColoredPoint& p) {
    return p.camera_colored() ? dlivo::ns_to_s(p.color_stamp_ns) : 0.0;
  }

  void apply_late_labels(const std::vector<dlivo::pipeline::LateLabel>& late) {
    if (late.empty()) return;
    std::vector<ScanLabels*> touched;
    for (const auto& l : late) {
      for (ScanLabels& s : recent_) {
        if (s.scan_id != l.scan_id || l.input_index >= s.labels.size()) continue;
        s.labels[l.input_index] = static_cast<std::uint8_t>(l.label);
        if (std::find(touched.begin(), touched.end(), &s) == touched.end()) touched.push_back(&s);
      }
    }
    for (ScanLabels* s : touched) s->file.revise(s->labels);
  }

  fs::path dir_;
  std::size_t window_;
  dlivo::io::TumWriter trajectory_;
  dlivo::io::PlyStreamWriter map_;
  std::ofstream timing_;
  std::deque<ScanLabels> recent_;
  std::size_t frames_ = 0;
};

}  // namespace dlivo_run
