// Per-frame mask of the image regions that dynamic LiDAR points project onto, so that any patch
// touched by a dynamic point is kept out of the visual map and the visual update.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/vio/detail/point_access.hpp>

namespace dlivo::vio {

/// Counts of projected dynamic points per pixel (or of the squares they cover, see build())
/// and their summed-area table, so that "does any dynamic point fall inside this patch
/// footprint" is four lookups for any footprint size (patches at coarse pyramid levels cover
/// 2^l times more pixels). Buffers are reused.
class DynamicMask {
 public:
  /// Projects `points` (frame X, e.g. world or LiDAR) with `T_C_X` into the camera. Points
  /// behind the camera or outside the image are ignored.
  /// With `margin` > 0 [m] each point covers the square of half-size `margin` around it
  /// instead of its pixel (radius in pixels shrinking with depth): a mover's points were taken
  /// up to a sweep before the image, so its outline in the image lies up to a walking step of
  /// a sweep away from them, a metric offset whatever the depth.
  template <class CameraT, class PointRange>
  void build(const CameraT& camera, const Eigen::Isometry3d& T_C_X, const PointRange& points,
             double margin = 0.0) {
    begin(camera.width(), camera.height());
    for (const auto& point : points) add(camera, T_C_X, detail::position_of(point), margin);
    finish();
  }

  /// Incremental form: begin(), add() any number of points, finish().
  void begin(int width, int height) {
    DLIVO_ENSURE(width > 0 && height > 0, "DynamicMask: image size must be positive");
    width_ = width;
    height_ = height;
    count_ = 0;
    hits_.assign(static_cast<std::size_t>(width) * height, 0);
    table_.resize(static_cast<std::size_t>(width + 1) * (height + 1));
    if (any_cover_) std::fill(covers_.begin(), covers_.end(), 0);
    any_cover_ = false;
  }
  template <class CameraT>
  void add(const CameraT& camera, const Eigen::Isometry3d& T_C_X, const Eigen::Vector3d& p_X,
           double margin = 0.0) {
    using S = typename CameraT::Vector2::Scalar;
    typename CameraT::Vector2 u = CameraT::Vector2::Zero();
    const Eigen::Vector3d p_C = T_C_X * p_X;
    if (!camera.project(p_C.template cast<S>(), u)) return;
    const int x = static_cast<int>(std::lround(u.x())), y = static_cast<int>(std::lround(u.y()));
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    ++count_;
    if (!(margin > 0.0)) {
      ++hits_[static_cast<std::size_t>(y) * width_ + x];
      return;
    }
    // The pixel offset of a point `margin` beside it, at its depth.
    int half = 0;
    typename CameraT::Vector2 v = CameraT::Vector2::Zero();
    const Eigen::Vector3d beside = p_C + Eigen::Vector3d(margin, 0.0, 0.0);
    if (camera.project(beside.template cast<S>(), v))
      half = static_cast<int>(std::ceil(std::min(static_cast<double>(std::max(width_, height_)),
                                                 static_cast<double>((v - u).norm()))));
    cover(std::max(0, x - half), std::max(0, y - half), std::min(width_ - 1, x + half),
          std::min(height_ - 1, y + half));
  }
  void finish() {
    // One pass: the covers' corner marks summed along the row (run) and down the column
    // (column_) give each pixel's cover count, added to its point count; row_sum and the row
    // above give the summed-area table.
    const std::size_t stride = static_cast<std::size_t>(width_) + 1;
    std::fill(table_.begin(), table_.begin() + static_cast<std::ptrdiff_t>(stride), 0);
    if (any_cover_) column_.assign(static_cast<std::size_t>(width_), 0);
    for (int y = 0; y < height_; ++y) {
      const std::int32_t* hits = hits_.data() + static_cast<std::size_t>(y) * width_;
      const std::int32_t* marks =
          any_cover_ ? covers_.data() + static_cast<std::size_t>(y) * stride : nullptr;
      std::int32_t* row = table_.data() + static_cast<std::size_t>(y + 1) * stride;
      const std::int32_t* above = row - stride;
      std::int32_t row_sum = 0, run = 0;
      row[0] = 0;
      for (int x = 0; x < width_; ++x) {
        std::int32_t n = hits[x];
        if (marks != nullptr) {
          run += marks[x];
          column_[static_cast<std::size_t>(x)] += run;
          n += column_[static_cast<std::size_t>(x)];
        }
        row_sum += n;
        row[x + 1] = above[x + 1] + row_sum;
      }
    }
  }

  /// Dynamic points projected inside the square |x - u.x| <= half_extent, |y - u.y| <=
  /// half_extent (level-0 pixels, clipped to the image); with a build() margin, the covers of
  /// its pixels summed instead.
  int count_in(const Eigen::Vector2d& u, double half_extent) const {
    if (width_ == 0) return 0;
    const int x0 = std::max(0, static_cast<int>(std::ceil(u.x() - half_extent - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(u.y() - half_extent - 0.5)));
    const int x1 = std::min(width_ - 1, static_cast<int>(std::floor(u.x() + half_extent + 0.5)));
    const int y1 = std::min(height_ - 1, static_cast<int>(std::floor(u.y() + half_extent + 0.5)));
    if (x0 > x1 || y0 > y1) return 0;
    const std::size_t stride = static_cast<std::size_t>(width_) + 1;
    return table_[(y1 + 1) * stride + x1 + 1] - table_[y0 * stride + x1 + 1] -
           table_[(y1 + 1) * stride + x0] + table_[y0 * stride + x0];
  }
  /// True when a patch of that footprint around u is touched by a dynamic point.
  bool touches(const Eigen::Vector2d& u, double half_extent) const {
    return count_in(u, half_extent) > 0;
  }

  /// Per-cell flags (row-major, ceil(width / cell) x ceil(height / cell)): 1 where a dynamic
  /// point projects into the cell.
  void cell_mask(int cell, std::vector<std::uint8_t>& out, int& cols, int& rows) const {
    DLIVO_ENSURE(cell > 0, "DynamicMask::cell_mask: cell size must be positive");
    cols = (width_ + cell - 1) / cell;
    rows = (height_ + cell - 1) / cell;
    out.assign(static_cast<std::size_t>(cols) * rows, 0);
    for (int cy = 0; cy < rows; ++cy)
      for (int cx = 0; cx < cols; ++cx) {
        const double half = 0.5 * (cell - 1);
        const Eigen::Vector2d centre(cx * cell + half, cy * cell + half);
        out[static_cast<std::size_t>(cy) * cols + cx] = count_in(centre, half) > 0 ? 1 : 0;
      }
  }

  /// Mask image (8-bit, 1 channel): 255 where a patch with this footprint centred on the pixel
  /// would be excluded, 0 elsewhere. For inspection and for users who prefer an image.
  void to_image(double half_extent, Image& out) const {
    out.width = width_;
    out.height = height_;
    out.channels = 1;
    out.data.resize(static_cast<std::size_t>(width_) * height_);
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x)
        out.data[static_cast<std::size_t>(y) * width_ + x] =
            touches(Eigen::Vector2d(x, y), half_extent) ? 255 : 0;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int points() const { return count_; }  ///< dynamic points that landed in the image

 private:
  /// One more cover of the pixels [x0, x1] x [y0, y1], as corner marks (see finish()).
  void cover(int x0, int y0, int x1, int y1) {
    const std::size_t stride = static_cast<std::size_t>(width_) + 1;
    if (!any_cover_) {
      // The frame's first cover sizes the marks (begin() left them zero): frames without
      // margins never touch them.
      covers_.resize(stride * static_cast<std::size_t>(height_ + 1), 0);
      any_cover_ = true;
    }
    covers_[static_cast<std::size_t>(y0) * stride + x0] += 1;
    covers_[static_cast<std::size_t>(y0) * stride + x1 + 1] -= 1;
    covers_[static_cast<std::size_t>(y1 + 1) * stride + x0] -= 1;
    covers_[static_cast<std::size_t>(y1 + 1) * stride + x1 + 1] += 1;
  }

  int width_ = 0;
  int height_ = 0;
  int count_ = 0;
  bool any_cover_ = false;
  std::vector<std::int32_t> hits_;    // per pixel: points without a margin
  std::vector<std::int32_t> covers_;  // (width + 1) x (height + 1): corner marks of the covers
  std::vector<std::int32_t> column_;  // per column: cover counts of the current row
  std::vector<std::int32_t> table_;   // (width + 1) x (height + 1) summed-area table
};

}  // namespace dlivo::vio
