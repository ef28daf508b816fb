// ROS1 bags without ROS: BagReader reads LiDAR scans, IMU samples and images from a .bag file
// (format 2.0; chunks uncompressed, bz2 or lz4) with the read surface of SequenceReader,
// decoding the messages from their raw bytes. Needs libbz2 and libroslz4, nothing of ROS.
//
// Messages: sensor_msgs/PointCloud2 (any field order, point_step and padding, organized or
// not; per-point time by the PcdTimeOptions rules: Ouster `t` uint32 ns and Velodyne `time`
// float32 s since the scan start, Hesai `timestamp` float64 absolute s, or no time at all),
// livox_ros_driver/CustomMsg and livox_ros_driver2/CustomMsg (offset_time uint32 ns),
// sensor_msgs/Imu, sensor_msgs/Image (rgb8, bgr8, mono8, rgba8, bgra8) and
// sensor_msgs/CompressedImage (JPEG, PNG).
//
// Stamps: by default a cloud's header.stamp is its scan start (the Ouster and Livox driver
// convention) and the scan ends 1 / lidar.rate_hz later, as in a sequence folder; see
// BagScanStamp for drivers that stamp the scan end. IMU and image stamps are header stamps.
//
// Typical use (what dlivo_run does with a .bag input):
//   dlivo::io::BagReaderOptions opts;
//   opts.config = "configs/livox_avia.yaml";  // calibration, topics, IMU unit
//   dlivo::io::BagReader bag("run.bag", opts);
//   for (std::size_t i = 0; i < bag.num_scans(); ++i) bag.load_scan(i, scan, &info);
// Not thread-safe: one reader per thread (it keeps decode buffers, also in const methods).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <dlivo/core/calibration.hpp>
#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/io/calib_yaml.hpp>
#include <dlivo/io/detail/rosbag_config.hpp>
#include <dlivo/io/detail/rosbag_file.hpp>
#include <dlivo/io/detail/rosbag_messages.hpp>
#include <dlivo/io/detail/rosbag_scan.hpp>
#include <dlivo/io/detail/rosbag_topics.hpp>
#include <dlivo/io/image.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/io/sequence.hpp>

namespace dlivo::io {

/// Which instant a point cloud's header.stamp is.
enum class BagScanStamp {
  kHeaderIsStart,  ///< Ouster, Livox (and dlivo's own) drivers: start = stamp
  kHeaderIsEnd,    ///< drivers that stamp the last packet: start = stamp - 1 / rate_hz
};

/// What Livox offset_time counts from.
enum class LivoxTimeBase {
  kHeaderStamp,  ///< header.stamp, as FAST-LIO and FAST-LIVO2 read it (and the drivers set)
  kTimebase,     ///< the message's own `timebase` field [ns]
};

/// Unit of sensor_msgs/Imu linear_acceleration in the bag.
enum class ImuAccelUnit {
  kFromCalibration,   ///< calibration's imu.accel_unit (config `imu: {accel_unit: g}`)
  kMetersPerSecond2,  ///< m/s^2 (the ROS convention)
  kStandardGravity,   ///< g (Livox built-in IMUs), scaled by 9.80665
};

struct BagReaderOptions {
  /// Topics; an empty field takes the config's choice, then auto-detection by type.
  BagTopics topics;
  /// The rig's calibration. When unset, `config` is read for it.
  std::optional<Calibration> calibration;
  /// Config YAML (calib.yaml format plus `topics:`); needed unless `calibration` is set.
  std::filesystem::path config;
  /// Per-point time of PointCloud2 fields (Livox CustomMsg always has offset_time in ns).
  PcdTimeOptions time;
  ImuAccelUnit accel_unit = ImuAccelUnit::kFromCalibration;  ///< unit of the IMU's accelerations
  BagScanStamp scan_stamp = BagScanStamp::kHeaderIsStart;    ///< what a scan's header stamp marks
  /// Livox CustomMsg: point times count from the header stamp or from the message's timebase.
  LivoxTimeBase livox_time_base = LivoxTimeBase::kHeaderStamp;
  CalibrationYamlOptions calibration_yaml;  ///< validation tolerances of the config
};

class BagReader {
 public:
  /// Opens `bag`, selects the topics (see BagTopics), reads every IMU message, and indexes the
  /// scans and images (their data is read by load_scan / load_image). Throws dlivo::Error
  /// naming the bag, the topic and the problem.
  BagReader(const std::filesystem::path& bag, const BagReaderOptions& options)
      : path_(bag), options_(options) {
    DLIVO_ENSURE(options_.calibration || !options_.config.empty(),
                 bag.string() +
                     ": no calibration: give a config YAML (calib.yaml format, "
                     "see docs/rosbag.md) or a Calibration");
    BagTopics topics = options_.topics;
    if (options_.calibration) {
      calib_ = *options_.calibration;
    }
    if (!options_.config.empty()) {
      BagConfig config = read_bag_config(options_.config, options_.calibration_yaml);
      if (!options_.calibration) calib_ = config.calibration;
      if (topics.lidar.empty()) topics.lidar = config.topics.lidar;
      if (topics.imu.empty()) topics.imu = config.topics.imu;
      if (topics.camera.empty()) topics.camera = config.topics.camera;
    }
    bag_.emplace(path_);
    const std::vector<BagTopicInfo> all = detail::topic_infos(*bag_);
    lidar_topic_ = select(all, topics.lidar, BagTopicRole::kLidar, true);
    imu_topic_ = select(all, topics.imu, BagTopicRole::kImu, false);
    camera_topic_ = select(all, topics.camera, BagTopicRole::kCamera, false);
    lidar_kind_ = detail::kind_of(all, lidar_topic_);
    camera_kind_ = detail::kind_of(all, camera_topic_);
    lidar_ = index(lidar_topic_);
    camera_ = index(camera_topic_);
    read_imu();
    period_ns_ = scan_period_ns(calib_.lidar.rate_hz);
  }

  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const Calibration& calibration() const { return calib_; }
  /// Every IMU sample, sorted by stamp (exact duplicate stamps dropped), accel in m/s^2; so
  /// calibration().imu.accel_scale reads 1.
  const std::vector<ImuSample>& imu() const { return imu_; }
  bool has_camera() const { return !camera_topic_.empty(); }
  std::size_t num_scans() const { return lidar_.size(); }
  std::size_t num_images() const { return camera_.size(); }
  const std::string& lidar_topic() const { return lidar_topic_; }
  const std::string& imu_topic() const { return imu_topic_; }
  const std::string& camera_topic() const { return camera_topic_; }  ///< empty: no camera

  /// A description of scan i for messages: "<bag>:<topic>#<i> (t=<record time> s)".
  std::string scan_path(std::size_t i) const {
    check_index(i, lidar_.size(), "scan");
    return describe(lidar_topic_, i, lidar_[i]);
  }
  /// The same for image i.
  std::string image_path(std::size_t i) const {
    check_index(i, camera_.size(), "image");
    return describe(camera_topic_, i, camera_[i]);
  }

  /// Scan i, t in seconds since its start (see BagScanStamp, LivoxTimeBase). Reuses `out` and
  /// the reader's buffers: no allocation per scan once they have grown to the largest scan.
  void load_scan(std::size_t i, LidarScan& out, PcdScanInfo* info = nullptr) {
    check_index(i, lidar_.size(), "scan");
    const std::string& where = describe_into(lidar_topic_, i, lidar_[i]);
    detail::RosCursor c = cursor(lidar_[i], where);
    PcdScanInfo local;
    PcdScanInfo& inf = info != nullptr ? *info : local;
    if (lidar_kind_ == detail::BagMessageKind::kLivox) {
      const detail::RosLivoxCloud m = detail::decode_livox(c);
      const auto [start, end] = scan_span(m.stamp_ns);
      const TimeNs base = options_.livox_time_base == LivoxTimeBase::kTimebase
                              ? static_cast<TimeNs>(m.timebase)
                              : m.stamp_ns;
      detail::livox_to_scan(m, start, end, base, out, inf);
    } else {
      detail::decode_point_cloud2(c, cloud_);
      const auto [start, end] = scan_span(cloud_.stamp_ns);
      detail::cloud2_to_scan(cloud_, start, end, options_.time, where, out, inf);
    }
  }
  LidarScan load_scan(std::size_t i, PcdScanInfo* info = nullptr) {
    LidarScan scan;
    load_scan(i, scan, info);
    return scan;
  }

  /// Image i (gray or RGB), stamped with its header stamp.
  Image load_image(std::size_t i) const {
    check_index(i, camera_.size(), "image");
    const std::string& where = describe_into(camera_topic_, i, camera_[i]);
    detail::RosCursor c = cursor(camera_[i], where);
    if (camera_kind_ == detail::BagMessageKind::kCompressedImage) {
      const detail::RosCompressedImage m = detail::decode_compressed_image(c);
      DLIVO_ENSURE(m.format.find("compressedDepth") == std::string_view::npos,
                   where + ": compressedDepth images are not supported (format '" +
                       std::string(m.format) + "')");
      Image img = decode_image(m.data, m.data_size, where);
      img.stamp_ns = m.stamp_ns;
      return img;
    }
    return detail::raw_image(detail::decode_image_msg(c), where);
  }
  /// The header stamp of image i (reads the message; load_image(i) right after reuses it).
  TimeNs image_stamp(std::size_t i) const {
    check_index(i, camera_.size(), "image");
    const std::string& where = describe_into(camera_topic_, i, camera_[i]);
    detail::RosCursor c = cursor(camera_[i], where);
    return c.header();
  }

  /// True when the accelerometer magnitude (median over the first samples) is near 1, i.e. the
  /// IMU most likely reports g while m/s^2 was assumed: a hint for tools to warn.
  bool accel_looks_like_g() const {
    std::vector<double> norms;
    for (std::size_t k = 0; k < imu_.size() && k < 200; ++k) norms.push_back(imu_[k].accel.norm());
    if (norms.empty()) return false;
    std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
    const double median = norms[norms.size() / 2];
    return median > 0.5 && median < 1.5;
  }

  /// Every topic of `bag` with its type, message count and what dlivo would read it as.
  static std::vector<BagTopicInfo> list_topics(const std::filesystem::path& bag) {
    detail::BagFile file(bag);
    return detail::topic_infos(file);
  }

 private:
  std::string select(const std::vector<BagTopicInfo>& all, const std::string& requested,
                     BagTopicRole role, bool required) const {
    return detail::select_topic(all, requested, role, required, path_.string(),
                                calib_.camera.has_value());
  }

  /// The messages of `topic` (of any of its connections) in record-time order.
  std::vector<detail::BagEntry> index(const std::string& topic) const {
    std::vector<detail::BagEntry> out;
    if (topic.empty()) return out;
    std::vector<std::uint32_t> ids;
    for (const auto& c : bag_->connections())
      if (c.topic == topic) ids.push_back(c.id);
    for (const auto& e : bag_->entries())
      if (std::find(ids.begin(), ids.end(), e.conn) != ids.end()) out.push_back(e);
    return out;
  }

  detail::RosCursor cursor(const detail::BagEntry& e, const std::string& where) const {
    const auto [data, size] = bag_->message(e);
    return detail::RosCursor(data, size, where);
  }

  void read_imu() {
    const std::vector<detail::BagEntry> msgs = index(imu_topic_);
    double scale = calib_.imu.accel_scale;
    if (options_.accel_unit == ImuAccelUnit::kMetersPerSecond2) scale = 1.0;
    if (options_.accel_unit == ImuAccelUnit::kStandardGravity) scale = kStandardGravity;
    imu_.reserve(msgs.size());
    for (std::size_t k = 0; k < msgs.size(); ++k) {
      detail::RosCursor c = cursor(msgs[k], describe_into(imu_topic_, k, msgs[k]));
      const detail::RosImu m = detail::decode_imu(c);
      ImuSample s;
      s.stamp_ns = m.stamp_ns;
      s.gyro = Eigen::Vector3d(m.gyro[0], m.gyro[1], m.gyro[2]);
      s.accel = scale * Eigen::Vector3d(m.accel[0], m.accel[1], m.accel[2]);
      imu_.push_back(s);
    }
    // Drivers publish in arrival order; a sample that arrives late must not reach the filter
    // as a time step backwards.
    std::stable_sort(imu_.begin(), imu_.end(), [](const ImuSample& a, const ImuSample& b) {
      return a.stamp_ns < b.stamp_ns;
    });
    imu_.erase(std::unique(
                   imu_.begin(), imu_.end(),
                   [](const ImuSample& a, const ImuSample& b) { return a.stamp_ns == b.stamp_ns; }),
               imu_.end());
    calib_.imu.accel_scale = 1.0;
  }

  std::pair<TimeNs, TimeNs> scan_span(TimeNs stamp) const {
    if (options_.scan_stamp == BagScanStamp::kHeaderIsEnd) return {stamp - period_ns_, stamp};
    return {stamp, stamp + period_ns_};
  }

  std::string describe(const std::string& topic, std::size_t i, const detail::BagEntry& e) const {
    return describe_into(topic, i, e);
  }
  /// Builds the description in where_, whose capacity is kept: no allocation per message.
  const std::string& describe_into(const std::string& topic, std::size_t i,
                                   const detail::BagEntry& e) const {
    char tail[64];
    std::snprintf(tail, sizeof tail, "#%zu (t=%lld.%09lld s)", i,
                  static_cast<long long>(e.time_ns / 1000000000),
                  static_cast<long long>(e.time_ns % 1000000000));
    where_.clear();
    where_ += bag_name_;
    where_ += ':';
    where_ += topic;
    where_ += tail;
    return where_;
  }

  static void check_index(std::size_t i, std::size_t n, const char* what) {
    DLIVO_ENSURE(i < n, std::string(what) + " index " + std::to_string(i) + " out of range (" +
                            std::to_string(n) + ")");
  }

  std::filesystem::path path_;
  BagReaderOptions options_;
  Calibration calib_;
  mutable std::optional<detail::BagFile> bag_;
  std::string lidar_topic_, imu_topic_, camera_topic_;
  detail::BagMessageKind lidar_kind_ = detail::BagMessageKind::kUnsupported;
  detail::BagMessageKind camera_kind_ = detail::BagMessageKind::kUnsupported;
  std::vector<detail::BagEntry> lidar_;
  std::vector<detail::BagEntry> camera_;
  std::vector<ImuSample> imu_;
  TimeNs period_ns_ = 0;
  detail::RosPointCloud2 cloud_;
  std::string bag_name_ = path_.string();
  mutable std::string where_;
};

}  // namespace dlivo::io
