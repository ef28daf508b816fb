// Spatial consistency check (SCC): turn the sparse unstable S-T readings of one scan into
// whole dynamic objects and drop the false positives.
//
// 1. Upsample: every dense point of the scan within `upsample_radius` of an unstable query
//    point becomes a candidate (S-T normals are computed on a downsampled query set, and
//    motion along a surface is invisible to them, so objects are only partly unstable).
// 2. DBSCAN the candidates; clusters smaller than `min_cluster_points` are isolated false
//    positives.
// 3. Reject clusters of which more than `max_static_overlap` of the points lie on static
//    structure: a real mover occupies space that was free just before, a false positive lies
//    on structure. What counts as structure is the caller's predicate; the detector asks the
//    short-term map whether the place was already occupied `occupancy_age` before (a point
//    of then within `occupancy_radius`): a mover at walking speed has moved on by far more
//    than that radius, and the test does not depend on labels, so a leak never feeds back. Reject
//    too clusters larger than `max_cluster_extent`: no mover is the size of a room, but a burst of
//    false positives (a first frame without temporal support) can be.
// 4. Grow the surviving clusters through the dense scan: points within `grow_radius` of a
//    dynamic point join unless they lie on structure (the floor under a foot, a wall a
//    shoulder brushes) or beyond `grow_margin` of the cluster's box, so a mover is labelled
//    whole although only parts of it were unstable or upsampled.
// The grown clusters are the dynamic points of the scan.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/dynamic/dbscan.hpp>
#include <dlivo/dynamic/detail/region_growth.hpp>
#include <dlivo/search/point_grid.hpp>

namespace dlivo::dynamic {

struct ConsistencySettings {
  double upsample_radius = 0.25;   ///< dense points this close to an unstable point join [m]
  DbscanSettings dbscan{0.2, 5};   ///< clustering of the candidates
  int min_cluster_points = 10;     ///< smaller clusters are dropped as isolated [count]
  double static_voxel_size = 0.2;  ///< voxel of the short-term static voxel map [m]
  int static_min_frames = 12;      ///< static in this many of the last 32 frames: structure [count]
  double occupancy_age = 0.5;      ///< a point with a neighbour this much older lies on ... [s]
  double occupancy_radius = 0.05;  ///< ... structure, the neighbour being within this [m]
  double max_static_overlap = 0.5;  ///< clusters with a larger static share are rejected [ratio]
  double max_cluster_extent = 5.0;  ///< clusters with a longer box diagonal are rejected [m]
  double grow_radius = 0.15;  ///< accepted clusters grow through points this close [m]; 0: off
  double grow_margin = 0.3;   ///< growth stays within the cluster's box widened by this [m]
};

/// Counters of one run, for diagnostics and tests.
struct ConsistencyStats {
  std::size_t candidates = 0;
  std::size_t clusters = 0;
  std::size_t isolated = 0;         ///< clusters dropped for their size
  std::size_t rejected_static = 0;  ///< clusters dropped for their static overlap
  std::size_t rejected_large = 0;   ///< clusters dropped for their extent
  std::size_t accepted = 0;
  std::size_t grown = 0;  ///< points added by growing the accepted clusters
  std::size_t dynamic_points = 0;
};

class SpatialConsistencyCheck {
 public:
  void reserve(std::size_t points) {
    dbscan_.reserve(points);
    candidate_of_.reserve(points);
    candidates_.reserve(points);
    positions_.reserve(points);
    labels_.reserve(points);
    on_structure_.reserve(points);
    dynamic_.reserve(points);
    cluster_of_.reserve(points);
    region_.reserve(points);
  }

  /// Run on one scan. `scan_grid` indexes the scan's valid points; `seeds` are indices of the
  /// unstable query points; `on_structure(const Eigen::Vector3f&) -> bool` says whether a
  /// point lies on static structure; only points with a non-zero `eligible` entry (all if
  /// null) may join a cluster (the detector keeps undecided points out: they get their own,
  /// delayed decision). Afterwards dynamic_points() lists the dynamic indices.
  template <typename OnStructure>
  const ConsistencyStats& run(const Eigen::Vector3f* points, std::size_t n,
                              const search::PointGrid& scan_grid, const std::uint32_t* seeds,
                              std::size_t n_seeds, OnStructure&& on_structure,
                              const ConsistencySettings& s,
                              const std::uint8_t* eligible = nullptr) {
    stats_ = {};
    dynamic_.clear();
    candidates_.clear();
    positions_.clear();
    if (n_seeds == 0) return stats_;
    candidate_of_.assign(n, 0);
    const auto r = static_cast<float>(s.upsample_radius);
    for (std::size_t k = 0; k < n_seeds; ++k) {
      scan_grid.for_each_in_radius(points[seeds[k]], r, [&](std::uint32_t i, float) {
        if (candidate_of_[i] == 0 && (eligible == nullptr || eligible[i] != 0)) {
          candidate_of_[i] = 1;
          candidates_.push_back(i);
        }
      });
    }
    stats_.candidates = candidates_.size();
    for (std::uint32_t i : candidates_) positions_.push_back(points[i]);
    const std::int32_t clusters =
        dbscan_.run(positions_.data(), positions_.size(), s.dbscan, labels_);
    stats_.clusters = static_cast<std::size_t>(clusters);
    on_structure_.resize(candidates_.size());
    for (std::size_t c = 0; c < candidates_.size(); ++c)
      on_structure_[c] = labels_[c] >= 0 && on_structure(positions_[c]) ? 1 : 0;
    // Per cluster: size and static overlap.
    sizes_.assign(static_cast<std::size_t>(clusters), 0);
    on_static_.assign(static_cast<std::size_t>(clusters), 0);
    box_lo_.assign(static_cast<std::size_t>(clusters), Eigen::Vector3f::Constant(1e30f));
    box_hi_.assign(static_cast<std::size_t>(clusters), Eigen::Vector3f::Constant(-1e30f));
    for (std::size_t c = 0; c < candidates_.size(); ++c) {
      const std::int32_t id = labels_[c];
      if (id < 0) continue;
      const auto u = static_cast<std::size_t>(id);
      ++sizes_[u];
      if (on_structure_[c]) ++on_static_[u];
      box_lo_[u] = box_lo_[u].cwiseMin(positions_[c]);
      box_hi_[u] = box_hi_[u].cwiseMax(positions_[c]);
    }
    accept_.assign(static_cast<std::size_t>(clusters), 0);
    for (std::size_t id = 0; id < sizes_.size(); ++id) {
      if (sizes_[id] < static_cast<std::size_t>(s.min_cluster_points)) {
        ++stats_.isolated;
      } else if (static_cast<double>(on_static_[id]) >
                 s.max_static_overlap * static_cast<double>(sizes_[id])) {
        ++stats_.rejected_static;
      } else if ((box_hi_[id] - box_lo_[id]).norm() > s.max_cluster_extent) {
        ++stats_.rejected_large;
      } else {
        accept_[id] = 1;
        ++stats_.accepted;
      }
    }
    // candidate_of_ now marks the points of accepted clusters (1), which the growth passes
    // over; reset it first.
    for (std::uint32_t i : candidates_) candidate_of_[i] = 0;
    cluster_of_.clear();
    // Accepted clusters keep their points, except the upsampled ones that lie on structure
    // (the floor around a foot): they linked the cluster together but are not the mover.
    for (std::size_t c = 0; c < candidates_.size(); ++c) {
      const std::int32_t id = labels_[c];
      if (id < 0 || !accept_[static_cast<std::size_t>(id)]) continue;
      candidate_of_[candidates_[c]] = 1;
      if (on_structure_[c]) continue;
      dynamic_.push_back(candidates_[c]);
      cluster_of_.push_back(id);
    }
    if (s.grow_radius > 0.0) {
      const auto gr = static_cast<float>(s.grow_radius);
      const Eigen::Vector3f margin = Eigen::Vector3f::Constant(static_cast<float>(s.grow_margin));
      region_.begin(scan_grid, [&](std::size_t i) {
        return candidate_of_[i] == 0 && (eligible == nullptr || eligible[i] != 0);
      });
      for (std::size_t f = 0; f < dynamic_.size(); ++f) {  // dynamic_ doubles as BFS queue
        const auto id = static_cast<std::size_t>(cluster_of_[f]);
        const Eigen::Vector3f lo = box_lo_[id] - margin, hi = box_hi_[id] + margin;
        region_.visit_near(scan_grid, points[dynamic_[f]], gr, [&](std::uint32_t j) {
          const Eigen::Vector3f& p = points[j];
          if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) return false;
          if (!on_structure(p)) {
            dynamic_.push_back(j);
            cluster_of_.push_back(static_cast<std::int32_t>(id));
            ++stats_.grown;
          }
          return true;
        });
      }
    }
    stats_.dynamic_points = dynamic_.size();
    return stats_;
  }

  /// Indices (into the scan) of the points of accepted clusters, from the last run.
  const std::vector<std::uint32_t>& dynamic_points() const { return dynamic_; }
  const ConsistencyStats& stats() const { return stats_; }

 private:
  PointDbscan dbscan_;
  std::vector<std::uint8_t> candidate_of_;
  detail::RegionGrowth region_;
  std::vector<std::uint32_t> candidates_;
  std::vector<Eigen::Vector3f> positions_;
  std::vector<std::int32_t> labels_;
  std::vector<std::uint8_t> on_structure_;
  std::vector<std::size_t> sizes_, on_static_;
  std::vector<std::uint8_t> accept_;
  std::vector<std::uint32_t> dynamic_;
  std::vector<std::int32_t> cluster_of_;  ///< accepted cluster of each dynamic_ entry
  std::vector<Eigen::Vector3f> box_lo_, box_hi_;
  ConsistencyStats stats_;
};

}  // namespace dlivo::dynamic
