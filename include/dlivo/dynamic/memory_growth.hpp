// MemoryGrowth: beyond the paper. The points the mover memory relabels dynamic seed a short
// growth through the scan's static points, so a mover's body is labelled whole and not only
// in the memory voxels it was confirmed in.
//
// A memory voxel is 0.2 m and a walking body is not cut along voxel faces; the parts of it
// that read stable (motion along the surface) and that no unstable seed's cluster reached are
// left static next to relabelled ones. The growth walks `steps` hops of `radius` from the
// relabelled points, breadth first; a point on static structure (the caller's predicate, the
// detector's occupancy test) is visited but stays static and passes nothing on.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/dynamic/labels.hpp>
#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic {

class MemoryGrowth {
 public:
  void reserve(std::size_t points) {
    frontier_.reserve(points);
    next_.reserve(points);
    open_.reserve(points);
    visited_.reserve(points);
  }

  /// Grow from `seeds` (indices of dynamic points) through the points of `grid` (which indexes
  /// `points`) labelled static: a static point within `radius` [m] of the frontier that is not
  /// on_structure(p) becomes dynamic and joins the next frontier, for `steps` rounds. Returns
  /// how many points turned dynamic.
  template <typename OnStructure>
  std::size_t run(const Eigen::Vector3f* points, const search::PointGrid& grid,
                  std::vector<Label>& labels, const std::vector<std::uint32_t>& seeds, float radius,
                  int steps, OnStructure&& on_structure) {
    if (steps <= 0 || seeds.empty()) return 0;
    // open_[c]: static points of cell c not visited yet; spent cells are passed over, and
    // inside a relabelled body every cell is spent.
    open_.assign(grid.num_cells(), 0);
    for (std::size_t c = 0; c < grid.num_cells(); ++c)
      for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m)
        open_[c] += labels[*m] == Label::kStatic;
    visited_.assign(labels.size(), 0);
    frontier_.assign(seeds.begin(), seeds.end());
    std::size_t grown = 0;
    for (int step = 0; step < steps && !frontier_.empty(); ++step) {
      next_.clear();
      for (const std::uint32_t q : frontier_)
        grid.for_each_in_radius_of_cells(
            points[q], radius, [&](std::size_t c) { return open_[c] > 0; },
            [&](std::uint32_t j, float, std::size_t c) {
              if (labels[j] != Label::kStatic || visited_[j]) return;
              visited_[j] = 1;
              --open_[c];
              if (on_structure(points[j])) return;
              labels[j] = Label::kDynamic;
              next_.push_back(j);
            });
      grown += next_.size();
      frontier_.swap(next_);
    }
    return grown;
  }

 private:
  std::vector<std::uint32_t> frontier_, next_;
  std::vector<std::uint32_t> open_;
  std::vector<std::uint8_t> visited_;
};

}  // namespace dlivo::dynamic
