// RegionGrowth: the breadth-first walk through a scan's points that both growths of the
// detector share: the spatial consistency check growing its accepted clusters, and
// MemoryGrowth growing from the points the mover memory relabels.
//
// Each point is visited at most once. Every grid cell keeps the list of its points not visited
// yet, in their order in the grid, and a visit walks only that list: around a mover the cells
// that the growth reaches hold floor and wall points it never takes (out of reach, or outside
// a cluster's box), and each frontier point nearby would otherwise test all of them again.
// A cell with no point left is not searched at all. What a visited point becomes, and whether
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
    unvisited_.reserve(points);
    count_.reserve(points);
    start_.reserve(points);
  }

  /// Start a growth over the points that `grid` indexes: point i may be visited only if
  /// open(i) holds.
  template <typename Open>
  void begin(const search::PointGrid& grid, Open&& open) {
    const std::size_t cells = grid.num_cells();
    count_.assign(cells, 0);
    start_.resize(cells);
    unvisited_.resize(grid.num_points());
    std::uint32_t next = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      start_[c] = next;
      for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m)
        if (open(static_cast<std::size_t>(*m))) unvisited_[next + count_[c]++] = *m;
      next += static_cast<std::uint32_t>(grid.cell_size_of(c));
    }
  }

  /// Offer the unvisited open points within `radius` [m] of q to claim(j), cell by cell over
  /// the cells the box q +- radius touches, in grid order within a cell: a point it claims
  /// (returns true for) is visited and never offered again; one it declines stays open (the
  /// consistency check declines points outside one cluster's box, which another's may hold).
  template <typename Claim>
  void visit_near(const search::PointGrid& grid, const Eigen::Vector3f& q, float radius,
                  Claim&& claim) {
    const float r2 = radius * radius;
    const Eigen::Vector3f* points = grid.points();
    grid.any_cell_in_box(q, radius, [&](std::size_t c) {
      std::uint32_t& count = count_[c];
      std::uint32_t* list = unvisited_.data() + start_[c];
      std::uint32_t kept = 0;
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t j = list[k];
        if ((points[j] - q).squaredNorm() <= r2 && claim(j)) continue;  // visited
        list[kept++] = j;  // the walk keeps the list's order
      }
      count = kept;
      return false;  // every cell
    });
  }

 private:
  std::vector<std::uint32_t> unvisited_;  ///< per cell, from start_: its unvisited open points
  std::vector<std::uint32_t> count_;      ///< per cell: how many
  std::vector<std::uint32_t> start_;
};

}  // namespace dlivo::dynamic::detail
