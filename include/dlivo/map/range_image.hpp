// RangeImage: the nearest return of one scan per direction cell (azimuth x elevation around the
// scan's origin, world axes), to ask of any point whether the scan saw through it.
//
// A later scan "sees through" a point p when, in p's direction cell, even its nearest return lies
// well beyond p: the beam crossed p's place and found it empty. The nearest return makes the test
// conservative: a cell that holds any return near p (or in front of it) gives no such evidence.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>

namespace dlivo::map {

struct RangeImageSettings {
  /// Cell size along azimuth and elevation [deg]. Narrower than a spinning LiDAR's beam spacing
  /// (OS1-32: 1.4 deg vertically): a cell then holds one beam, and the range of a grazing surface
  /// varies little across it.
  double azimuth_resolution = 0.25;
  double elevation_resolution = 0.25;
};

namespace detail {

/// atan2(y, x) within 1e-4 rad: an odd polynomial of degree 7 for atan on [0, 1] (coefficients
/// fitted for the least maximum error), folded into the four quadrants. Cells are 4e-3 rad wide.
inline float fast_atan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay);
  if (hi == 0.0f) return 0.0f;
  const float a = std::min(ax, ay) / hi;
  const float s = a * a;
  float r = a * (0.99921381f + s * (-0.3211749f + s * (0.14626429f + s * -0.03898639f)));
  constexpr float kHalfPi = 1.57079632679f, kPi = 3.14159265359f;
  if (ay > ax) r = kHalfPi - r;
  if (x < 0.0f) r = kPi - r;
  return y < 0.0f ? -r : r;
}

}  // namespace detail

class RangeImage {
 public:
  explicit RangeImage(const RangeImageSettings& s = {}) { configure(s); }

  /// Sets the resolution and allocates the cells (all empty).
  void configure(const RangeImageSettings& s) {
    DLIVO_ENSURE(s.azimuth_resolution > 0.0 && s.elevation_resolution > 0.0 &&
                     s.azimuth_resolution <= 90.0 && s.elevation_resolution <= 90.0,
                 "range image: resolutions must be in (0, 90] deg");
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    inv_az_ = static_cast<float>(1.0 / (s.azimuth_resolution * kDeg));
    inv_el_ = static_cast<float>(1.0 / (s.elevation_resolution * kDeg));
    cols_ = static_cast<int>(std::ceil(360.0 / s.azimuth_resolution));
    rows_ = static_cast<int>(std::ceil(180.0 / s.elevation_resolution)) + 1;
    const std::size_t cells = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_);
    nearest_.assign(cells, kEmpty);
    point_.assign(cells, Eigen::Vector3f::Zero());
    touched_.clear();
  }

  /// Replaces the image with the returns points[0..n) seen from `origin` (world frame).
  void build(const Eigen::Vector3f& origin, const Eigen::Vector3f* points, std::size_t n) {
    for (const std::uint32_t c : touched_) nearest_[c] = kEmpty;
    touched_.clear();
    origin_ = origin;
    for (std::size_t i = 0; i < n; ++i) {
      float range = 0.0f;
      const std::uint32_t c = cell_of(points[i], range);
      if (c == kNoCell) continue;
      float& slot = nearest_[c];
      if (slot == kEmpty) touched_.push_back(c);
      if (range < slot) slot = range, point_[c] = points[i];
    }
  }

  /// The nearest return in p's cell: its range [m] (0 when the cell holds no return) and, in
  /// `where`, the return itself; p's own range from the origin in `range`.
  float nearest_return(const Eigen::Vector3f& p, float& range,
                       Eigen::Vector3f* where = nullptr) const {
    const std::uint32_t c = cell_of(p, range);
    if (c == kNoCell || nearest_[c] == kEmpty) return 0.0f;
    if (where != nullptr) *where = point_[c];
    return nearest_[c];
  }

  const Eigen::Vector3f& origin() const { return origin_; }
  std::size_t occupied_cells() const { return touched_.size(); }
  int cols() const { return cols_; }
  int rows() const { return rows_; }

 private:
  static constexpr float kEmpty = 3.0e38f;
  static constexpr std::uint32_t kNoCell = 0xffffffffu;

  std::uint32_t cell_of(const Eigen::Vector3f& p, float& range) const {
    const Eigen::Vector3f d = p - origin_;
    const float horizontal = std::sqrt(d.x() * d.x() + d.y() * d.y());
    range = std::sqrt(horizontal * horizontal + d.z() * d.z());
    if (!(range > 1e-3f) || !(range < 1e6f)) return kNoCell;  // also rejects NaN
    constexpr float kPi = 3.14159265359f;
    const float az = detail::fast_atan2(d.y(), d.x()) + kPi;              // [0, 2 pi]
    const float el = detail::fast_atan2(d.z(), horizontal) + 0.5f * kPi;  // [0, pi]
    const int col = std::min(static_cast<int>(az * inv_az_), cols_ - 1);
    const int row = std::min(static_cast<int>(el * inv_el_), rows_ - 1);
    return static_cast<std::uint32_t>(row) * static_cast<std::uint32_t>(cols_) +
           static_cast<std::uint32_t>(col);
  }

  float inv_az_ = 1.0f, inv_el_ = 1.0f;
  int cols_ = 0, rows_ = 0;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  std::vector<float> nearest_;          ///< nearest range per cell, kEmpty where none
  std::vector<Eigen::Vector3f> point_;  ///< the nearest return of each cell
  std::vector<std::uint32_t> touched_;  ///< cells set by the last build, to clear them cheaply
};

}  // namespace dlivo::map
