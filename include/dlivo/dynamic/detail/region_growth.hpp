// RegionGrowth: the breadth-first walk through a scan's points that both growths of the
// detector share: the spatial consistency check growing its accepted clusters, and
// MemoryGrowth growing from the points the mover memory relabels.
//
// Each point is visited at most once, and a grid cell whose points have all been visited is
// not searched again: inside a dense mover every cell is soon spent, and a frontier point
// there costs a few cell lookups and no point tests. What a visited point becomes, and whether
// it carries the growth on, is the caller's decision.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic::detail {

class RegionGrowth {
 public:
  void reserve(std::size_t points) {
    open_.reserve(points);
    visited_.reserve(points);
  }

  /// Start a growth over the n points that `grid` indexes: point i may be visited only if
  /// open(i) holds.
  template <typename Open>
  void begin(const search::PointGrid& grid, std::size_t n, Open&& open) {
    visited_.resize(n);
    for (std::size_t i = 0; i < n; ++i) visited_[i] = open(i) ? 0 : 1;
    open_.assign(grid.num_cells(), 0);
    for (std::size_t c = 0; c < grid.num_cells(); ++c)
      for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m)
        open_[c] += visited_[*m] == 0;
  }

  /// Offer the unvisited open points within `radius` [m] of q to claim(j): a point it claims
  /// (returns true for) is visited and never offered again; one it declines stays open (the
  /// consistency check declines points outside one cluster's box, which another's may hold).
  template <typename Claim>
  void visit_near(const search::PointGrid& grid, const Eigen::Vector3f& q, float radius,
                  Claim&& claim) {
    grid.for_each_in_radius_of_cells(
        q, radius, [&](std::size_t c) { return open_[c] > 0; },
        [&](std::uint32_t j, float, std::size_t c) {
          if (visited_[j] != 0 || !claim(j)) return;
          visited_[j] = 1;
          --open_[c];
        });
  }

 private:
  std::vector<std::uint32_t> open_;    ///< per grid cell: open points not visited yet
  std::vector<std::uint8_t> visited_;  ///< per point: visited, or never open
};

}  // namespace dlivo::dynamic::detail
