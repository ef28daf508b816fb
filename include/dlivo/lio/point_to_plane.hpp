// Point-to-plane residuals of scan points against the long-term map, their analytic pose
// Jacobians and the weighted normal equations the iterated filter update consumes.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/map/plane.hpp>
#include <dlivo/map/voxel_map.hpp>

namespace dlivo::lio {

/// r = n . (R p_B + p) + d: the signed distance of the body point p_B, placed with the pose
/// (R, p) = T_WB, to the map plane (n, d) [m].
template <typename Scalar>
Scalar point_to_plane_residual(const Eigen::Matrix<Scalar, 3, 1>& p_body,
                               const Eigen::Matrix<Scalar, 3, 3>& R,
                               const Eigen::Matrix<Scalar, 3, 1>& p,
                               const Eigen::Matrix<Scalar, 3, 1>& normal, Scalar offset) {
  return normal.dot(R * p_body + p) + offset;
}

/// dr / [dtheta, dp] for the perturbation R = R_hat Exp(dtheta), p = p_hat + dp (the contract
/// of docs/contracts.md). With q = R_hat (I + [dtheta]x) p_B + p_hat + dp, the residual moves by
/// -n^T R_hat [p_B]x dtheta + n^T dp, so dr/dtheta = (p_B x R_hat^T n)^T and dr/dp = n^T. The
/// plane is held fixed: the map is not part of the state.
template <typename Scalar>
Eigen::Matrix<Scalar, 1, 6> point_to_plane_jacobian(const Eigen::Matrix<Scalar, 3, 1>& p_body,
                                                    const Eigen::Matrix<Scalar, 3, 3>& R_hat,
                                                    const Eigen::Matrix<Scalar, 3, 1>& normal) {
  static_assert(std::is_floating_point_v<Scalar>,
                "point_to_plane_jacobian: Scalar must be float or double");
  Eigen::Matrix<Scalar, 1, 6> J;
  J.template head<3>() = p_body.cross(R_hat.transpose() * normal).transpose();
  J.template tail<3>() = normal.transpose();
  return J;
}

struct PointToPlaneSettings {
  int num_neighbors = 10;              ///< map points fitted per plane []
  double max_neighbor_distance = 1.0;  ///< the farthest of them may be this far [m]
  map::PlaneFitSettings plane;         ///< which fits count as planes
  double point_noise = 0.02;           ///< std of a scan point along the plane normal [m]
  double map_noise = 0.01;             ///< least off-plane noise assumed for map points [m]
  bool weight_by_quality = true;       ///< multiply weights by the planarity quality
  double max_residual = 0.1;           ///< larger residuals are wrong associations [m]
  /// A residual may also be at most this many standard deviations of its own noise
  /// (point_noise and plane thickness together) []; <= 0: off.
  double max_residual_sigma = 0.0;
  /// While neighbourhoods are kept (see PointToPlane), each search also keeps this many map
  /// points beyond num_neighbors: a later association of the same map state picks the k
  /// nearest among them without a search while the query has not moved far enough for another
  /// map point to get in. Speed only: the planes are those a search would fit [].
  int spare_neighbors = 4;
};

/// One associated scan point: the plane it lies on and how much the residual counts.
struct PlaneMatch {
  std::uint32_t point = 0;                            ///< index among the associated points
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  ///< map plane normal
  float offset = 0.0f;                                ///< map plane offset [m]
  float residual = 0.0f;                              ///< at the pose of the association [m]
  float weight = 0.0f;                                ///< inverse variance times quality [1/m^2]
};

/// The weighted Gauss-Newton system of all matches at one pose, in [dtheta, dp]:
/// H = sum w J^T J, b = sum w J^T r, cost = sum w r^2. A Gauss-Newton step on these alone
/// solves H dx = -b; the filter adds its prior.
struct PoseNormalEquations {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0.0;  ///< [1] (weighted squared residuals)
  int count = 0;      ///< residuals accumulated
};

/// Associates body points with planes of a VoxelMap at a given pose and accumulates the
/// normal equations. Buffers live in the object: after the first scan it allocates nothing.
///
/// Re-association at a nearby pose (the next iteration of the filter) reuses each point's last
/// neighbourhood when it provably has not changed: the map is the same (its revision), the
/// query stayed in its voxel (the same ring is searched), and it moved by less than half the
/// gap between its k-th and (k+1)-th nearest map points (no other point can have overtaken
/// one of the k). The plane fitted to them is then the one a new search would fit, and only
/// the residual is evaluated again. A query that moved farther still needs no search while
/// the k nearest at its new place are provably among the spare_neighbors more map points the
/// search kept: it moved by less than half the gap between the k-th and the farthest kept
/// point (and than the ring's guaranteed radius allows); the k are then picked and fitted
/// again from those. Neighbourhoods are kept only while more than a quarter of the recent map
/// states were associated more than once (reused_neighbourhoods() counts).
class PointToPlane {
 public:
  using Settings = PointToPlaneSettings;

  explicit PointToPlane(const Settings& settings = {}) : s_(settings) {
    DLIVO_ENSURE(s_.num_neighbors >= 3 && s_.num_neighbors <= map::VoxelMap::kMaxK,
                 "PointToPlane: num_neighbors must be in [3, 64]");
    DLIVO_ENSURE(s_.point_noise > 0.0, "PointToPlane: point_noise must be positive");
    DLIVO_ENSURE(s_.spare_neighbors >= 0, "PointToPlane: spare_neighbors must be >= 0");
    kept_per_point_ = std::min(s_.num_neighbors + std::max(s_.spare_neighbors, 1),
                               static_cast<int>(map::VoxelMap::kMaxK));
  }
  const Settings& settings() const { return s_; }

  /// For each of `count` body points (`point_of(i)`, scan-end body frame), finds its planes at
  /// the pose (R, p) and accumulates the residuals. Points without a valid plane, or with a
  /// residual beyond `gate` [m] (settings().max_residual when <= 0), contribute nothing.
  /// Returns the normal equations (also kept inside).
  template <typename PointOf>
  const PoseNormalEquations& associate(const map::VoxelMap& map, std::size_t count,
                                       PointOf&& point_of, const Eigen::Matrix3d& R,
                                       const Eigen::Vector3d& p, double gate = 0.0) {
    const double max_r = gate > 0.0 ? gate : s_.max_residual;
    eq_ = PoseNormalEquations{};
    matches_.clear();
    reused_ = 0;
    reselected_ = 0;
    if (matches_.capacity() < count) matches_.reserve(2 * count);  // headroom for larger scans
    if (cache_.capacity() < count) cache_.reserve(2 * count);
    if (cache_.size() < count) cache_.resize(count);
    const std::size_t kept = count * static_cast<std::size_t>(kept_per_point_);
    if (kept_.capacity() < kept) kept_.reserve(2 * kept);
    if (kept_.size() < kept) kept_.resize(kept);
    note_association(map.revision());
    const double var0 = s_.point_noise * s_.point_noise;
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3d pb = point_of(i).template cast<double>();
      const Eigen::Vector3d pw = R * pb + p;
      const map::Plane<double>* plane = neighbourhood_plane(map, i, pw.cast<float>());
      if (plane == nullptr || !plane->valid) continue;
      const double r = plane->signed_distance(pw);
      const double var = var0 + plane->distance_variance(pw, s_.map_noise);
      if (std::abs(r) > max_r) continue;
      if (s_.max_residual_sigma > 0.0 &&
          r * r > s_.max_residual_sigma * s_.max_residual_sigma * var)
        continue;
      const double w = (s_.weight_by_quality ? plane->quality : 1.0) / var;
      const Eigen::Matrix<double, 1, 6> J = point_to_plane_jacobian<double>(pb, R, plane->normal);
      eq_.H.noalias() += w * J.transpose() * J;
      eq_.b.noalias() += (w * r) * J.transpose();
      eq_.cost += w * r * r;
      ++eq_.count;
      PlaneMatch m;
      m.point = static_cast<std::uint32_t>(i);
      m.normal = plane->normal.cast<float>();
      m.offset = static_cast<float>(plane->offset);
      m.residual = static_cast<float>(r);
      m.weight = static_cast<float>(w);
      matches_.push_back(m);
    }
    return eq_;
  }

  const PoseNormalEquations& normal_equations() const { return eq_; }
  /// The matches of the last associate() call.
  const std::vector<PlaneMatch>& matches() const { return matches_; }
  /// Points of the last associate() call that kept their neighbourhood without a search.
  std::size_t reused_neighbourhoods() const { return reused_; }
  /// Of those, the points whose k nearest were picked again among the kept map points.
  std::size_t reselected_neighbourhoods() const { return reselected_; }

 private:
  /// Lets fit_plane read the neighbour positions in place.
  struct NeighborPositions {
    const map::Neighbor* n;
    const Eigen::Vector3f& operator[](std::size_t i) const { return n[i].p; }
  };

  /// A point's last neighbourhood: where it was searched, how far the query may move and keep
  /// the same k nearest map points, the plane fitted to them, and the map points kept for a
  /// re-selection (the nearest ones of the search, in kept_ from point * kept_per_point_).
  struct Neighbourhood {
    std::uint64_t revision = 0;  ///< of the map searched; another map state: search again
    Eigen::Vector3f query = Eigen::Vector3f::Zero();
    float slack = -1.0f;  ///< the same k in the same order within this move [m]; < 0: none
    float d_k = 0.0f;     ///< distance of the k-th nearest at `query` [m]
    float reach = -1.0f;  ///< every map point not kept is at least this far from `query` [m]
    int kept = 0;         ///< map points kept (>= k when the search fitted a plane)
    map::Plane<double> plane;
  };

  /// The plane of the k nearest map points to `q` (nullptr: fewer than k within reach) for the
  /// point `i`. While neighbourhoods are kept: from the point's last neighbourhood when the k
  /// cannot have changed since, re-selected among its kept map points when no other map point
  /// can have got in, else searched, fitted and stored; otherwise searched and fitted without
  /// touching the stored neighbourhood.
  const map::Plane<double>* neighbourhood_plane(const map::VoxelMap& map, std::size_t i,
                                                const Eigen::Vector3f& q) {
    const bool keep = keep_neighbourhoods();
    Neighbourhood& nb = cache_[i];
    Eigen::Vector3f* kept = kept_.data() + i * static_cast<std::size_t>(kept_per_point_);
    const int k = s_.num_neighbors;
    if (keep && nb.revision == map.revision() && nb.kept >= k) {
      const float moved = (q - nb.query).norm();
      if (moved < nb.slack) {
        ++reused_;
        return &nb.plane;
      }
      if (can_reselect(map, nb, q, moved)) {
        ++reused_;
        ++reselected_;
        return reselect(nb, kept, q);
      }
    }
    const float max_d = static_cast<float>(s_.max_neighbor_distance);
    const int k_search = keep ? kept_per_point_ : k;
    const int found = map.knn(q, k_search, max_d, neighbors_.data());
    if (keep) {
      nb.revision = map.revision();
      nb.query = q;
      nb.slack = -1.0f;
      nb.kept = found;
      for (int j = 0; j < found; ++j) kept[j] = neighbors_[static_cast<std::size_t>(j)].p;
    }
    if (found < k) return nullptr;
    map::Plane<double>& plane = keep ? nb.plane : scratch_;
    plane = map::fit_plane<double>(NeighborPositions{neighbors_.data()},
                                   static_cast<std::size_t>(k), s_.plane);
    if (keep && k_search > k) {
      const auto dist = [&](int j) {
        return std::sqrt(neighbors_[static_cast<std::size_t>(j)].squared_distance);
      };
      // Without a (k+1)-th neighbour within max_d, the k must stay within max_d; the same for
      // the kept ones. Points outside the searched ring lie beyond its guaranteed radius.
      const float d_next = found > k ? dist(k) : max_d;
      const float d_out = found == k_search ? dist(k_search - 1) : max_d;
      nb.d_k = dist(k - 1);
      nb.reach = std::min(d_out, map.guaranteed_radius(q));
      // 0.1 mm below the bounds, for the rounding of the float distances.
      nb.slack = std::min(0.5f * (d_next - nb.d_k), map.face_distance(q)) - 1e-4f;
    }
    return &plane;
  }

  /// Whether the k nearest map points to `q`, which moved by `moved` from nb.query, are all
  /// among the kept ones and inside the ring a search from `q` visits: each kept point moved
  /// at most `moved` closer, every other one at least nb.reach - moved away.
  bool can_reselect(const map::VoxelMap& map, const Neighbourhood& nb, const Eigen::Vector3f& q,
                    float moved) const {
    if (nb.kept <= s_.num_neighbors) return false;
    const float worst_k = nb.d_k + moved + 1e-4f;  // the new k-th is no farther
    return worst_k < nb.reach - moved && worst_k < map.guaranteed_radius(q);
  }

  /// The k nearest kept points to `q`, in ascending distance as a search returns them, and
  /// their plane; the kept points are reordered to match.
  const map::Plane<double>* reselect(Neighbourhood& nb, Eigen::Vector3f* kept,
                                     const Eigen::Vector3f& q) {
    const int n = nb.kept;
    for (int j = 0; j < n; ++j) {
      neighbors_[static_cast<std::size_t>(j)].p = kept[j];
      neighbors_[static_cast<std::size_t>(j)].squared_distance = (kept[j] - q).squaredNorm();
    }
    bool reordered = false;
    for (int j = 1; j < n; ++j) {  // stable insertion sort: a handful of points
      const map::Neighbor cur = neighbors_[static_cast<std::size_t>(j)];
      int pos = j;
      while (pos > 0 && neighbors_[static_cast<std::size_t>(pos - 1)].squared_distance >
                            cur.squared_distance) {
        neighbors_[static_cast<std::size_t>(pos)] = neighbors_[static_cast<std::size_t>(pos - 1)];
        --pos;
      }
      if (pos != j) {
        neighbors_[static_cast<std::size_t>(pos)] = cur;
        reordered = reordered || pos < s_.num_neighbors;
      }
    }
    if (!reordered) return &nb.plane;  // the same k in the same order: the same fit
    // Another k, or another order: the plane no longer is the one of the search, whose k the
    // slack vouches for; from now on only a re-selection may reuse the neighbourhood.
    nb.slack = -1.0f;
    for (int j = 0; j < n; ++j) kept[j] = neighbors_[static_cast<std::size_t>(j)].p;
    nb.plane = map::fit_plane<double>(NeighborPositions{neighbors_.data()},
                                      static_cast<std::size_t>(s_.num_neighbors), s_.plane);
    return &nb.plane;
  }

  /// Tracks how often a map state is associated more than once: the running share of map
  /// states (scans) that were. Keeping neighbourhoods costs a search for one more neighbour
  /// (about 5 %) and the stores, so they are kept only while re-associations are common.
  void note_association(std::uint64_t revision) {
    if (revision == last_revision_) {
      repeated_ = true;
      return;
    }
    if (last_revision_ != 0) repeat_share_ = 0.9 * repeat_share_ + (repeated_ ? 0.1 : 0.0);
    last_revision_ = revision;
    repeated_ = false;
  }
  bool keep_neighbourhoods() const { return repeat_share_ > 0.25; }

  Settings s_;
  std::array<map::Neighbor, map::VoxelMap::kMaxK> neighbors_{};
  std::vector<PlaneMatch> matches_;
  std::vector<Neighbourhood> cache_;   ///< by point index
  std::vector<Eigen::Vector3f> kept_;  ///< kept_per_point_ map points per point index
  int kept_per_point_ = 0;
  map::Plane<double> scratch_;  ///< the fit while neighbourhoods are not kept
  std::size_t reused_ = 0;
  std::size_t reselected_ = 0;
  std::uint64_t last_revision_ = 0;
  bool repeated_ = false;
  double repeat_share_ = 1.0;  ///< starts by keeping them
  PoseNormalEquations eq_;
};

}  // namespace dlivo::lio
