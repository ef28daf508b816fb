// DBSCAN (Ester et al. 1996), templated on the neighbourhood search, with the canonical
// visiting order that makes its labels unique: seeds in index order, each cluster expanded
// completely before the next seed. A border point reachable from several clusters then
// always joins the one with the lowest seed, whatever order the search returns neighbours
// in, so a grid-accelerated run and a brute-force run give identical labels.
#pragma once

#include <Eigen/Core>
#include <array>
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

/// Cluster n items. `for_each_neighbour(i, f)` must call f(j) for every item j within eps of
/// item i, i itself included. Writes labels[i] = cluster id (0, 1, ...) or kDbscanNoise and
/// returns the number of clusters.
template <typename NeighbourSearch>
std::int32_t dbscan(std::size_t n, NeighbourSearch&& for_each_neighbour, int min_points,
                    std::vector<std::int32_t>& labels, DbscanScratch& scratch) {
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
    scratch.frontier.clear();
    // A neighbour joins: unvisited ones are expanded in turn; noise points were already found
    // not to be cores and become border points.
    auto join = [&](std::uint32_t j) {
      if (labels[j] != kUnvisited && labels[j] != kDbscanNoise) return;
      if (labels[j] == kUnvisited) scratch.frontier.push_back(j);
      labels[j] = id;
    };
    for (std::uint32_t j : scratch.neighbours) join(j);
    // Expand: every core point's neighbours join the cluster.
    for (std::size_t f = 0; f < scratch.frontier.size(); ++f) {
      const std::uint32_t p = scratch.frontier[f];
      neighbours_of(p);
      if (static_cast<int>(scratch.neighbours.size()) < min_points) continue;  // border
      for (std::uint32_t j : scratch.neighbours) join(j);
    }
  }
  return clusters;
}

/// DBSCAN over 3D points, cell by cell (after Gunawan's grid DBSCAN): in cells of edge just
/// over eps / 2 any two points of one cell are within eps, so a cell of at least min_points
/// points is all core points without a search, and core points of one cell share a cluster.
/// Clusters are then the connected components of the cells holding core points (two cells
/// connect when some pair of their core points is within eps), numbered by their lowest core
/// point, and a border point joins the lowest-numbered cluster with a core point within eps:
/// exactly the labels of dbscan() in its canonical order (tests/dynamic/test_dbscan.cpp
/// checks them against a brute-force DBSCAN). Exact while coordinates stay below about
/// 10^5 eps (20 km at eps = 0.2 m): there float rounding of a cell key stays under half the
/// slack of kCellEdge. Points with a non-finite coordinate are noise, as within no eps.
class PointDbscan {
 public:
  /// Cell edge [eps], between the two bounds below with a slack of about 0.09 cell to each:
  /// the cell diagonal is 0.91 eps, and a neighbour at eps lies 1.9 cells away.
  static constexpr float kCellEdge = 0.525f;
  static_assert(3.0f * kCellEdge * kCellEdge < 1.0f,
                "PointDbscan: any two points of one cell must lie within eps");
  static_assert(2.0f * kCellEdge > 1.0f,
                "PointDbscan: a neighbour within eps must lie within two cells on each axis");

  /// Room for runs of up to `points` points (a cell per point at most): no allocation then.
  void reserve(std::size_t points) {
    grid_.reserve(points, points);
    for (auto* v : {&finite_, &core_, &cell_has_core_}) v->reserve(points);
    for (auto* v : {&parent_, &cluster_of_root_, &cell_cluster_}) v->reserve(points);
  }

  std::int32_t run(const Eigen::Vector3f* points, std::size_t n, const DbscanSettings& s,
                   std::vector<std::int32_t>& labels) {
    DLIVO_ENSURE(s.eps > 0.0, "dbscan: eps must be positive");
    DLIVO_ENSURE(s.min_points >= 1, "dbscan: min_points must be at least 1");
    labels.assign(n, kDbscanNoise);
    if (n == 0) return 0;
    points_ = points;
    eps2_ = static_cast<float>(s.eps) * static_cast<float>(s.eps);
    finite_.resize(n);
    for (std::size_t i = 0; i < n; ++i) finite_[i] = points[i].allFinite() ? 1 : 0;
    grid_.build(points, n, kCellEdge * static_cast<float>(s.eps), finite_.data());
    find_core_points(n, static_cast<std::size_t>(s.min_points));
    connect_core_cells();
    const std::int32_t clusters = number_clusters(labels);
    label_border_points(labels);
    return clusters;
  }

 private:
  /// The other non-empty cells within two cells on each axis of cell c (up to 124), listed
  /// when a pass needs them rather than stored: the passes' lists would grow with the
  /// candidates, and a warm detector must not allocate.
  struct NeighbourCells {
    std::array<std::int32_t, 124> id;
    std::size_t size = 0;
    const std::int32_t* begin() const { return id.data(); }
    const std::int32_t* end() const { return id.data() + size; }
  };
  void list_neighbour_cells(std::size_t c, NeighbourCells& out) const {
    out.size = 0;
    const VoxelKey k = grid_.cell_key(c);
    for (std::int32_t dz = -2; dz <= 2; ++dz)
      for (std::int32_t dy = -2; dy <= 2; ++dy)
        for (std::int32_t dx = -2; dx <= 2; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const std::int32_t d = grid_.find_cell({k.x + dx, k.y + dy, k.z + dz});
          if (d >= 0) out.id[out.size++] = d;
        }
  }
  bool within_eps(std::uint32_t i, std::uint32_t j) const {
    return (points_[i] - points_[j]).squaredNorm() <= eps2_;
  }

  void find_core_points(std::size_t n, std::size_t min_points) {
    const std::size_t m = grid_.num_cells();
    core_.assign(n, 0);
    cell_has_core_.assign(m, 0);
    NeighbourCells near;
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t own = grid_.cell_size_of(c);
      const bool full = own >= min_points;
      if (!full) list_neighbour_cells(c, near);
      for (const std::uint32_t* i = grid_.cell_begin(c); i != grid_.cell_end(c); ++i) {
        if (!full && !has_neighbours(*i, near, min_points - own)) continue;
        core_[*i] = 1;
        cell_has_core_[c] = 1;
      }
    }
  }
  /// Whether point i has at least `wanted` neighbours in the cells `near`.
  bool has_neighbours(std::uint32_t i, const NeighbourCells& near, std::size_t wanted) const {
    std::size_t found = 0;
    for (const std::int32_t d : near) {
      const auto dc = static_cast<std::size_t>(d);
      for (const std::uint32_t* j = grid_.cell_begin(dc); j != grid_.cell_end(dc); ++j)
        if (within_eps(i, *j) && ++found >= wanted) return true;
    }
    return false;
  }
  /// Union-find over the cells: cells joined by a pair of core points within eps.
  void connect_core_cells() {
    const std::size_t m = grid_.num_cells();
    parent_.resize(m);
    for (std::size_t c = 0; c < m; ++c) parent_[c] = static_cast<std::int32_t>(c);
    NeighbourCells near;
    for (std::size_t c = 0; c < m; ++c) {
      if (!cell_has_core_[c]) continue;
      list_neighbour_cells(c, near);
      for (const std::int32_t d : near) {
        const auto dc = static_cast<std::size_t>(d);
        if (dc < c || !cell_has_core_[dc]) continue;  // each pair once
        const std::int32_t a = root(static_cast<std::int32_t>(c)), b = root(d);
        if (a != b && core_pair_within_eps(c, dc)) parent_[static_cast<std::size_t>(b)] = a;
      }
    }
  }
  std::int32_t root(std::int32_t c) {
    while (parent_[static_cast<std::size_t>(c)] != c) {
      auto& up = parent_[static_cast<std::size_t>(c)];
      up = parent_[static_cast<std::size_t>(up)];  // path halving
      c = up;
    }
    return c;
  }
  bool core_pair_within_eps(std::size_t a, std::size_t b) const {
    for (const std::uint32_t* i = grid_.cell_begin(a); i != grid_.cell_end(a); ++i) {
      if (!core_[*i]) continue;
      for (const std::uint32_t* j = grid_.cell_begin(b); j != grid_.cell_end(b); ++j)
        if (core_[*j] && within_eps(*i, *j)) return true;
    }
    return false;
  }

  /// Cluster ids in the order of each cluster's lowest core point, as the canonical order
  /// numbers them; core points take their cluster's id, and so does each cell with a core.
  std::int32_t number_clusters(std::vector<std::int32_t>& labels) {
    const std::size_t m = grid_.num_cells();
    cluster_of_root_.assign(m, kDbscanNoise);
    std::int32_t clusters = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (!core_[i]) continue;
      std::int32_t& id = cluster_of_root_[static_cast<std::size_t>(
          root(grid_.cell_of(static_cast<std::uint32_t>(i))))];
      if (id == kDbscanNoise) id = clusters++;
      labels[i] = id;
    }
    cell_cluster_.assign(m, kDbscanNoise);
    for (std::size_t c = 0; c < m; ++c)
      if (cell_has_core_[c])
        cell_cluster_[c] =
            cluster_of_root_[static_cast<std::size_t>(root(static_cast<std::int32_t>(c)))];
    return clusters;
  }

  /// A point that is not a core joins the lowest-numbered cluster with a core point within
  /// eps of it; the core points of its own cell all are.
  void label_border_points(std::vector<std::int32_t>& labels) const {
    NeighbourCells near;
    for (std::size_t c = 0; c < grid_.num_cells(); ++c) {
      bool listed = false;
      for (const std::uint32_t* i = grid_.cell_begin(c); i != grid_.cell_end(c); ++i) {
        if (core_[*i]) continue;
        if (!listed) list_neighbour_cells(c, near), listed = true;
        std::int32_t best = cell_cluster_[c];
        for (const std::int32_t d : near) {
          const auto dc = static_cast<std::size_t>(d);
          const std::int32_t id = cell_cluster_[dc];
          if (id == kDbscanNoise || (best != kDbscanNoise && id >= best)) continue;
          if (reaches_core(*i, dc)) best = id;
        }
        labels[*i] = best;
      }
    }
  }
  bool reaches_core(std::uint32_t i, std::size_t c) const {
    for (const std::uint32_t* j = grid_.cell_begin(c); j != grid_.cell_end(c); ++j)
      if (core_[*j] && within_eps(i, *j)) return true;
    return false;
  }

  search::PointGrid grid_;
  std::vector<std::uint8_t> finite_;  ///< per point: the grid's mask
  const Eigen::Vector3f* points_ = nullptr;
  float eps2_ = 0;
  std::vector<std::uint8_t> core_;  ///< per point
  std::vector<std::uint8_t> cell_has_core_;
  std::vector<std::int32_t> parent_;  ///< union-find over cells
  std::vector<std::int32_t> cluster_of_root_;
  std::vector<std::int32_t> cell_cluster_;  ///< cluster of a cell's core points, or noise
};

}  // namespace dlivo::dynamic
