// PointGrid: a voxel grid over one fixed array of points (one scan, one candidate set), built
// in linear time, answering "which points share this voxel" and exact radius queries.
//
// The cells are stored compressed (CSR): one hash lookup per distinct voxel at build time,
// members of a cell contiguous in memory. Rebuilding for the next scan reuses every buffer,
// so a warm grid allocates nothing.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo::search {

class PointGrid {
 public:
  /// Index the points whose mask entry is non-zero (all when mask is null) in voxels of edge
  /// `cell_size` [m]. The grid keeps a pointer to `points`: it must outlive the queries.
  void build(const Eigen::Vector3f* points, std::size_t n, float cell_size,
             const std::uint8_t* mask = nullptr) {
    DLIVO_ENSURE(cell_size > 0.0f, "PointGrid: cell size must be positive");
    points_ = points;
    n_ = n;
    cell_size_ = cell_size;
    inv_ = 1.0f / cell_size;
    index_.clear();
    cell_keys_.clear();
    cell_of_.assign(n, -1);
    counts_.clear();
    VoxelKey last{detail::kEmptyVoxelCoordinate, 0, 0};
    std::int32_t last_cell = -1;
    for (std::size_t i = 0; i < n; ++i) {
      if (mask != nullptr && mask[i] == 0) continue;
      const Eigen::Vector3f& p = points[i];
      const VoxelKey key = voxel_of(p.x(), p.y(), p.z(), inv_);
      if (last_cell < 0 || key != last) {
        last = key;
        last_cell = cell_for(key);
      }
      cell_of_[i] = last_cell;
      ++counts_[static_cast<std::size_t>(last_cell)];
    }
    scatter_members();
  }

  /// Index the points of `fine` in voxels of twice its edge, exactly as build() would with
  /// edge 2 s and the same mask: a fine key halved (rounding down) is the coarse key, since
  /// floor(floor(x / s) / 2) = floor(x / 2s) and 1 / 2s is 1 / s halved exactly in floating
  /// point. Fine cells are numbered by their first member, so taking coarse cells in the order
  /// the fine cells reach them numbers them by first member too, as build() does; members keep
  /// their input order. One hash lookup per fine cell instead of one per run of points.
  void build_parent(const PointGrid& fine) {
    DLIVO_ENSURE(&fine != this, "PointGrid::build_parent: the fine grid must be another grid");
    points_ = fine.points_;
    n_ = fine.n_;
    cell_size_ = 2.0f * fine.cell_size_;
    inv_ = 0.5f * fine.inv_;
    index_.clear();
    cell_keys_.clear();
    counts_.clear();
    parent_of_.resize(fine.num_cells());
    for (std::size_t c = 0; c < fine.num_cells(); ++c) {
      const VoxelKey& k = fine.cell_keys_[c];
      const std::int32_t id = cell_for({half_down(k.x), half_down(k.y), half_down(k.z)});
      parent_of_[c] = id;
      counts_[static_cast<std::size_t>(id)] += static_cast<std::uint32_t>(fine.cell_size_of(c));
    }
    cell_of_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const std::int32_t f = fine.cell_of_[i];
      cell_of_[i] = f < 0 ? -1 : parent_of_[static_cast<std::size_t>(f)];
    }
    scatter_members();
  }

  /// The points the grid indexes (those given to build()).
  const Eigen::Vector3f* points() const { return points_; }
  float cell_size() const { return cell_size_; }
  float inv_cell_size() const { return inv_; }
  std::size_t num_cells() const { return cell_keys_.size(); }
  std::size_t num_points() const { return members_.size(); }
  /// Cell of point i, -1 if it was masked out.
  std::int32_t cell_of(std::size_t i) const { return cell_of_[i]; }
  const VoxelKey& cell_key(std::size_t c) const { return cell_keys_[c]; }
  /// Cell id of a voxel key, -1 if no point lies in it.
  std::int32_t find_cell(const VoxelKey& key) const {
    const std::int32_t* id = index_.find(key);
    return id == nullptr ? -1 : *id;
  }
  /// Members of cell c: [begin, end) into the input indices.
  const std::uint32_t* cell_begin(std::size_t c) const { return members_.data() + offsets_[c]; }
  const std::uint32_t* cell_end(std::size_t c) const { return members_.data() + offsets_[c + 1]; }
  std::size_t cell_size_of(std::size_t c) const { return offsets_[c + 1] - offsets_[c]; }

  /// Call f(index, squared distance) for every indexed point within `radius` of q (exact:
  /// every cell the ball touches is visited).
  template <typename F>
  void for_each_in_radius(const Eigen::Vector3f& q, float radius, F&& f) const {
    for_each_in_radius_of_cells(
        q, radius, [](std::size_t) { return true; },
        [&](std::uint32_t i, float d2, std::size_t) { f(i, d2); });
  }

  /// for_each_in_radius over the cells for which visit_cell(cell id) holds, the others
  /// skipped without looking at their points; f(index, squared distance, cell id). A caller
  /// that keeps a per-cell count of points still of interest passes over spent cells.
  template <typename CellPred, typename F>
  void for_each_in_radius_of_cells(const Eigen::Vector3f& q, float radius, CellPred&& visit_cell,
                                   F&& f) const {
    const float r2 = radius * radius;
    any_cell_in_box(q, radius, [&](std::size_t c) {
      if (!visit_cell(c)) return false;
      for (const std::uint32_t* m = cell_begin(c); m != cell_end(c); ++m) {
        const float d2 = (points_[*m] - q).squaredNorm();
        if (d2 <= r2) f(*m, d2, c);
      }
      return false;  // visit every cell
    });
  }

  /// Whether pred(cell id) holds for some non-empty cell that the box q +- radius touches
  /// (the cells for_each_in_radius visits); stops at the first that does.
  template <typename Pred>
  bool any_cell_in_box(const Eigen::Vector3f& q, float radius, Pred&& pred) const {
    const VoxelKey lo = voxel_of(q.x() - radius, q.y() - radius, q.z() - radius, inv_);
    const VoxelKey hi = voxel_of(q.x() + radius, q.y() + radius, q.z() + radius, inv_);
    for (std::int32_t z = lo.z; z <= hi.z; ++z)
      for (std::int32_t y = lo.y; y <= hi.y; ++y)
        for (std::int32_t x = lo.x; x <= hi.x; ++x) {
          const std::int32_t c = find_cell({x, y, z});
          if (c >= 0 && pred(static_cast<std::size_t>(c))) return true;
        }
    return false;
  }

  /// Reserve for `points` points in `cells` cells.
  void reserve(std::size_t points, std::size_t cells) {
    index_.reserve(cells);
    cell_keys_.reserve(cells);
    counts_.reserve(cells);
    offsets_.reserve(cells + 1);
    cell_of_.reserve(points);
    parent_of_.reserve(cells);
    members_.reserve(points);
  }

 private:
  static std::int32_t half_down(std::int32_t k) { return k < 0 ? (k - 1) / 2 : k / 2; }

  /// The cell of `key`, opened (next id, no members yet) when it is new.
  std::int32_t cell_for(const VoxelKey& key) {
    const auto [id, inserted] =
        index_.try_emplace(key, static_cast<std::int32_t>(cell_keys_.size()));
    if (inserted) {
      cell_keys_.push_back(key);
      counts_.push_back(0);
    }
    return *id;
  }

  /// Prefix sums of counts_, then scatter: members of a cell keep their input order.
  void scatter_members() {
    offsets_.assign(counts_.size() + 1, 0);
    for (std::size_t c = 0; c < counts_.size(); ++c) offsets_[c + 1] = offsets_[c] + counts_[c];
    members_.resize(offsets_.back());
    for (std::size_t c = 0; c < counts_.size(); ++c) counts_[c] = offsets_[c];
    for (std::size_t i = 0; i < n_; ++i) {
      const std::int32_t c = cell_of_[i];
      if (c >= 0) members_[counts_[static_cast<std::size_t>(c)]++] = static_cast<std::uint32_t>(i);
    }
  }

  const Eigen::Vector3f* points_ = nullptr;
  std::size_t n_ = 0;
  float cell_size_ = 1.0f;
  float inv_ = 1.0f;
  VoxelHashMap<std::int32_t> index_;
  std::vector<VoxelKey> cell_keys_;
  std::vector<std::uint32_t> counts_;
  std::vector<std::uint32_t> offsets_;
  std::vector<std::int32_t> cell_of_;
  std::vector<std::int32_t> parent_of_;  ///< build_parent(): coarse cell of each fine cell
  std::vector<std::uint32_t> members_;
};

}  // namespace dlivo::search
