// DBSCAN (Ester et al. 1996), templated on the neighbourhood search, with the canonical
// visiting order that makes its labels unique: seeds in index order, each cluster expanded
// completely before the next seed. A border point reachable from several clusters then
// always joins the one with the lowest seed, whatever order the search returns neighbours
// in, so a grid-accelerated run and a brute-force run give identical labels.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic {

struct DbscanSettings {
  double eps = 0.25;   ///< neighbourhood radius [m]
  int min_points = 5;  ///< points within eps (the point itself included) to be a core [count]
};

constexpr std::int32_t kDbscanNoise = -1;

/// Buffers DBSCAN reuses between calls.
struct DbscanScratch {
  std::vector<std::uint32_t> frontier;
  std::vector<std::uint32_t> neighbours;
};

/// Hooks that let a search skip work which cannot change the labels: `closed(j)` is called
/// when item j joins a cluster (it can never change again); a cluster's point p is expanded
/// only if `may_grow(p)`, which may answer false when no item within eps of p is still
/// unvisited or noise (expanding p could then label nothing). These defaults skip nothing.
struct NoDbscanHooks {
  void closed(std::uint32_t) const {}
  bool may_grow(std::uint32_t) const { return true; }
};

/// Cluster n items. `for_each_neighbour(i, f)` must call f(j) for every item j within eps of
/// item i, i itself included. Writes labels[i] = cluster id (0, 1, ...) or kDbscanNoise and
/// returns the number of clusters.
template <typename NeighbourSearch, typename Hooks = NoDbscanHooks>
std::int32_t dbscan(std::size_t n, NeighbourSearch&& for_each_neighbour, int min_points,
                    std::vector<std::int32_t>& labels, DbscanScratch& scratch,
                    Hooks&& hooks = Hooks{}) {
  DLIVO_ENSURE(min_points >= 1, "dbscan: min_points must be at least 1");
  constexpr std::int32_t kUnvisited = -2;
  labels.assign(n, kUnvisited);
  std::int32_t clusters = 0;
  auto neighbours_of = [&](std::uint32_t i) {
    scratch.neighbours.clear();
    for_each_neighbour(i, [&](std::uint32_t j) { scratch.neighbours.push_back(j); });
  };
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (labels[seed] != kUnvisited) continue;
    neighbours_of(static_cast<std::uint32_t>(seed));
    if (static_cast<int>(scratch.neighbours.size()) < min_points) {
      labels[seed] = kDbscanNoise;  // may still become a border point of a later cluster
      continue;
    }
    const std::int32_t id = clusters++;
    labels[seed] = id;
    hooks.closed(static_cast<std::uint32_t>(seed));
    scratch.frontier.clear();
    // A neighbour joins: unvisited ones are expanded in turn; noise points were already found
    // not to be cores and become border points.
    auto join = [&](std::uint32_t j) {
      if (labels[j] != kUnvisited && labels[j] != kDbscanNoise) return;
      if (labels[j] == kUnvisited) scratch.frontier.push_back(j);
      labels[j] = id;
      hooks.closed(j);
    };
    for (std::uint32_t j : scratch.neighbours) join(j);
    // Expand: every core point's neighbours join the cluster.
    for (std::size_t f = 0; f < scratch.frontier.size(); ++f) {
      const std::uint32_t p = scratch.frontier[f];
      if (!hooks.may_grow(p)) continue;
      neighbours_of(p);
      if (static_cast<int>(scratch.neighbours.size()) < min_points) continue;  // border
      for (std::uint32_t j : scratch.neighbours) join(j);
    }
  }
  return clusters;
}

/// DBSCAN over 3D points with a PointGrid (cell = eps) as the neighbourhood search. Inside a
/// dense cluster most points have no neighbour left to label; each grid cell counts its points
/// not yet in a cluster, and a point whose surrounding cells count none is not searched.
class PointDbscan {
 public:
  std::int32_t run(const Eigen::Vector3f* points, std::size_t n, const DbscanSettings& s,
                   std::vector<std::int32_t>& labels) {
    DLIVO_ENSURE(s.eps > 0.0, "dbscan: eps must be positive");
    const auto eps = static_cast<float>(s.eps);
    grid_.build(points, n, eps);
    open_.resize(grid_.num_cells());
    for (std::size_t c = 0; c < open_.size(); ++c)
      open_[c] = static_cast<std::uint32_t>(grid_.cell_size_of(c));
    Hooks hooks{*this, points, eps};
    return dbscan(
        n,
        [&](std::uint32_t i, auto&& f) {
          grid_.for_each_in_radius(points[i], eps, [&](std::uint32_t j, float) { f(j); });
        },
        s.min_points, labels, scratch_, hooks);
  }

 private:
  struct Hooks {
    PointDbscan& self;
    const Eigen::Vector3f* points;
    float eps;
    void closed(std::uint32_t j) const {
      --self.open_[static_cast<std::size_t>(self.grid_.cell_of(j))];
    }
    bool may_grow(std::uint32_t p) const {
      return self.grid_.any_cell_in_box(points[p], eps,
                                        [&](std::size_t c) { return self.open_[c] > 0; });
    }
  };

  search::PointGrid grid_;
  DbscanScratch scratch_;
  std::vector<std::uint32_t> open_;  ///< points of each cell not yet in a cluster
};

}  // namespace dlivo::dynamic
