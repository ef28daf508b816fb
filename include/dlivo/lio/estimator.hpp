// lio::Estimator: the LiDAR-inertial odometry stage of the pipeline. IMU propagation to the
// scan end, motion compensation, the iterated point-to-plane update against the long-term
// static map, and the map itself.
//
// Per scan the pipeline calls
//   add_imu(...)             for every IMU sample up to (at least) the scan end;
//   predict(scan, pred)      propagate to the scan end, undistort: body-frame points at scan
//                            end with their input indices, and the predicted T_WB;
//   update(use_mask)         iterated update with the selected points (the dynamic detector
//                            decides which; an empty mask selects all of them); points
//                            marked kRegisterOnly correct the pose but never enter the map;
//   insert(world_points)     grow the long-term map with the static points (or
//                            insert_update_points() for the downsampled points of update()).
// The first scan after initialisation builds the map from itself (update() does it).
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include <dlivo/core/calibration.hpp>
#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/filter/ieskf.hpp>
#include <dlivo/imu/imu_state.hpp>
#include <dlivo/imu/motion_history.hpp>
#include <dlivo/imu/propagation.hpp>
#include <dlivo/imu/static_init.hpp>
#include <dlivo/lidar/downsample.hpp>
#include <dlivo/lidar/range_filter.hpp>
#include <dlivo/lidar/undistort.hpp>
#include <dlivo/lio/detail/imu_stream.hpp>
#include <dlivo/lio/health.hpp>
#include <dlivo/lio/point_to_plane.hpp>
#include <dlivo/map/voxel_map.hpp>

namespace dlivo::lio {

struct EstimatorSettings {
  /// Range limits; min/max are taken from the calibration unless overridden here [m].
  lidar::RangeFilterSettings range;
  bool range_from_calibration = true;   ///< use Calibration::lidar.min/max_range
  double downsample_voxel = 0.5;        ///< voxel of the scan downsampling before the update [m]
  map::VoxelMapSettings map;            ///< the long-term map
  PointToPlaneSettings point_to_plane;  ///< association and residual weighting
  int max_iterations = 5;               ///< IESKF iterations per scan []
  double convergence_threshold = 1e-3;  ///< increment below which iterating stops [rad, m, ...]
  /// An iteration re-associates (new knn + plane fits) when any point may have moved more than
  /// this since the last association (|dp| + |dtheta| * farthest point); otherwise it keeps the
  /// planes and only re-evaluates residuals and Jacobians [m].
  double reassociate_distance = 0.01;
  int min_residuals = 20;  ///< fewer matched points: no update this scan []
  /// Residual gate of the first association of a scan, at the predicted pose [m]. Wider than
  /// point_to_plane.max_residual, which applies from the second iteration on (to new
  /// associations and to kept planes alike), so a poor prediction still finds its planes while
  /// the converged solution ignores wrong ones.
  double first_association_gate = 0.5;
  /// The first map is built from a scan only when at least this share of its points may enter
  /// the map (kRegisterAndMap); until then scans wait, on the IMU [0..1]. With the delayed
  /// re-evaluation the first sweeps decide almost nothing (in a crowd, 92 of 32,768 points in
  /// the third sweep): a map of a few planes would anchor the next update, and its few
  /// residuals would pull it off by centimetres.
  double min_first_map_share = 0.1;
  /// Static initialisation (imu::static_initialize); its window is the IMU span averaged
  /// before the first scan can be predicted [s]: longer gives a better gyro bias, shorter
  /// gives poses sooner (the filter refines the bias while the scans hold the rotation).
  imu::StaticInitSettings init{0.1};
  double max_imu_gap = 0.05;  ///< larger gaps between IMU samples are reported [s]
  /// Larger gaps from one scan's end to the next one's start are reported as dropouts [s].
  double max_lidar_gap = 0.25;
  /// Gyro rates above this are reported as a fast rotation (motion blur in the scans, the
  /// IMU's own range for cheap parts) [rad/s].
  double fast_rotation_rate = 5.0;
  DivergenceSettings divergence;  ///< divergence checks and the restart after one
  /// Without scans the IMU buffer is propagated on IMU only once it spans more than this [s].
  double max_imu_buffer = 2.0;
  /// Initial standard deviations of the error state (rad, m, m/s, rad/s, m/s^2, rad).
  imu::InitialUncertainty init_uncertainty{0.01, 1e-3, 0.05, 0.01, 0.1, 0.01, 1.0};
  /// States with the inverse exposure time tau (imu::ImuExposureState) only: its initial
  /// value [1/exposure unit: 1 = the first image's exposure], its initial standard deviation
  /// and its random walk [1/sqrt(s)], which lets tau follow an auto-exposure camera. The
  /// first image's references are taken at the initial tau, so only ratios matter.
  double init_exposure = 1.0;
  double init_exposure_std = 0.05;
  double exposure_random_walk = 0.02;
};

/// What predict() hands to the pipeline.
struct Prediction {
  std::vector<lidar::UndistortedPoint> points;             ///< valid returns, scan-end body frame
  Eigen::Isometry3d T_WB = Eigen::Isometry3d::Identity();  ///< predicted pose at scan end
  TimeNs stamp_ns = 0;                                     ///< scan end
  double time = 0.0;                                       ///< scan end on the estimator clock [s]
};

/// Entries of update()'s use mask.
enum PointUse : std::uint8_t {
  kUnused = 0,          ///< not in the update (a mover)
  kRegisterAndMap = 1,  ///< in the update, and in the map after it (static)
  kRegisterOnly = 2,    ///< in the update only (undecided: it may still turn out a mover)
};

/// What update() did.
struct UpdateResult {
  bool updated = false;          ///< the state was corrected
  bool map_initialised = false;  ///< this scan built the map (first scan)
  int selected_points = 0;       ///< after the mask
  int update_points = 0;         ///< after downsampling
  int residuals = 0;             ///< matched points at the last iteration
  int iterations = 0;
  int associations = 0;  ///< iterations that searched the map
  bool converged = false;
  double rms_residual = 0.0;  ///< unweighted, of the residuals used at the last iteration [m]
  /// Standard deviation the scan alone allows along its least constrained translation
  /// direction (from the point-to-plane information, rotation held fixed) [m]: large values
  /// flag geometric degeneracy (a corridor, a single wall).
  double weakest_translation_std = 0.0;
  Eigen::Vector3d weakest_translation_axis = Eigen::Vector3d::Zero();  ///< world frame
  /// The innovation at the predicted pose (first association): the share of update points
  /// that found a plane, and sum(w r^2) / n over those residuals (about 1 when consistent).
  double match_share = 0.0;
  double normalised_innovation = 0.0;
  bool consistent = true;  ///< not judged inconsistent (DivergenceSettings)
};

/// The estimator over an IMU state: imu::ImuState for the LIO (17 DoF), or
/// imu::ImuExposureState (18 DoF: the inverse exposure time of the camera appended) when a
/// photometric model joins through update_with(). The extra column has no LiDAR rows, so the
/// LIO alone gives the same poses with either state.
template <typename State_ = imu::ImuState>
class EstimatorT {
  static_assert(imu::is_imu_state_v<State_>,
                "lio::EstimatorT<State>: State must hold the six IMU components (imu_state.hpp).");

 public:
  using State = State_;
  using Covariance = Eigen::Matrix<double, State::DoF, State::DoF>;
  using Settings = EstimatorSettings;

  explicit EstimatorT(const Calibration& calib, const Settings& settings = {});

  /// Buffers one IMU sample (raw units are scaled by calib.imu.accel_scale).
  void add_imu(const ImuSample& sample);

  /// Propagates to the scan end and motion-compensates the scan. False (and `out` untouched)
  /// until the IMU allows the static initialisation.
  bool predict(const LidarScan& scan, Prediction& out);

  /// Iterated point-to-plane update with the points of the last predict() whose input index
  /// i has use_mask[i] != kUnused (use_mask empty: all, as kRegisterAndMap). On the first scan
  /// builds the map from the kRegisterAndMap points instead.
  UpdateResult update(const std::vector<std::uint8_t>& use_mask = {});

  /// Adds world points (static only) to the long-term map, seen from the current position.
  /// Both insertions skip the scan when the last update() judged it the second or later of a
  /// run of scans inconsistent with the map.
  void insert(const std::vector<Eigen::Vector3f>& world_points);
  /// Adds the downsampled kRegisterAndMap points of the last update(), placed with the updated
  /// pose.
  void insert_update_points();

  /// Checks the state now (finite, speed, covariance; DivergenceSettings) and restarts the
  /// filter from the last good pose when it fails; true when it restarted. predict() and
  /// update() call it; a caller that changed the state through restore() may too.
  bool check_health();

  /// Propagates on IMU only up to `stamp` (LiDAR dropout); no-op before initialisation.
  void propagate_to(TimeNs stamp);

  /// Propagates to `stamp` for a measurement without a scan (a camera frame in a LiDAR
  /// dropout): update_with() then updates the state at that time, update() does nothing.
  /// False, and the state untouched, before initialisation, when the state is already at or
  /// past `stamp`, or when the buffered IMU does not reach it.
  bool predict_to(TimeNs stamp);

  /// A further iterated update at the current state time with other measurement models
  /// (filter::Ieskf's model interface), after update(): the VIO runs here, sequentially after
  /// the LIO, the LIO posterior being its prior. At most `max_iterations` linearisations, at
  /// least `min_iterations` (see filter::Ieskf::update_iterations). Not updated (report.updated
  /// false) before initialisation or without a predicted scan or predict_to() step.
  template <typename... Models>
  filter::UpdateReport update_with(int max_iterations, int min_iterations, Models&&... models) {
    if (!initialised_ || !have_step_) return {};
    return filter_.update_iterations(max_iterations, min_iterations, models...);
  }

  /// Puts back a state and covariance taken from state() / covariance() at the same time step
  /// (a measurement update judged implausible afterwards is undone this way).
  void restore(const State& x, const Covariance& P) { filter_.reset(x, P); }

  /// Body motion from the state time (the last scan end) to `stamp`, T_B(end)^-1 T_B(stamp),
  /// on the IMU track of the last predict() (extrapolated with its rates outside it). Lets a
  /// camera frame stamped inside the scan be used with the scan-end state.
  Eigen::Isometry3d motion_offset(TimeNs stamp) const;

  /// Inverse exposure time of the state; 1 for states without it.
  double exposure() const {
    if constexpr (State::template contains<imu::InverseExposure>())
      return filter_.state().template get<imu::InverseExposure>()[0];
    else
      return 1.0;
  }

  bool initialised() const { return initialised_; }
  Eigen::Isometry3d pose() const;
  const State& state() const { return filter_.state(); }
  const Covariance& covariance() const { return filter_.covariance(); }
  TimeNs stamp_ns() const { return t_state_; }
  const map::VoxelMap& map() const { return map_; }
  const EstimatorHealth& health() const { return health_; }
  const Settings& settings() const { return s_; }
  /// The propagated body motion over the last scan (for other stages).
  const imu::MotionHistory& motion() const { return history_; }

 private:
  bool try_initialise(const LidarScan& scan);
  bool note_scan(const LidarScan& scan);
  void judge(UpdateResult& res);
  void restart(const std::string& reason);
  void propagate(TimeNs stamp, bool record);
  double clock(TimeNs t) const { return seconds_between(t0_, t); }
  /// Whether `n` map points are enough to start the map with (min_first_map_share of the last
  /// predicted scan; any non-empty set when the scan had no points).
  bool enough_for_first_map(std::size_t n) const {
    return n > 0 &&
           static_cast<double>(n) >= s_.min_first_map_share * static_cast<double>(points_.size());
  }

  Calibration calib_;
  Settings s_;
  lidar::RangeFilterSettings range_;
  imu::Propagator<State> propagator_;
  filter::Ieskf<State> filter_;
  detail::ImuStream imu_;
  map::VoxelMap map_;
  PointToPlane p2p_;
  lidar::VoxelDownsampler downsampler_;
  EstimatorHealth health_;

  bool have_t0_ = false, initialised_ = false, have_scan_ = false;
  bool have_step_ = false;  ///< a predicted scan or predict_to() step: update_with() may run
  TimeNs t0_ = 0, t_state_ = 0;
  std::vector<std::uint32_t> valid_, selected_, down_;
  std::vector<lidar::UndistortedPoint> points_;
  std::vector<Eigen::Vector3f> update_points_, world_;
  std::vector<std::uint8_t> selected_use_;  ///< PointUse of each selected_ point
  std::vector<std::uint8_t> update_maps_;   ///< 1: this update point may enter the map
  imu::MotionHistory history_;
  // Divergence handling: the last state a consistent scan confirmed, and the run of
  // inconsistent scans since.
  bool have_last_scan_ = false, have_good_ = false;
  TimeNs last_scan_end_ = 0, good_t_ = 0;
  State good_x_;
  Eigen::Matrix3d rotation_since_good_ = Eigen::Matrix3d::Identity();  ///< gyro only
  int inconsistent_run_ = 0, restarts_in_a_row_ = 0;
  bool scan_inconsistent_ = false;  ///< the last scan is kept out of the map (judge())
  bool in_fast_rotation_ = false;
};

/// The LIO estimator (17-DoF state).
using Estimator = EstimatorT<imu::ImuState>;
/// The LIVO estimator: the same with the camera's inverse exposure time in the state (18 DoF).
using LivoEstimator = EstimatorT<imu::ImuExposureState>;

}  // namespace dlivo::lio

#include <dlivo/lio/detail/estimator_impl.hpp>
