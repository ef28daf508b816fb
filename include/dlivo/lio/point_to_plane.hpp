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
/// the residual is evaluated again. Neighbourhoods are kept only while more than a quarter of
/// the recent map states were associated more than once (reused_neighbourhoods() counts).
class PointToPlane {
 public:
  using Settings = PointToPlaneSettings;

  explicit PointToPlane(const Settings& settings = {}) : s_(settings) {
    DLIVO_ENSURE(s_.num_neighbors >= 3 && s_.num_neighbors <= map::VoxelMap::kMaxK,
                 "PointToPlane: num_neighbors must be in [3, 64]");
    DLIVO_ENSURE(s_.point_noise > 0.0, "PointToPlane: point_noise must be positive");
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
    if (matches_.capacity() < count) matches_.reserve(2 * count);  // headroom for larger scans
    if (cache_.capacity() < count) cache_.reserve(2 * count);
    if (cache_.size() < count) cache_.resize(count);
    note_association(map.revision());
    const double var0 = s_.point_noise * s_.point_noise;
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3d pb = point_of(i).template cast<double>();
      const Eigen::Vector3d pw = R * pb + p;
      const map::Plane<double>* plane = neighbourhood_plane(map, cache_[i], pw.cast<float>());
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

 private:
  /// Lets fit_plane read the neighbour positions in place.
  struct NeighborPositions {
    const map::Neighbor* n;
    const Eigen::Vector3f& operator[](std::size_t i) const { return n[i].p; }
  };

  /// A point's last neighbourhood: where it was searched, how far the query may move and keep
  /// the same k nearest map points, and the plane fitted to them.
  struct Neighbourhood {
    std::uint64_t revision = 0;  ///< of the map searched; another map state: search again
    Eigen::Vector3f query = Eigen::Vector3f::Zero();
    float slack = -1.0f;  ///< [m]; < 0: search again
    map::Plane<double> plane;
  };

  /// The plane of the k nearest map points to `q` (nullptr: fewer than k within reach). While
  /// neighbourhoods are kept, from `nb` when they cannot have changed since, else searched,
  /// fitted and stored in `nb`; otherwise searched and fitted without touching `nb`.
  const map::Plane<double>* neighbourhood_plane(const map::VoxelMap& map, Neighbourhood& nb,
                                                const Eigen::Vector3f& q) {
    const bool keep = keep_neighbourhoods();
    if (keep && nb.revision == map.revision() && nb.slack > 0.0f &&
        (q - nb.query).squaredNorm() < nb.slack * nb.slack) {
      ++reused_;
      return &nb.plane;
    }
    const int k = s_.num_neighbors;
    const float max_d = static_cast<float>(s_.max_neighbor_distance);
    // One neighbour more than the fit needs: its distance bounds how far q may move.
    const int k_search = keep ? std::min(k + 1, map::VoxelMap::kMaxK) : k;
    const int found = map.knn(q, k_search, max_d, neighbors_.data());
    if (keep) {
      nb.revision = map.revision();
      nb.query = q;
      nb.slack = -1.0f;
    }
    if (found < k) return nullptr;
    map::Plane<double>& plane = keep ? nb.plane : scratch_;
    plane = map::fit_plane<double>(NeighborPositions{neighbors_.data()},
                                   static_cast<std::size_t>(k), s_.plane);
    if (keep && k_search > k) {
      const float d_k = std::sqrt(neighbors_[static_cast<std::size_t>(k - 1)].squared_distance);
      // Without a (k+1)-th neighbour within max_d, the k must stay within max_d.
      const float d_next =
          found > k ? std::sqrt(neighbors_[static_cast<std::size_t>(k)].squared_distance) : max_d;
      // 0.1 mm below the bounds, for the rounding of the float distances.
      nb.slack = std::min(0.5f * (d_next - d_k), map.face_distance(q)) - 1e-4f;
    }
    return &plane;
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
  std::vector<Neighbourhood> cache_;  ///< by point index
  map::Plane<double> scratch_;        ///< the fit while neighbourhoods are not kept
  std::size_t reused_ = 0;
  std::uint64_t last_revision_ = 0;
  bool repeated_ = false;
  double repeat_share_ = 1.0;  ///< starts by keeping them
  PoseNormalEquations eq_;
};

}  // namespace dlivo::lio
