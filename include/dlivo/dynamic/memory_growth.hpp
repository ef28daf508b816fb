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

#include <dlivo/dynamic/detail/region_growth.hpp>
#include <dlivo/dynamic/labels.hpp>
#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic {

class MemoryGrowth {
 public:
  void reserve(std::size_t points) {
    frontier_.reserve(points);
    next_.reserve(points);
    region_.reserve(points);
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
    region_.begin(grid, [&](std::size_t i) { return labels[i] == Label::kStatic; });
    frontier_.assign(seeds.begin(), seeds.end());
    std::size_t grown = 0;
    for (int step = 0; step < steps && !frontier_.empty(); ++step) {
      next_.clear();
      for (const std::uint32_t q : frontier_)
        region_.visit_near(grid, points[q], radius, [&](std::uint32_t j) {
          if (!on_structure(points[j])) {
            labels[j] = Label::kDynamic;
            next_.push_back(j);
          }
          return true;
        });
      grown += next_.size();
      frontier_.swap(next_);
    }
    return grown;
  }

 private:
  std::vector<std::uint32_t> frontier_, next_;
  detail::RegionGrowth region_;
};

}  // namespace dlivo::dynamic
