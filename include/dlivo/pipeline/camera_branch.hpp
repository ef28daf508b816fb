// The camera side of the pipeline: images buffered until their scan, the dynamic-aware VIO
// update of the frame, and the colours of the static map points taken from the same image.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <dlivo/core/calibration.hpp>
#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/vio/colorize.hpp>
#include <dlivo/vio/depth_map.hpp>
#include <dlivo/vio/dynamic_mask.hpp>
#include <dlivo/vio/vio_stage.hpp>

namespace dlivo::pipeline {

struct CameraBranchSettings {
  vio::VioStageSettings vio;  ///< the photometric update and its visual map
  /// Images stamped up to this long after a scan end are used with that scan (their motion
  /// from the scan end comes from the IMU track) [s].
  double image_time_tolerance = 0.02;
  std::size_t max_buffered_images = 8;  ///< older images are dropped beyond this []
  bool color_map = true;                ///< colour the output map from the images
  /// A map point takes no colour when a dynamic (or undecided) LiDAR point projects within
  /// this distance of its pixel: beams are ~10 px apart on a mover at 640 x 480 [px].
  double color_mask_radius = 8.0;
  /// ... or within this distance beside a dynamic point, at the point's depth [m]: a mover's
  /// points are taken 0.05-0.1 s before the image (the camera's sector of a 10 Hz sweep), in
  /// which a walking pedestrian moves about 0.1-0.15 m, and a limb between two beams shows in
  /// the image but in no return. On the 20 s OS1-32 crowd walk, 0.1 -> 0.2 m took the share of
  /// coloured points that got a mover's colour from 1.06 to 0.43 % (dense crowd: 3.8 -> 2.0
  /// %) for 3 % fewer coloured points on the office walk without crowd (23 % with the crowd).
  double color_mask_margin = 0.2;
  double color_border = 2.0;         ///< pixels this close to the image edge give no colour [px]
  double color_max_distance = 15.0;  ///< farther points keep the gray (few pixels) [m]
  /// Occlusion of a point to colour by a nearer static surface: absolute + relative * depth.
  double color_occlusion_absolute = 0.1;   ///< [m]
  double color_occlusion_relative = 0.05;  ///< []
};

/// Counts of one frame.
struct CameraFrameInfo {
  bool has_image = false;     ///< an image was used with this scan
  TimeNs image_stamp_ns = 0;  ///< its stamp
  int dropped_images = 0;     ///< images that matched no scan (too old) this frame
  vio::VioFrameStats vio;     ///< the VIO of the frame (zero when it did not run)
  bool vio_ran = false;
};

template <class CameraT>
class CameraBranch {
 public:
  using Settings = CameraBranchSettings;

  CameraBranch(const CameraCalibration& calib, const Settings& settings)
      : s_(settings), camera_(calib), T_imu_cam_(calib.T_imu_cam), vio_(camera_, settings.vio) {}

  /// Buffers an image (copied into a reused buffer) until the scan it belongs to.
  void add_image(const Image& image) {
    DLIVO_ENSURE(
        image.channels == 1 || image.channels == 3,
        "Pipeline::add_image: images have 1 or 3 channels, got " + std::to_string(image.channels));
    Image slot;
    if (!spare_.empty()) {
      slot = std::move(spare_.back());
      spare_.pop_back();
    }
    slot.stamp_ns = image.stamp_ns;
    slot.width = image.width;
    slot.height = image.height;
    slot.channels = image.channels;
    slot.data.assign(image.data.begin(), image.data.end());
    buffer_.push_back(std::move(slot));
    while (buffer_.size() > s_.max_buffered_images) recycle_front();
  }

  /// Picks this scan's image: the latest one stamped in [start, end + tolerance]; older
  /// ones are dropped. Null when there is none (the scan then runs without the camera).
  const Image* take_image(TimeNs start_ns, TimeNs end_ns) {
    info_ = CameraFrameInfo{};
    depth_view_ = nullptr;
    mask_view_ = nullptr;
    if (have_current_) {
      spare_.push_back(std::move(current_));
      have_current_ = false;
    }
    const TimeNs last = end_ns + s_to_ns(s_.image_time_tolerance);
    while (!buffer_.empty() && buffer_.front().stamp_ns <= last) {
      if (have_current_) {
        spare_.push_back(std::move(current_));
        ++info_.dropped_images;
      }
      current_ = std::move(buffer_.front());
      buffer_.pop_front();
      have_current_ = true;
    }
    if (have_current_ && current_.stamp_ns < start_ns) {
      spare_.push_back(std::move(current_));
      have_current_ = false;
      ++info_.dropped_images;
    }
    if (!have_current_) return nullptr;
    info_.has_image = true;
    info_.image_stamp_ns = current_.stamp_ns;
    return &current_;
  }

  /// An image no scan will take (a LiDAR dropout): the first buffered one stamped in
  /// (after, until], made the current image, the older buffered ones dropped. Null, and the
  /// buffer untouched, when there is none.
  const Image* take_gap_image(TimeNs after, TimeNs until) {
    const auto it = std::find_if(buffer_.begin(), buffer_.end(),
                                 [after](const Image& im) { return im.stamp_ns > after; });
    if (it == buffer_.end() || it->stamp_ns > until) return nullptr;
    for (auto older = std::distance(buffer_.begin(), it); older > 0; --older) recycle_front();
    if (have_current_) spare_.push_back(std::move(current_));
    current_ = std::move(buffer_.front());
    buffer_.pop_front();
    have_current_ = true;
    depth_view_ = nullptr;  // gap frames colour nothing: the map grows from scans only
    mask_view_ = nullptr;
    return &current_;
  }

  /// The VIO of a gap image (take_gap_image) at the estimator's state, which predict_to()
  /// moved to the image stamp: no scan gives depth, masks movers or adds map points, so the
  /// update leans on the visual map alone, behind its robust weights and step gates.
  template <class Estimator>
  const vio::VioFrameStats& run_vio_alone(Estimator& estimator) {
    DLIVO_ENSURE(have_current_, "CameraBranch::run_vio_alone: no gap image taken");
    no_points_.clear();
    return vio_.process(current_, T_imu_cam_, estimator, no_points_, no_points_,
                        [](std::size_t) { return vio::SurfaceHint{}; });
  }

  /// The VIO update of the frame (`T_B_C_offset`: body motion from the state time to the image
  /// stamp), then the colouring pose. Ranges as vio::VioStage::process; `patch_mask_W` masks
  /// the photometric patches, `color_mask_W` the colouring.
  template <class Estimator, class StaticRange, class PatchMaskRange, class ColorMaskRange,
            class SurfaceOf>
  void run_vio(const Eigen::Isometry3d& T_B_offset, Estimator& estimator,
               const StaticRange& static_W, const PatchMaskRange& patch_mask_W,
               const ColorMaskRange& color_mask_W, SurfaceOf&& surface_of) {
    if (!have_current_) return;
    info_.vio = vio_.process(current_, T_B_offset * T_imu_cam_, estimator, static_W, patch_mask_W,
                             surface_of);
    info_.vio_ran = true;
    T_CW_ = vio_.frame().T_CW();
    depth_view_ = &vio_.depth_map();
    if (s_.color_map) build_color_mask(color_mask_W);
  }

  /// Without the VIO: the same depth and mask at a given body pose, for colouring only.
  template <class StaticRange, class DynamicRange>
  void prepare_colors(const Eigen::Isometry3d& T_WB_at_image, const StaticRange& static_W,
                      const DynamicRange& dynamic_W) {
    if (!have_current_) return;
    T_CW_ = (T_WB_at_image * T_imu_cam_).inverse();
    build_color_mask(dynamic_W);
    depth_.build(camera_, T_CW_, static_W, s_.vio.depth_block);
    depth_view_ = &depth_;
  }

  /// Colour of a static world point from this frame's image, unless it is hidden by a nearer
  /// static surface or a dynamic point projects near it. False: keep the gray.
  bool color(const Eigen::Vector3f& p_W, std::array<std::uint8_t, 3>& rgb) const {
    if (!s_.color_map || !have_current_ || !depth_view_) return false;
    const Eigen::Vector3d p = p_W.cast<double>();
    const Eigen::Vector3d P_C = T_CW_ * p;
    if (!(P_C.z() > 0.0) || P_C.norm() > s_.color_max_distance) return false;
    typename CameraT::Vector2 u = CameraT::Vector2::Zero();
    if (!camera_.project(P_C.template cast<typename CameraT::Vector2::Scalar>(), u)) return false;
    const Eigen::Vector2d ud = u.template cast<double>();
    if (mask_view_->touches(ud, s_.color_mask_radius)) return false;
    if (depth_view_->occluded(ud, P_C.z(), s_.color_occlusion_absolute,
                              s_.color_occlusion_relative))
      return false;
    return vio::color_of(camera_, T_CW_, current_, p, rgb, s_.color_border);
  }

  const CameraFrameInfo& info() const { return info_; }
  const vio::VioStage<CameraT>& vio() const { return vio_; }
  const CameraT& camera() const { return camera_; }
  bool has_image() const { return have_current_; }
  TimeNs image_stamp() const { return have_current_ ? current_.stamp_ns : 0; }

 private:
  /// The colouring's own mask: the VIO's marks the pixel of each point, which suits a patch
  /// footprint; colour needs the mover's whole outline at the image time (see DynamicMask).
  template <class DynamicRange>
  void build_color_mask(const DynamicRange& dynamic_W) {
    mask_.build(camera_, T_CW_, dynamic_W, s_.color_mask_margin);
    mask_view_ = &mask_;
  }

  void recycle_front() {
    spare_.push_back(std::move(buffer_.front()));
    buffer_.pop_front();
  }

  Settings s_;
  CameraT camera_;
  Eigen::Isometry3d T_imu_cam_;
  vio::VioStage<CameraT> vio_;
  std::deque<Image> buffer_;
  std::vector<Image> spare_;
  Image current_;
  bool have_current_ = false;
  Eigen::Isometry3d T_CW_ = Eigen::Isometry3d::Identity();
  vio::DynamicMask mask_;
  vio::DepthMap depth_;
  const vio::DepthMap* depth_view_ = nullptr;
  const vio::DynamicMask* mask_view_ = nullptr;
  CameraFrameInfo info_;
  std::vector<Eigen::Vector3f> no_points_;
};

}  // namespace dlivo::pipeline
