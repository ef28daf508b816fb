// map_preview.png: a top-down picture of the coloured static map with the trajectory drawn
// over it, so a run can be judged without a point cloud viewer.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include <dlivo/core/types.hpp>
#include <dlivo/io/png.hpp>
#include <dlivo/map/colored_map.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo_run {

/// Keeps one colour per ground cell while the map streams out (memory: one small record per
/// cell, capped), so the picture needs no second pass over static_map.ply. Points above the
/// first pose's height plus `ceiling_margin` are left out: indoors the ceiling would hide the
/// floor plan. In a cell, a camera colour wins over the intensity gray, then the higher point.
class MapPreview {
 public:
  explicit MapPreview(double cell = 0.05, double ceiling_margin = 0.8,
                      std::size_t max_cells = 4'000'000)
      : cell_(cell), margin_(ceiling_margin), max_cells_(max_cells) {}

  void add_pose(const Eigen::Vector3d& p) {
    if (trajectory_.empty()) z_cut_ = p.z() + margin_;
    trajectory_.push_back(p.head<2>());
  }

  void add_point(const dlivo::map::ColoredPoint& point) {
    if (trajectory_.empty() || point.p.z() > z_cut_) return;
    // Cells are 32-bit keys: a point millions of metres out is no part of a picture.
    if (!(std::abs(point.p.x()) < kMaxCoordinate && std::abs(point.p.y()) < kMaxCoordinate)) return;
    const dlivo::VoxelKey key = key_of(point.p.x(), point.p.y());
    const Cell fresh{point.p.z(), point.rgb, point.camera_colored()};
    Cell* c = nullptr;
    if (cells_.size() < max_cells_) {
      const auto [slot, inserted] = cells_.try_emplace(key, fresh);
      if (inserted) return;
      c = slot;
    } else if ((c = cells_.find(key)) == nullptr) {
      return;  // a new cell, but the picture holds max_cells already
    }
    const bool better = (point.camera_colored() && !c->camera) ||
                        (point.camera_colored() == c->camera && point.p.z() > c->z);
    if (better) *c = fresh;
  }

  /// Writes the picture (at most `max_pixels` on its longer side). False with nothing to draw.
  bool write(const std::filesystem::path& path, int max_pixels = 1600) const {
    if (trajectory_.empty()) return false;
    Eigen::Vector2d lo = trajectory_.front(), hi = trajectory_.front();
    for (const auto& p : trajectory_) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    cells_.for_each([&](const dlivo::VoxelKey& key, const Cell&) {
      const Eigen::Vector2d p = centre_of(key);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    });
    lo -= Eigen::Vector2d::Constant(1.0);
    hi += Eigen::Vector2d::Constant(1.0);
    const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    const double px_per_m = std::min(max_pixels / extent, 4.0 / cell_);
    dlivo::Image img;
    img.width = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) * px_per_m)));
    img.height = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) * px_per_m)));
    img.channels = 3;
    img.data.assign(static_cast<std::size_t>(img.width) * img.height * 3, 24);
    // World x to the right, world y up in the picture.
    auto to_px = [&](const Eigen::Vector2d& p) {
      return Eigen::Vector2d((p.x() - lo.x()) * px_per_m, (hi.y() - p.y()) * px_per_m);
    };
    const int size = std::max(1, static_cast<int>(std::lround(cell_ * px_per_m)));
    cells_.for_each([&](const dlivo::VoxelKey& key, const Cell& c) {
      const Eigen::Vector2d u = to_px(centre_of(key));
      const int x0 = static_cast<int>(u.x()) - size / 2, y0 = static_cast<int>(u.y()) - size / 2;
      for (int y = y0; y < y0 + size; ++y)
        for (int x = x0; x < x0 + size; ++x) put(img, x, y, c.rgb);
    });
    for (std::size_t i = 1; i < trajectory_.size(); ++i)
      line(img, to_px(trajectory_[i - 1]), to_px(trajectory_[i]), {255, 40, 40});
    const Eigen::Vector2d start = to_px(trajectory_.front());
    for (int y = -3; y <= 3; ++y)
      for (int x = -3; x <= 3; ++x)
        put(img, static_cast<int>(start.x()) + x, static_cast<int>(start.y()) + y, {40, 255, 40});
    dlivo::io::write_png(path, img);
    return true;
  }

  std::size_t cells() const { return cells_.size(); }

 private:
  struct Cell {
    float z;
    std::array<std::uint8_t, 3> rgb;
    bool camera;
  };

  static constexpr double kMaxCoordinate = 1e6;  ///< [m]

  dlivo::VoxelKey key_of(double x, double y) const {
    return {static_cast<std::int32_t>(std::floor(x / cell_)),
            static_cast<std::int32_t>(std::floor(y / cell_)), 0};
  }
  Eigen::Vector2d centre_of(const dlivo::VoxelKey& key) const {
    return {(static_cast<double>(key.x) + 0.5) * cell_, (static_cast<double>(key.y) + 0.5) * cell_};
  }

  static void put(dlivo::Image& img, int x, int y, const std::array<std::uint8_t, 3>& rgb) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    const std::size_t i = (static_cast<std::size_t>(y) * img.width + x) * 3;
    for (int c = 0; c < 3; ++c) img.data[i + static_cast<std::size_t>(c)] = rgb[c];
  }

  /// A line two pixels wide, sampled every half pixel.
  static void line(dlivo::Image& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                   const std::array<std::uint8_t, 3>& rgb) {
    const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * (b - a).norm())));
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(s) / steps);
      const int x = static_cast<int>(p.x()), y = static_cast<int>(p.y());
      put(img, x, y, rgb);
      put(img, x + 1, y, rgb);
      put(img, x, y + 1, rgb);
      put(img, x + 1, y + 1, rgb);
    }
  }

  double cell_, margin_;
  std::size_t max_cells_;
  double z_cut_ = std::numeric_limits<double>::infinity();
  dlivo::search::VoxelHashMap<Cell> cells_;  ///< a flat table: one lookup per map point
  std::vector<Eigen::Vector2d> trajectory_;
};

}  // namespace dlivo_run
