// Member definitions of lio::Estimator (included at the end of lio/estimator.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>

#include <dlivo/lio/estimator.hpp>

namespace dlivo::lio {

template <typename State_>
EstimatorT<State_>::EstimatorT(const Calibration& calib, const Settings& settings)
    : calib_(calib),
      s_(settings),
      range_(settings.range),
      propagator_(imu::ImuNoise::from(calib.imu)),
      map_(settings.map),
      p2p_(settings.point_to_plane),
      downsampler_(settings.downsample_voxel) {
  DLIVO_ENSURE(s_.max_iterations >= 1, "lio::Estimator: max_iterations must be at least 1");
  DLIVO_ENSURE(s_.init.window >= 0.0,
               "lio::Estimator: the initialisation window must not be negative");
  if (s_.range_from_calibration) {
    range_.min_range = static_cast<float>(calib.lidar.min_range);
    range_.max_range = static_cast<float>(calib.lidar.max_range);
  }
  filter_.settings().max_iterations = s_.max_iterations;
  filter_.settings().convergence_threshold = s_.convergence_threshold;
}

template <typename State_>
void EstimatorT<State_>::add_imu(const ImuSample& sample) {
  double gap = 0.0;
  if (!imu_.push(sample, gap)) {
    ++health_.imu_rejected;
    return;
  }
  if (gap > s_.max_imu_gap) {
    ++health_.imu_gaps;
    health_.longest_imu_gap = std::max(health_.longest_imu_gap, gap);
  }
  const double rate = sample.gyro.norm();
  health_.peak_rotation_rate = std::max(health_.peak_rotation_rate, rate);
  if (rate > s_.fast_rotation_rate && !in_fast_rotation_) ++health_.fast_rotations;
  in_fast_rotation_ = rate > s_.fast_rotation_rate;
  // LiDAR dropout: keep the buffer short by propagating its old part on IMU only. The state
  // stays half of max_imu_buffer behind the newest sample, so a late scan is still predicted.
  if (initialised_ && imu_.span() > s_.max_imu_buffer) {
    const TimeNs keep = imu_.back().stamp_ns - s_to_ns(0.5 * s_.max_imu_buffer);
    if (keep > t_state_) {
      propagate(keep, false);
      ++health_.imu_only_steps;
    }
  }
}

template <typename State_>
Eigen::Isometry3d EstimatorT<State_>::pose() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = filter_.state().template get<imu::Rotation>().matrix();
  T.translation() = filter_.state().template get<imu::Position>().vec();
  return T;
}

template <typename State_>
bool EstimatorT<State_>::try_initialise(const LidarScan& scan) {
  // The window must be covered by IMU readings up to the scan end.
  if (imu_.empty() ||
      seconds_between(imu_.front().stamp_ns, std::min(imu_.back().stamp_ns, scan.end_ns)) <
          0.9 * s_.init.window)
    return false;
  const auto readings = imu_.readings(t0_, calib_.imu.accel_scale);
  const imu::StaticInitResult init = imu::static_initialize(readings, s_.init);
  if (!init.initialized) return false;
  health_.static_start = init.is_static;
  health_.init_message = init.message;
  State x = imu::make_initial_state<State>(init);
  Covariance P = imu::make_initial_covariance<State>(s_.init_uncertainty);
  if constexpr (State::template contains<imu::InverseExposure>()) {
    constexpr int o = State::template offset<imu::InverseExposure>();
    x.template get<imu::InverseExposure>()[0] = s_.init_exposure;
    P(o, o) = s_.init_exposure_std * s_.init_exposure_std;
  }
  filter_.reset(x, P);
  // The state holds from the scan start (or the first reading, if later): the first scan is
  // then compensated with the IMU like every other.
  t_state_ = std::max(scan.start_ns, imu_.front().stamp_ns);
  initialised_ = true;
  good_x_ = x;  // the rest pose is the first good state a restart can return to
  good_t_ = t_state_;
  rotation_since_good_.setIdentity();
  have_good_ = true;
  return true;
}

template <typename State_>
bool EstimatorT<State_>::note_scan(const LidarScan& scan) {
  // A scan not ending after the previous one is a duplicate or arrived out of order: the
  // state has moved past it, and its points would be compensated with the wrong motion.
  if (have_last_scan_ && scan.end_ns <= last_scan_end_) {
    ++health_.scans_rejected;
    return false;
  }
  if (have_last_scan_) {
    const double gap = seconds_between(last_scan_end_, scan.start_ns);
    if (gap > s_.max_lidar_gap) {
      ++health_.lidar_gaps;
      health_.longest_lidar_gap = std::max(health_.longest_lidar_gap, gap);
    }
  }
  last_scan_end_ = scan.end_ns;
  have_last_scan_ = true;
  for (const LidarPoint& pt : scan.points)
    if (!pt.p.allFinite()) ++health_.nonfinite_points;
  return true;
}

template <typename State_>
bool EstimatorT<State_>::check_health() {
  if (!initialised_ || !s_.divergence.enabled) return false;
  const DivergenceSettings& d = s_.divergence;
  const State& x = filter_.state();
  const Covariance& P = filter_.covariance();
  const Eigen::Vector3d v = x.template get<imu::Velocity>().vec();
  constexpr int kP = State::template offset<imu::Position>();
  const double pos_var = P.template block<3, 3>(kP, kP).diagonal().maxCoeff();
  char reason[160] = {0};
  if (!P.allFinite() || !v.allFinite() || !x.template get<imu::Position>().vec().allFinite() ||
      !x.template get<imu::Rotation>().matrix().allFinite())
    std::snprintf(reason, sizeof reason, "non-finite state or covariance");
  else if (v.norm() > d.max_speed)
    std::snprintf(reason, sizeof reason, "speed %.1f m/s above %.1f m/s", v.norm(), d.max_speed);
  else if (pos_var > d.max_position_std * d.max_position_std)
    std::snprintf(reason, sizeof reason, "position std %.1f m above %.1f m", std::sqrt(pos_var),
                  d.max_position_std);
  if (reason[0] == 0) return false;
  restart(reason);
  return true;
}

template <typename State_>
void EstimatorT<State_>::restart(const std::string& reason) {
  ++health_.divergences;
  health_.last_divergence = reason;
  // Back to the last confirmed state, moved on with its own velocity over the time lost:
  // biases and gravity were fine then, and the map still holds the scene around that pose.
  State x = good_x_;
  if (rotation_since_good_.allFinite()) {
    using Rot = std::decay_t<decltype(x.template get<imu::Rotation>())>;
    x.template get<imu::Rotation>() =
        Rot(Eigen::Matrix3d(x.template get<imu::Rotation>().matrix() * rotation_since_good_));
  }
  const double dt = seconds_between(good_t_, t_state_);
  Eigen::Vector3d& p = x.template get<imu::Position>().vec();
  const Eigen::Vector3d v = x.template get<imu::Velocity>().vec();
  if (dt > 0.0 && (v * dt).allFinite()) p += v * dt;
  const DivergenceSettings& d = s_.divergence;
  imu::InitialUncertainty u = s_.init_uncertainty;
  u.rotation = d.restart_rotation_std;
  u.position = d.restart_position_std;
  u.velocity = d.restart_velocity_std;
  Covariance P = imu::make_initial_covariance<State>(u);
  if constexpr (State::template contains<imu::InverseExposure>()) {
    constexpr int o = State::template offset<imu::InverseExposure>();
    P(o, o) = s_.init_exposure_std * s_.init_exposure_std;
  }
  filter_.reset(x, P);
  inconsistent_run_ = 0;
  ++health_.restarts;
  // A second restart without a consistent scan in between: the last good pose does not fit
  // the map either (lost in an unmapped place, or the map itself is wrong). Start a new map
  // from the next scan, as at initialisation: local odometry again instead of none.
  if (++restarts_in_a_row_ >= 2) {
    map_.clear();
    ++health_.map_resets;
  }
}

template <typename State_>
void EstimatorT<State_>::judge(UpdateResult& res) {
  const DivergenceSettings& d = s_.divergence;
  if (!d.enabled || res.map_initialised || res.update_points < d.min_points_to_judge) return;
  res.consistent = res.match_share >= d.min_match_share &&
                   res.normalised_innovation <= d.max_normalised_innovation;
  if (!res.consistent) {
    ++health_.inconsistent_scans;
    // A single odd scan still joins the map (a new area, a turn: skipping it would leave the
    // map behind the sensor); from the second in a row the pose is doubtful and the scan
    // stays out, so the map a restart returns to is not corrupted.
    scan_inconsistent_ = ++inconsistent_run_ >= 2;
    if (inconsistent_run_ >= d.inconsistent_scans) {
      restart(std::to_string(inconsistent_run_) + " consecutive scans inconsistent with the map");
      return;
    }
  } else {
    inconsistent_run_ = 0;
    restarts_in_a_row_ = 0;
    if (res.updated) {
      good_x_ = filter_.state();
      good_t_ = t_state_;
      rotation_since_good_.setIdentity();
    }
  }
  check_health();
}

template <typename State_>
void EstimatorT<State_>::propagate(TimeNs stamp, bool record) {
  if (stamp <= t_state_ || imu_.empty()) {
    if (record && stamp <= t_state_) {  // nothing to integrate: one node at the state
      history_.clear();
      State x = filter_.state();
      imu::MotionSample node;
      imu::Propagator<State>::step(x,
                                   imu::Propagator<State>::interpolate(
                                       imu_.readings(t0_, calib_.imu.accel_scale), clock(t_state_)),
                                   0.0, nullptr, nullptr, &node);
      node.t = clock(t_state_);
      history_.push(node);
    }
    return;
  }
  if (record) history_.clear();
  const Eigen::Matrix3d R_before = filter_.state().template get<imu::Rotation>().matrix();
  propagator_.propagate(filter_, imu_.readings(t0_, calib_.imu.accel_scale), clock(t_state_),
                        clock(stamp), record ? &history_ : nullptr);
  // The gyro's rotation since the last good state: propagation increments only, so a bad
  // update or a corrupted attitude does not enter it; a restart turns the good pose by it.
  rotation_since_good_ =
      rotation_since_good_ *
      (R_before.transpose() * filter_.state().template get<imu::Rotation>().matrix());
  if constexpr (State::template contains<imu::InverseExposure>()) {
    // The propagation carries tau unchanged; its random walk lets it drift between images.
    constexpr int o = State::template offset<imu::InverseExposure>();
    Covariance P = filter_.covariance();
    P(o, o) += s_.exposure_random_walk * s_.exposure_random_walk * seconds_between(t_state_, stamp);
    filter_.set_covariance(P);
  }
  t_state_ = stamp;
  imu_.drop_before(stamp);
}

template <typename State_>
void EstimatorT<State_>::propagate_to(TimeNs stamp) {
  if (!initialised_) return;
  propagate(stamp, false);
  ++health_.imu_only_steps;
}

template <typename State_>
bool EstimatorT<State_>::predict_to(TimeNs stamp) {
  if (!initialised_ || stamp <= t_state_ || imu_.empty() || imu_.back().stamp_ns < stamp)
    return false;
  have_scan_ = false;
  propagate(stamp, false);
  check_health();
  have_step_ = true;
  return true;
}

template <typename State_>
bool EstimatorT<State_>::predict(const LidarScan& scan, Prediction& out) {
  DLIVO_ENSURE(scan.end_ns >= scan.start_ns, "lio::Estimator::predict: scan ends before it starts");
  if (!have_t0_) {
    t0_ = scan.start_ns;
    have_t0_ = true;
  }
  have_scan_ = have_step_ = false;
  if (!note_scan(scan)) return false;
  if (!initialised_ && !try_initialise(scan)) return false;
  if (imu_.empty() || imu_.back().stamp_ns < scan.end_ns) ++health_.imu_lagging_scans;
  propagate(scan.end_ns, true);
  if (check_health()) propagate(scan.end_ns, true);  // the restart's one-node track
  out.T_WB = pose();
  out.stamp_ns = scan.end_ns;
  out.time = clock(scan.end_ns);
  lidar::range_filter(scan.points, range_, valid_);
  if (valid_.empty()) ++health_.empty_scans;
  lidar::undistort(scan, valid_, clock(scan.start_ns), history_.samples(), out.T_WB,
                   calib_.lidar.T_imu_lidar, points_);
  out.points = points_;
  have_scan_ = have_step_ = true;
  return true;
}

template <typename State_>
UpdateResult EstimatorT<State_>::update(const std::vector<std::uint8_t>& use_mask) {
  UpdateResult res;
  scan_inconsistent_ = false;
  if (!have_scan_) return res;
  // Every per-scan buffer is reserved to the scan size: no allocation once the largest scan
  // has been seen.
  selected_.clear();
  selected_use_.clear();
  selected_.reserve(points_.size());
  selected_use_.reserve(points_.size());
  update_points_.reserve(points_.size());
  update_maps_.reserve(points_.size());
  world_.reserve(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const std::uint32_t idx = points_[i].index;
    const std::uint8_t use = use_mask.empty()        ? std::uint8_t{kRegisterAndMap}
                             : idx < use_mask.size() ? use_mask[idx]
                                                     : std::uint8_t{kUnused};
    if (use == kUnused) continue;
    selected_.push_back(static_cast<std::uint32_t>(i));
    selected_use_.push_back(use);
  }
  res.selected_points = static_cast<int>(selected_.size());
  downsampler_.select(
      selected_.size(),
      [&](std::size_t j) -> const Eigen::Vector3f& { return points_[selected_[j]].p; }, down_);
  update_points_.clear();
  update_maps_.clear();
  float farthest = 0.0f;
  for (const std::uint32_t j : down_) {
    update_points_.push_back(points_[selected_[j]].p);
    update_maps_.push_back(selected_use_[j] == kRegisterAndMap ? 1 : 0);
    farthest = std::max(farthest, update_points_.back().norm());
  }
  res.update_points = static_cast<int>(update_points_.size());

  if (map_.empty()) {  // the first scan is the map
    const Eigen::Isometry3d T = pose();
    world_.clear();
    for (std::size_t j = 0; j < selected_.size(); ++j)
      if (selected_use_[j] == kRegisterAndMap)
        world_.push_back((T * points_[selected_[j]].p.cast<double>()).cast<float>());
    if (enough_for_first_map(world_.size())) map_.insert(world_, T.translation());
    res.map_initialised = !map_.empty();
    return res;
  }

  constexpr int kPose = State::template offset<imu::Rotation>();
  static_assert(State::template offset<imu::Position>() == kPose + 3,
                "lio::Estimator: the pose block must be [dtheta, dp] in consecutive columns");
  Eigen::Matrix3d R_assoc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_assoc = Eigen::Vector3d::Zero();
  bool enough = true;
  auto model = [&](const State& x, filter::NormalEquations<double, State::DoF>& eq) {
    const Eigen::Matrix3d R = x.template get<imu::Rotation>().matrix();
    const Eigen::Vector3d p = x.template get<imu::Position>().vec();
    const double moved =
        (p - p_assoc).norm() + Eigen::AngleAxisd(R_assoc.transpose() * R).angle() * farthest;
    if (eq.iteration() == 0 || moved > s_.reassociate_distance) {
      p2p_.associate(
          map_, update_points_.size(),
          [&](std::size_t i) -> const Eigen::Vector3f& { return update_points_[i]; }, R, p,
          eq.iteration() == 0 ? s_.first_association_gate : 0.0);
      R_assoc = R;
      p_assoc = p;
      ++res.associations;
      if (eq.iteration() == 0 && !update_points_.empty())
        res.match_share =
            static_cast<double>(p2p_.matches().size()) / static_cast<double>(update_points_.size());
      if (eq.iteration() == 0 && static_cast<int>(p2p_.matches().size()) < s_.min_residuals) {
        enough = false;
        return;  // no rows: the filter keeps the prediction
      }
    }
    const double gate =
        eq.iteration() == 0 ? s_.first_association_gate : s_.point_to_plane.max_residual;
    double sum2 = 0.0, nis = 0.0;
    int used = 0;
    for (const PlaneMatch& m : p2p_.matches()) {
      const Eigen::Vector3d pb = update_points_[m.point].cast<double>();
      const Eigen::Vector3d n = m.normal.cast<double>();
      const double r = n.dot(R * pb + p) + static_cast<double>(m.offset);
      if (std::abs(r) > gate) continue;
      eq.add(kPose, point_to_plane_jacobian<double>(pb, R, n), r, static_cast<double>(m.weight));
      sum2 += r * r;
      nis += static_cast<double>(m.weight) * r * r;
      ++used;
    }
    if (eq.iteration() == 0) res.normalised_innovation = used > 0 ? nis / used : 0.0;
    res.residuals = used;
    res.rms_residual = used > 0 ? std::sqrt(sum2 / used) : 0.0;
  };
  const filter::UpdateReport rep = filter_.update(model);
  if (!enough || !rep.updated) {
    ++health_.skipped_updates;
    judge(res);
    return res;
  }
  res.updated = true;
  const Eigen::Matrix3d Ht = p2p_.normal_equations().H.bottomRightCorner<3, 3>();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Ht);
  res.weakest_translation_std = 1.0 / std::sqrt(std::max(eig.eigenvalues()[0], 1e-12));
  res.weakest_translation_axis = eig.eigenvectors().col(0);
  res.iterations = rep.iterations;
  res.converged = rep.converged;
  judge(res);
  return res;
}

template <typename State_>
Eigen::Isometry3d EstimatorT<State_>::motion_offset(TimeNs stamp) const {
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  if (history_.empty() || stamp == t_state_) return offset;
  std::size_t hint = 0;
  Eigen::Quaterniond q_end, q_t;
  Eigen::Vector3d p_end, p_t;
  lidar::pose_on_track(history_.samples(), clock(t_state_), hint, q_end, p_end);
  lidar::pose_on_track(history_.samples(), clock(stamp), hint, q_t, p_t);
  offset.linear() = (q_end.conjugate() * q_t).toRotationMatrix();
  offset.translation() = q_end.conjugate() * (p_t - p_end);
  return offset;
}

template <typename State_>
void EstimatorT<State_>::insert(const std::vector<Eigen::Vector3f>& world_points) {
  if (scan_inconsistent_) return;  // placed with a pose the map disagreed with
  if (map_.empty() && !enough_for_first_map(world_points.size())) return;
  map_.insert(world_points, filter_.state().template get<imu::Position>().vec());
}

template <typename State_>
void EstimatorT<State_>::insert_update_points() {
  // A scan inconsistent with the map is placed with a doubtful pose: inserting it would
  // corrupt the map that a restart relies on.
  if (scan_inconsistent_) return;
  if (map_.empty()) return;  // update() judged these points too few for the first map
  const Eigen::Isometry3d T = pose();
  world_.clear();
  for (std::size_t i = 0; i < update_points_.size(); ++i)
    if (update_maps_[i] != 0)
      world_.push_back((T * update_points_[i].cast<double>()).cast<float>());
  map_.insert(world_, T.translation());
}

}  // namespace dlivo::lio
