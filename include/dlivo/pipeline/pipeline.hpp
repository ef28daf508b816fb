// Pipeline<LidarTraits, CameraTraits>: the composed system. Per scan: motion compensation,
// dynamic detection, the LIO update with static and pending points, the VIO update with the
// scan's image (dynamic patches excluded), the long-term map, the output map coloured from the
// image.
//
// Pose sources: the estimator (IMU + LiDAR odometry), or known poses (map cleaning with a
// given trajectory; then IMU and camera may be absent). Feed IMU samples and images before the
// scans they cover, merged by stamp (add_imu, add_image); process() one scan at a time in
// time order.
//
// Camera frames are used at scan ends: the image of a scan is the latest one stamped within
// [scan start, scan end + tolerance], and its camera pose is the scan-end state composed with
// the IMU-propagated body motion to the image stamp. The VIO update then shares the LIO's
// time step (one IESKF prior, two sequential updates) instead of splitting the IMU track at
// every image; for a camera triggered at scan ends (our generator, most LIVO rigs) the
// offset is zero, and within a scan it is the IMU's short-term motion, accurate to well
// below a pixel over 100 ms.
//
// In a LiDAR dropout the images no scan takes become camera-only frames: the IMU predicts the
// state to each image and the VIO updates it from the visual map alone (no depth, mask or new
// map points without a scan); their poses reach the caller with the next scan (gap_poses).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <type_traits>
#include <vector>

#include <dlivo/camera/pinhole.hpp>
#include <dlivo/core/calibration.hpp>
#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/lidar/range_filter.hpp>
#include <dlivo/lio/estimator.hpp>
#include <dlivo/map/colored_map.hpp>
#include <dlivo/map/plane.hpp>
#include <dlivo/map/visibility_filter.hpp>
#include <dlivo/pipeline/camera_branch.hpp>
#include <dlivo/pipeline/frame_result.hpp>
#include <dlivo/pipeline/known_poses.hpp>
#include <dlivo/pipeline/settings.hpp>
#include <dlivo/search/voxel_hash.hpp>
#include <dlivo/sensors/generic.hpp>
#include <dlivo/sensors/traits.hpp>

namespace dlivo::pipeline {

namespace detail {
/// The camera type of a camera traits struct: its `Camera` member type when it names one
/// (e.g. camera::FisheyeCamera<double>), else the pinhole with radial-tangential distortion.
template <typename T, typename = void>
struct camera_of {
  using type = camera::PinholeCamera<double>;
};
template <typename T>
struct camera_of<T, std::void_t<typename T::Camera>> {
  using type = typename T::Camera;
};
}  // namespace detail

template <typename LidarTraits = sensors::GenericLidar,
          typename CameraTraits = sensors::PinholeCamera>
class Pipeline {
  static_assert(sensors::LidarTraitsCheck<LidarTraits>::value);
  static_assert(sensors::CameraTraitsCheck<CameraTraits>::value);

 public:
  using Settings = PipelineSettings;
  using CameraModel = typename detail::camera_of<CameraTraits>::type;
  using Estimator = lio::LivoEstimator;

  /// Runs the estimator unless `known_poses` is given.
  Pipeline(const Calibration& calib, const Settings& settings = default_settings<LidarTraits>(),
           std::optional<KnownPoses> known_poses = std::nullopt)
      : calib_(calib),
        settings_(settings),
        known_poses_(std::move(known_poses)),
        detector_(detector_settings(settings)),
        output_map_(settings.output_map),
        visibility_(settings.visibility),
        seen_again_(seen_again_settings(settings)),
        camera_roles_(settings.camera_roles, settings.detector.neighbourhood) {
    range_ = lidar::RangeFilterSettings::from(calib.lidar);
    if (!known_poses_) estimator_ = std::make_unique<Estimator>(calib, settings.lio);
    if constexpr (CameraTraits::kHasCamera) {
      if (calib.camera)
        camera_ = std::make_unique<CameraBranch<CameraModel>>(*calib.camera, settings.camera);
    }
  }

  /// IMU samples in time order, interleaved with the images by stamp (in a LiDAR dropout each
  /// image is used on the IMU that reaches it); ignored with known poses.
  void add_imu(const ImuSample& sample) {
    if (!estimator_) return;
    // An image the IMU has passed by more than a LiDAR dropout's length (max_lidar_gap) has
    // no scan coming: used now, so that a long dropout needs only a few buffered images.
    if (camera_ && settings_.vio)
      run_gap_images(sample.stamp_ns - s_to_ns(settings_.lio.max_lidar_gap));
    estimator_->add_imu(sample);
  }

  /// Images in time order, before the scan they belong to (see the top of this file); ignored
  /// without a camera in the calibration.
  void add_image(const Image& image) {
    if (camera_) camera_->add_image(image);
  }

  /// Process one scan; the result stays valid until the next call.
  const FrameResult& process(const LidarScan& scan) {
    if (estimator_ && camera_ && settings_.vio) run_gap_images(scan.start_ns - 1);
    begin_frame(scan);
    const bool placed = known_poses_ ? place_with_known_poses(scan) : place_with_estimator(scan);
    if (placed) {
      classify();
      update_state(scan);
      update_maps();
    }
    result_.counts.input = scan.points.size();
    result_.counts.valid = world_.size();
    note_health(scan);
    ++next_scan_id_;
    last_scan_end_ = last_scan_end_ ? std::max(*last_scan_end_, scan.end_ns) : scan.end_ns;
    return result_;
  }

  /// The faults seen so far (health_warnings() turns them into report lines).
  PipelineHealth health() const {
    PipelineHealth h = run_health_;
    if (estimator_) h.estimator = estimator_->health();
    return h;
  }

  /// End of a run: points still pending are discarded; their late labels are returned, and
  /// the output-map points still waiting for the visibility test are decided (the kept ones
  /// in new_map_points, counted in counts). Images after the last scan that the IMU reaches
  /// are camera-only frames (gap_poses): no scan will take them now.
  const FrameResult& finish() {
    result_.late_labels.clear();
    result_.new_map_points.clear();
    result_.counts = {};
    if (estimator_ && camera_ && settings_.vio) run_gap_images(std::numeric_limits<TimeNs>::max());
    result_.gap_poses.swap(gap_poses_);
    gap_poses_.clear();
    late_static_.clear();
    if (settings_.dynamic) {
      detector_.flush();
      collect_released();
    }
    if (filters_visibility()) {
      kept_.clear();
      dropped_.clear();
      visibility_.flush(kept_, dropped_);
      publish(kept_, dropped_);
      // Dynamic points still waiting lack the confirmation; they stay dynamic.
      confirmed_.clear();
      unconfirmed_.clear();
      seen_again_.flush(confirmed_, unconfirmed_);
    }
    return result_;
  }

  const Calibration& calibration() const { return calib_; }
  const Settings& settings() const { return settings_; }
  bool uses_known_poses() const { return known_poses_.has_value(); }
  const Estimator* estimator() const { return estimator_.get(); }
  /// The camera branch (VIO, visual map, colouring); null without a camera.
  const CameraBranch<CameraModel>* camera_branch() const { return camera_.get(); }
  const dynamic::DynamicDetector<>& detector() const { return detector_; }
  /// Which voxels the output map holds (points reach the caller through new_map_points).
  const map::ColoredMap& output_map() const { return output_map_; }

 private:
  /// Points between a prefetch of an output-map slot and its lookup: enough to cover a
  /// memory access with the work of the points in between.
  static constexpr std::size_t kPrefetchDistance = 16;

  /// A point's place in the input: its scan and its index there.
  struct PointOrigin {
    std::uint64_t scan_id = 0;
    std::uint32_t input_index = 0;
  };
  /// An output-map point waiting for the visibility test, with where it came from (a point
  /// seen through is relabelled).
  struct HeldPoint {
    map::ColoredPoint point;
    PointOrigin origin;
  };

  /// Where each valid point of a recent scan came from, to map late fates to input indices.
  struct ScanIndex {
    std::uint64_t scan_id = 0;
    std::vector<std::uint32_t> input_index;
  };

  /// The visibility filter's cells, margins and wait; only points seen again in place
  /// min_seen times (and never seen through) are confirmed.
  static map::VisibilityFilterSettings seen_again_settings(const Settings& s) {
    DLIVO_ENSURE(s.seen_again.min_seen >= 1, "pipeline: seen_again.min_seen must be at least 1");
    map::VisibilityFilterSettings v = s.visibility;
    v.early_accept = s.seen_again.min_seen;
    v.keep_unseen = false;
    return v;
  }

  static dynamic::DetectorSettings detector_settings(const Settings& s) {
    dynamic::DetectorSettings d = s.detector;
    d.enabled = s.dynamic;
    d.time_delayed = s.time_delayed;
    return d;
  }

  /// Restarts of the estimator this frame, and camera silences (a camera that stops sends
  /// nothing, so its gap is measured against the scans).
  void note_health(const LidarScan& scan) {
    if (estimator_) {
      const int restarts = estimator_->health().restarts;
      result_.restarted = restarts != restarts_seen_;
      restarts_seen_ = restarts;
    }
    if (result_.counts.valid > 0) {
      // Labelled dynamic only: undecided points are many in the first scans of any run.
      const double share =
          static_cast<double>(result_.counts.dynamic) / static_cast<double>(result_.counts.valid);
      run_health_.peak_dynamic_share = std::max(run_health_.peak_dynamic_share, share);
      if (share > settings_.crowded_share) ++run_health_.crowded_scans;
    }
    if (result_.has_pose) {
      if (last_pose_ns_ && result_.end_ns > *last_pose_ns_) {
        const double dt = seconds_between(*last_pose_ns_, result_.end_ns);
        const bool still = (result_.pose.p - last_pose_p_).norm() < 0.02 * dt;
        rest_ = still ? rest_ + dt : 0.0;
        run_health_.longest_rest = std::max(run_health_.longest_rest, rest_);
      }
      last_pose_ns_ = result_.end_ns;
      last_pose_p_ = result_.pose.p;
    }
    if (!camera_) return;
    if (!last_image_ns_) last_image_ns_ = scan.start_ns;
    if (result_.camera.has_image) {
      last_image_ns_ = result_.camera.image_stamp_ns;
      in_camera_gap_ = false;
      return;
    }
    const double silent = seconds_between(*last_image_ns_, scan.end_ns);
    if (silent <= settings_.max_camera_gap) return;
    run_health_.longest_camera_gap = std::max(run_health_.longest_camera_gap, silent);
    if (!in_camera_gap_) ++run_health_.camera_gaps;
    in_camera_gap_ = true;
  }

  void begin_frame(const LidarScan& scan) {
    result_.scan_id = next_scan_id_;
    result_.start_ns = scan.start_ns;
    result_.end_ns = scan.end_ns;
    result_.has_pose = false;
    result_.labels.assign(scan.points.size(), static_cast<std::uint8_t>(PointLabel::kUnknown));
    result_.new_map_points.clear();
    result_.late_labels.clear();
    result_.timing = gap_timing_;  // the camera-only frames before this scan
    gap_timing_ = {};
    result_.counts = {};
    result_.inconsistent = false;
    result_.restarted = false;
    result_.camera = CameraFrameInfo{};  // a scan that gets no pose uses no image either
    result_.gap_poses.swap(gap_poses_);
    gap_poses_.clear();
    world_.clear();
    times_.clear();
    intensity_.clear();
    input_index_.clear();
    if (!clock_origin_) clock_origin_ = scan.start_ns;
  }

  double clock(TimeNs t) const { return seconds_between(*clock_origin_, t); }

  /// Known poses: each valid return moved to the world with the pose at its own time.
  bool place_with_known_poses(const LidarScan& scan) {
    ScopedStage stage(result_.timing, Stage::kPreprocess);
    if (!known_poses_->covers(scan.end_ns)) return false;
    const Eigen::Isometry3d T_imu_lidar = calib_.lidar.T_imu_lidar;
    for (std::size_t i = 0; i < scan.points.size(); ++i) {
      const LidarPoint& pt = scan.points[i];
      if (!lidar::keep_return(pt.p, range_)) continue;
      const TimeNs t = scan.start_ns + s_to_ns(pt.t);
      if (!known_poses_->covers(t)) continue;
      const Eigen::Vector3d p_w = known_poses_->at(t) * (T_imu_lidar * pt.p.cast<double>());
      push_point(p_w.cast<float>(), clock(t), pt.intensity, static_cast<std::uint32_t>(i));
    }
    T_pred_ = known_poses_->at(scan.end_ns);
    T_upd_ = T_pred_;
    return true;
  }

  /// Estimator: IMU propagation to the scan end and motion compensation into that frame.
  bool place_with_estimator(const LidarScan& scan) {
    ScopedStage stage(result_.timing, Stage::kPreprocess);
    if (!estimator_->predict(scan, prediction_)) return false;
    T_pred_ = prediction_.T_WB;
    T_upd_ = T_pred_;
    const Eigen::Isometry3f T = T_pred_.cast<float>();
    for (const lidar::UndistortedPoint& pt : prediction_.points) {
      const TimeNs t = scan.start_ns + s_to_ns(pt.t);
      push_point(T * pt.p, clock(t), pt.intensity, pt.index);
    }
    return true;
  }

  void push_point(const Eigen::Vector3f& p, double t, float intensity, std::uint32_t index) {
    world_.push_back(p);
    times_.push_back(t);
    intensity_.push_back(intensity);
    input_index_.push_back(index);
  }

  void classify() {
    if (!settings_.dynamic) {
      labels_.assign(world_.size(), dynamic::Label::kStatic);
      return;
    }
    dynamic::ScanView view;
    view.scan_id = next_scan_id_;
    view.points = world_.data();
    view.times = times_.data();
    view.size = world_.size();
    view.origin = T_pred_.translation();
    view.end_time = clock(result_.end_ns);
    detector_.classify(view, labels_);
    const dynamic::FrameStats& st = detector_.stats();
    result_.timing[Stage::kShortTermMap] += st.map_ms;
    result_.timing[Stage::kStNormals] += st.st_ms + st.queue_ms;
    result_.timing[Stage::kConsistency] += st.scc_ms;
    remember_scan_index();
  }

  /// The LIO update with this scan's static and pending points, the VIO with its image, then the
  /// detector learns the correction.
  void update_state(const LidarScan& scan) {
    if (estimator_) {
      ScopedStage stage(result_.timing, Stage::kLio);
      use_mask_.resize(labels_.size());
      for (std::size_t i = 0; i < labels_.size(); ++i) use_mask_[i] = point_use(labels_[i]);
      const lio::UpdateResult update = estimator_->update(use_mask_);
      result_.inconsistent = !update.consistent;
      result_.counts.residuals = static_cast<std::size_t>(std::max(0, update.residuals));
      map_built_this_frame_ = update.map_initialised;
      T_upd_ = estimator_->pose();
    }
    run_camera(scan);
    if (estimator_ && settings_.dynamic) {
      // The scan moves to its corrected place in the short-term map: part of that stage.
      ScopedStage stage(result_.timing, Stage::kShortTermMap);
      detector_.correct_current(T_upd_ * T_pred_.inverse());
    }
    result_.has_pose = true;
    result_.pose.stamp_ns = result_.end_ns;
    result_.pose.q = Eigen::Quaterniond(T_upd_.linear());
    result_.pose.p = T_upd_.translation();
  }

  bool maps_pending() const { return settings_.lio_uses_pending && settings_.lio_maps_pending; }

  std::uint8_t point_use(dynamic::Label l) const {
    if (l == dynamic::Label::kStatic) return lio::kRegisterAndMap;
    if (l == dynamic::Label::kPending && settings_.lio_uses_pending)
      return settings_.lio_maps_pending ? lio::kRegisterAndMap : lio::kRegisterOnly;
    return lio::kUnused;
  }

  /// The camera frame of this scan: the VIO update (estimator and vio on), and the depth and
  /// dynamic mask that the colouring of the output map checks.
  void run_camera(const LidarScan& scan) {
    result_.camera = CameraFrameInfo{};
    if (!camera_) return;
    ScopedStage stage(result_.timing, Stage::kVio);
    const Image* image = camera_->take_image(scan.start_ns, scan.end_ns);
    if (image) {
      // This scan's points at the LIO-updated pose, sorted by their roles (CameraRoles):
      // surfaces give depth and new map points, movers mask patches and colouring.
      const Eigen::Isometry3f correction = (T_upd_ * T_pred_.inverse()).cast<float>();
      const Eigen::Vector3f origin =
          (T_upd_ * calib_.lidar.T_imu_lidar).translation().cast<float>();
      static_W_.clear();
      masked_W_.clear();
      patch_masked_W_.clear();
      for (std::size_t i = 0; i < labels_.size(); ++i) {
        const Eigen::Vector3f p = correction * world_[i];
        const CameraRole role = camera_roles_(labels_[i], (p - origin).squaredNorm());
        if (role.surface) static_W_.push_back(p);
        if (role.masks_colour) masked_W_.push_back(p);
        if (role.masks_patches) patch_masked_W_.push_back(p);
      }
      if (estimator_ && settings_.vio && !map_built_this_frame_) {
        const Eigen::Isometry3d offset = estimator_->motion_offset(image->stamp_ns);
        camera_->run_vio(offset, *estimator_, static_W_, patch_masked_W_, masked_W_,
                         [this](std::size_t i) { return surface_at(static_W_[i]); });
        T_upd_ = estimator_->pose();
      } else {
        const Eigen::Isometry3d T_WB_image =
            known_poses_ && known_poses_->covers(image->stamp_ns)
                ? known_poses_->at(image->stamp_ns)
                : T_upd_ * (estimator_ ? estimator_->motion_offset(image->stamp_ns)
                                       : Eigen::Isometry3d::Identity());
        camera_->prepare_colors(T_WB_image, static_W_, masked_W_);
      }
    }
    result_.camera = camera_->info();
  }

  /// Camera-only frames: each buffered image stamped after the last scan's window and up to
  /// `until`, which no scan will take, is predicted to on the IMU and updated by the VIO
  /// alone; its pose waits for the next frame result.
  void run_gap_images(TimeNs until) {
    if (!last_scan_end_) return;
    const TimeNs after = *last_scan_end_ + s_to_ns(settings_.camera.image_time_tolerance);
    if (until <= after) return;  // no dropout: the usual case on every IMU sample
    while (const Image* image = camera_->take_gap_image(after, until)) {
      const TimeNs stamp = image->stamp_ns;
      if (!estimator_->predict_to(stamp)) continue;  // not initialised, or the IMU lags
      ScopedStage stage(gap_timing_, Stage::kVio);
      ++run_health_.camera_only_frames;
      if (settings_.vio_in_dropouts && camera_->run_vio_alone(*estimator_).updated)
        ++run_health_.camera_only_updates;
      const Eigen::Isometry3d T = estimator_->pose();
      gap_poses_.push_back({stamp, Eigen::Quaterniond(T.linear()), T.translation()});
    }
  }

  /// The long-term map's plane at p (normal zero when it is not a plane there).
  vio::SurfaceHint surface_at(const Eigen::Vector3f& p) {
    const lio::PointToPlaneSettings& pp = settings_.lio.point_to_plane;
    const int k = std::min(pp.num_neighbors, static_cast<int>(neighbors_.size()));
    const int found = estimator_->map().knn(p, k, static_cast<float>(pp.max_neighbor_distance),
                                            neighbors_.data());
    vio::SurfaceHint hint;
    if (found < k) return hint;
    const map::Plane<double> plane = map::fit_plane<double>(
        NeighborPositions{neighbors_.data()}, static_cast<std::size_t>(found), pp.plane);
    if (!plane.valid) return hint;
    hint.normal = plane.normal;
    hint.offset = plane.offset;
    return hint;
  }
  struct NeighborPositions {
    const map::Neighbor* n;
    const Eigen::Vector3f& operator[](std::size_t i) const { return n[i].p; }
  };

  /// Labels out, static points into the long-term map and the output map, late fates too.
  void update_maps() {
    ScopedStage stage(result_.timing, Stage::kMap);
    place_with_updated_pose();
    late_static_.clear();
    if (filters_visibility()) mark_near_dynamic();
    for (std::size_t i = 0; i < labels_.size(); ++i) {
      // The output map's voxel set outgrows the caches: its slots are fetched well ahead.
      const std::size_t ahead = i + kPrefetchDistance;
      if (ahead < labels_.size() && labels_[ahead] == dynamic::Label::kStatic)
        output_map_.prefetch(returns_W_[ahead]);
      const PointLabel label = dynamic::to_point_label(labels_[i]);
      result_.labels[input_index_[i]] = static_cast<std::uint8_t>(label);
      if (label == PointLabel::kDynamic) ++result_.counts.dynamic;
      if (labels_[i] == dynamic::Label::kPending) ++result_.counts.pending;
      if (label == PointLabel::kDynamic && tests_seen_again())
        seen_again_.hold({next_scan_id_, input_index_[i]}, returns_W_[i]);
      if (label != PointLabel::kStatic) continue;
      add_to_output_map(returns_W_[i], intensity_[i], {next_scan_id_, input_index_[i]});
    }
    if (settings_.dynamic) collect_released();
    if (estimator_) {
      // The update's own downsampled static points, placed with the updated pose (the first
      // scan built the map already), and the late static points of earlier scans unless the
      // map took them while they were pending.
      if (!map_built_this_frame_) estimator_->insert_update_points();
      if (!late_static_.empty() && !maps_pending()) estimator_->insert(late_static_);
    }
    if (filters_visibility()) test_visibility();
    output_map_.maintain(T_upd_.translation().cast<float>());
  }

  /// returns_W_ = this scan's valid points placed with the updated pose, once per frame for
  /// the output map, the visibility tests and their near-dynamic cells.
  void place_with_updated_pose() {
    const Eigen::Isometry3f correction = (T_upd_ * T_pred_.inverse()).cast<float>();
    returns_W_.resize(world_.size());
    for (std::size_t i = 0; i < world_.size(); ++i) returns_W_[i] = correction * world_[i];
  }

  bool filters_visibility() const { return settings_.dynamic && settings_.visibility.enabled; }
  bool tests_seen_again() const { return filters_visibility() && settings_.seen_again.enabled; }

  /// The cells next to this frame's dynamic points: new map points there wait for the
  /// visibility test, the others enter the output map at once.
  void mark_near_dynamic() {
    const map::VisibilityFilterSettings& v = settings_.visibility;
    near_dynamic_.clear();
    if (v.near_dynamic_cell <= 0.0) return;
    const auto inv = static_cast<float>(1.0 / v.near_dynamic_cell);
    dynamic_cells_.clear();
    for (std::size_t i = 0; i < labels_.size(); ++i) {
      const bool mover = labels_[i] == dynamic::Label::kDynamic ||
                         (v.near_pending && labels_[i] == dynamic::Label::kPending);
      if (!mover) continue;
      const Eigen::Vector3f& p = returns_W_[i];
      dynamic_cells_.try_emplace(search::voxel_of(p.x(), p.y(), p.z(), inv), 1);
    }
    dynamic_cells_.for_each([&](const VoxelKey& k, std::uint8_t) {
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            near_dynamic_.try_emplace({k.x + dx, k.y + dy, k.z + dz}, 1);
    });
  }
  bool waits(const Eigen::Vector3f& p, bool late) const {
    if (!filters_visibility()) return false;
    const double cell = settings_.visibility.near_dynamic_cell;
    if (late || cell <= 0.0) return true;
    const auto inv = static_cast<float>(1.0 / cell);
    return near_dynamic_.find(search::voxel_of(p.x(), p.y(), p.z(), inv)) != nullptr;
  }

  /// This scan (every valid return, at the updated pose) tests the points that wait; those
  /// whose wait ended reach the output map, or free their voxel when seen through.
  void test_visibility() {
    const Eigen::Vector3f origin = (T_upd_ * calib_.lidar.T_imu_lidar).translation().cast<float>();
    kept_.clear();
    dropped_.clear();
    visibility_.end_frame(origin, returns_W_.data(), returns_W_.size(), kept_, dropped_);
    publish(kept_, dropped_);
    if (tests_seen_again()) test_seen_again(origin);
  }

  /// This scan's static returns test the dynamic points that wait: only a static return can
  /// see a point again (a mover's own later returns are labelled dynamic).
  void test_seen_again(const Eigen::Vector3f& origin) {
    static_returns_W_.clear();
    for (std::size_t i = 0; i < labels_.size(); ++i)
      if (labels_[i] == dynamic::Label::kStatic) static_returns_W_.push_back(returns_W_[i]);
    confirmed_.clear();
    unconfirmed_.clear();
    seen_again_.end_frame(origin, static_returns_W_.data(), static_returns_W_.size(), confirmed_,
                          unconfirmed_);
    for (const PointOrigin& o : confirmed_)
      result_.late_labels.push_back({o.scan_id, o.input_index, PointLabel::kStatic});
    result_.counts.seen_again += confirmed_.size();
  }

  /// A seen-through point was a mover the detector missed: its voxel is freed and its label
  /// turns dynamic, so the labels agree with the map.
  void publish(const std::vector<HeldPoint>& kept, const std::vector<HeldPoint>& dropped) {
    for (const HeldPoint& h : kept) emit(h.point);
    for (const HeldPoint& h : dropped) {
      output_map_.forget(h.point.p);
      result_.late_labels.push_back({h.origin.scan_id, h.origin.input_index, PointLabel::kDynamic});
    }
    result_.counts.map_seen_through += dropped.size();
  }

  void emit(const map::ColoredPoint& p) {
    result_.new_map_points.push_back(p);
    ++result_.counts.map_points;
    if (p.camera_colored()) ++result_.counts.camera_colored;
  }

  /// Late fates of earlier scans: static ones join both maps, all rewrite labels.
  void collect_released() {
    for (const dynamic::ReleasedPoint& r : detector_.released()) {
      const ScanIndex* scan = find_scan_index(r.scan_id);
      if (scan == nullptr || r.index >= scan->input_index.size()) continue;
      const PointLabel label = dynamic::to_point_label(dynamic::to_label(r.fate));
      result_.late_labels.push_back({r.scan_id, scan->input_index[r.index], label});
      if (r.fate == dynamic::Fate::kStatic) {
        ++result_.counts.late_static;
        late_static_.push_back(r.p);
        add_to_output_map(r.p, -1.0f, {r.scan_id, scan->input_index[r.index]}, true);
      } else if (r.fate == dynamic::Fate::kDynamic) {
        ++result_.counts.late_dynamic;
      } else {
        ++result_.counts.discarded;
      }
    }
  }

  /// `late`: a point decided late (it waited in the queue; it always waits here too).
  void add_to_output_map(const Eigen::Vector3f& p, float intensity, const PointOrigin& origin,
                         bool late = false) {
    if (!output_map_.try_insert(p)) return;
    map::ColoredPoint cp;
    cp.p = p;
    if (camera_ && camera_->color(p, cp.rgb))
      cp.color_stamp_ns = camera_->image_stamp();
    else
      cp.rgb = gray_from_intensity(intensity);
    if (waits(p, late))
      visibility_.hold({cp, origin}, p);
    else
      emit(cp);
  }

  /// Without a camera the map is shaded by intensity, scaled by the first scan's 95th
  /// percentile so that any sensor's unit gives a readable picture.
  std::array<std::uint8_t, 3> gray_from_intensity(float intensity) {
    if (intensity_scale_ <= 0.0f) intensity_scale_ = reference_intensity();
    const float v = intensity < 0.0f ? 0.5f : std::min(1.0f, intensity / intensity_scale_);
    const auto g = static_cast<std::uint8_t>(40.0f + 215.0f * v);
    return {g, g, g};
  }

  float reference_intensity() const {
    if (intensity_.empty()) return 1.0f;
    std::vector<float> sorted(intensity_);
    const auto k = static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    return sorted[static_cast<std::size_t>(k)] > 0.0f ? sorted[static_cast<std::size_t>(k)] : 1.0f;
  }

  void remember_scan_index() {
    const std::size_t keep = static_cast<std::size_t>(settings_.detector.queue.max_retries) + 3;
    ScanIndex entry;
    if (recent_scans_.size() >= keep) {
      entry = std::move(recent_scans_.front());
      recent_scans_.pop_front();
    }
    entry.scan_id = next_scan_id_;
    entry.input_index.assign(input_index_.begin(), input_index_.end());
    recent_scans_.push_back(std::move(entry));
  }

  const ScanIndex* find_scan_index(std::uint64_t id) const {
    for (const ScanIndex& s : recent_scans_)
      if (s.scan_id == id) return &s;
    return nullptr;
  }

  Calibration calib_;
  Settings settings_;
  std::optional<KnownPoses> known_poses_;
  std::unique_ptr<Estimator> estimator_;
  std::unique_ptr<CameraBranch<CameraModel>> camera_;
  dynamic::DynamicDetector<> detector_;
  map::ColoredMap output_map_;
  map::VisibilityFilter<HeldPoint> visibility_;
  map::VisibilityFilter<PointOrigin> seen_again_;  ///< dynamic points waiting to be seen again
  std::vector<Eigen::Vector3f> static_returns_W_;
  std::vector<PointOrigin> confirmed_, unconfirmed_;
  lidar::RangeFilterSettings range_;

  std::optional<TimeNs> clock_origin_;
  std::uint64_t next_scan_id_ = 0;
  Eigen::Isometry3d T_pred_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_upd_ = Eigen::Isometry3d::Identity();
  float intensity_scale_ = 0.0f;

  // Per-frame buffers, reused.
  lio::Prediction prediction_;
  std::vector<Eigen::Vector3f> world_;
  std::vector<double> times_;
  std::vector<float> intensity_;
  std::vector<std::uint32_t> input_index_;
  std::vector<dynamic::Label> labels_;
  std::vector<std::uint8_t> use_mask_;
  std::vector<Eigen::Vector3f> late_static_;
  CameraRoles camera_roles_;
  std::vector<Eigen::Vector3f> static_W_, masked_W_, patch_masked_W_;
  std::vector<Eigen::Vector3f> returns_W_;  ///< world_ with the updated pose (update_maps)
  std::vector<HeldPoint> kept_, dropped_;
  search::VoxelHashMap<std::uint8_t> dynamic_cells_, near_dynamic_;
  std::array<map::Neighbor, map::VoxelMap::kMaxK> neighbors_{};
  bool map_built_this_frame_ = false;
  PipelineHealth run_health_;
  std::optional<TimeNs> last_image_ns_;
  std::optional<TimeNs> last_scan_end_;  ///< latest end of a processed scan
  std::vector<StampedPose> gap_poses_;   ///< camera-only frames since the last result
  FrameTiming gap_timing_;               ///< their VIO time, reported with the next frame
  bool in_camera_gap_ = false;
  int restarts_seen_ = 0;
  std::optional<TimeNs> last_pose_ns_;
  Eigen::Vector3d last_pose_p_ = Eigen::Vector3d::Zero();
  double rest_ = 0.0;
  std::deque<ScanIndex> recent_scans_;
  FrameResult result_;
};

}  // namespace dlivo::pipeline
