// Moving objects: rigid pedestrians (legs and arms swinging with the distance walked) and cars
// on piecewise-linear paths, their pose at any time, and a per-time snapshot that ray-casts them.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/sim/bvh.hpp>
#include <dlivo/sim/hit.hpp>
#include <dlivo/sim/primitives.hpp>
#include <dlivo/sim/texture.hpp>

namespace dlivo::sim {

/// One rigid part of a mover. Its shape lives in the part frame; T_mover_part =
/// (rotation about the mover's y axis through `pivot` by swing(t)) * rest.
struct MoverPart {
  Shape shape;
  int texture = 0;  ///< index into Mover::textures
  Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  ///< swing axis point, mover frame [m]
  double swing = 0.0;  ///< swing amplitude [rad], signed; angle = swing * sin(gait phase)
};

struct Mover {
  enum class Kind : std::uint8_t { kPedestrian, kCar };
  Kind kind = Kind::kPedestrian;  ///< pedestrian or car
  /// Path knots in the world x-y plane, strictly increasing times [s]; equal consecutive
  /// positions make a stop. The mover exists only from the first to the last knot time (a
  /// pedestrian of a crowd appears for one crossing), see active().
  std::vector<double> knot_t;
  std::vector<Eigen::Vector2d> knot_xy;
  double ground_z = 0.0;  ///< world height of the mover frame origin (the ground) [m]
  double stride = 1.4;    ///< distance per gait cycle [m]
  std::vector<MoverPart> parts;
  std::vector<Texture> textures;
  std::vector<double> knot_dist;  ///< distance walked at each knot [m]; set by finalize()

  bool active(double t) const { return t >= knot_t.front() && t <= knot_t.back(); }

  /// Check the knots and precompute the distances (the gait phase needs them per query).
  void finalize() {
    DLIVO_ENSURE(knot_t.size() >= 2 && knot_t.size() == knot_xy.size(),
                 "mover: needs at least two knots of time and position");
    knot_dist.assign(knot_t.size(), 0.0);
    for (std::size_t i = 1; i < knot_t.size(); ++i) {
      DLIVO_ENSURE(knot_t[i] > knot_t[i - 1], "mover: knot times must increase strictly");
      knot_dist[i] = knot_dist[i - 1] + (knot_xy[i] - knot_xy[i - 1]).norm();
    }
  }

  /// Pose of the mover frame (x forward along the path, z up) at `t`, and the gait phase.
  Eigen::Isometry3d pose(double t, double* gait_phase = nullptr) const {
    DLIVO_ENSURE(knot_dist.size() == knot_t.size() && knot_t.size() >= 2,
                 "mover: call finalize() after setting the knots");
    std::size_t k = 0;
    if (t >= knot_t.back()) {
      k = knot_t.size() - 2;
    } else if (t > knot_t.front()) {
      k = static_cast<std::size_t>(std::upper_bound(knot_t.begin(), knot_t.end(), t) -
                                   knot_t.begin()) -
          1;
    }
    const double u = std::clamp((t - knot_t[k]) / (knot_t[k + 1] - knot_t[k]), 0.0, 1.0);
    const Eigen::Vector2d xy = (1 - u) * knot_xy[k] + u * knot_xy[k + 1];
    // Heading of the segment, or of the last moving one during a stop.
    std::size_t h = k;
    while (h > 0 && (knot_xy[h + 1] - knot_xy[h]).squaredNorm() < 1e-12) --h;
    Eigen::Vector2d dir = knot_xy[h + 1] - knot_xy[h];
    if (dir.squaredNorm() < 1e-12) dir = Eigen::Vector2d(1, 0);
    if (gait_phase) {
      const double dist = (1 - u) * knot_dist[k] + u * knot_dist[k + 1];
      *gait_phase = 2 * 3.14159265358979323846 * dist / stride;
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(std::atan2(dir.y(), dir.x()), Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(xy.x(), xy.y(), ground_z);
    return T;
  }

  /// T_mover_part for a gait phase.
  Eigen::Isometry3d part_pose(const MoverPart& part, double gait_phase) const {
    if (part.swing == 0.0) return part.rest;
    const double angle = part.swing * std::sin(gait_phase);
    Eigen::Isometry3d swing = Eigen::Isometry3d::Identity();
    swing.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
    swing.translation() = part.pivot - swing.linear() * part.pivot;
    return swing * part.rest;
  }

  /// Bounds of every part over any swing, in the mover frame.
  Aabb local_bounds() const {
    Aabb b;
    for (const auto& part : parts) {
      const Aabb s = part.shape.bounds();
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? s.hi.x() : s.lo.x(), (c & 2) ? s.hi.y() : s.lo.y(),
                                     (c & 4) ? s.hi.z() : s.lo.z());
        const Eigen::Vector3d q = part.rest * corner;
        // A swing about y keeps the distance to the pivot in x-z: bound by that radius.
        const double r =
            part.swing == 0.0 ? 0.0 : std::hypot(q.x() - part.pivot.x(), q.z() - part.pivot.z());
        b.grow(q);
        if (r > 0.0) {
          b.grow(Eigen::Vector3d(part.pivot.x() + r, q.y(), part.pivot.z() + r));
          b.grow(Eigen::Vector3d(part.pivot.x() - r, q.y(), part.pivot.z() - r));
        }
      }
    }
    return b;
  }
};

/// All movers posed at one time: world transforms of every part and a BVH over the movers'
/// world boxes. Reused across times without allocating once warm.
class MoverSnapshot {
 public:
  void pose(const std::vector<Mover>& movers, double t) {
    movers_ = &movers;
    t_ = t;
    parts_.clear();
    first_part_.clear();
    boxes_.clear();
    active_.clear();
    for (const Mover& m : movers) {
      first_part_.push_back(static_cast<int>(parts_.size()));
      if (!m.active(t)) continue;
      double phase = 0.0;
      const Eigen::Isometry3d T_wm = m.pose(t, &phase);
      for (const MoverPart& part : m.parts) {
        const Eigen::Isometry3d T_wp = T_wm * m.part_pose(part, phase);
        parts_.push_back({T_wp.linear(), T_wp.translation()});
      }
      boxes_.push_back(world_box(m.local_bounds(), T_wm));
      active_.push_back(static_cast<int>(first_part_.size()) - 1);
    }
    first_part_.push_back(static_cast<int>(parts_.size()));
    bvh_.build(boxes_, Bvh::Split::kMedian);
  }

  double time() const { return t_; }

  /// Nearest mover hit of the ray o + t d with t in [tmin, tmax].
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
                 Hit& hit) const {
    bool found = false;
    bvh_.traverse(o, d, d.cwiseInverse(), tmin, tmax, [&](int item, double& t_limit) {
      if (intersect_mover(active_[static_cast<std::size_t>(item)], o, d, tmin, t_limit, hit)) {
        t_limit = hit.t;
        found = true;
      }
    });
    return found;
  }

  /// The same query testing every part of every mover.
  bool intersect_brute(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
                       Hit& hit) const {
    bool found = false;
    for (int m = 0; m + 1 < static_cast<int>(first_part_.size()); ++m)
      if (intersect_mover(m, o, d, tmin, tmax, hit)) tmax = hit.t, found = true;
    return found;
  }

  /// Distance from world point `p` to the nearest mover surface, and which mover (1-based).
  double surface_distance(const Eigen::Vector3d& p, int* instance = nullptr) const {
    double best = std::numeric_limits<double>::infinity();
    for (int m = 0; m + 1 < static_cast<int>(first_part_.size()); ++m) {
      const Mover& mover = (*movers_)[static_cast<std::size_t>(m)];
      const auto n_parts = static_cast<std::size_t>(first_part_[m + 1] - first_part_[m]);
      for (std::size_t j = 0; j < n_parts; ++j) {
        const PartPose& pp = parts_[static_cast<std::size_t>(first_part_[m]) + j];
        const double dist =
            sim::surface_distance(mover.parts[j].shape, pp.R.transpose() * (p - pp.t));
        if (dist < best) {
          best = dist;
          if (instance) *instance = m + 1;
        }
      }
    }
    return best;
  }

 private:
  struct PartPose {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };

  static Aabb world_box(const Aabb& local, const Eigen::Isometry3d& T) {
    Aabb b;
    for (int c = 0; c < 8; ++c)
      b.grow(T * Eigen::Vector3d((c & 1) ? local.hi.x() : local.lo.x(),
                                 (c & 2) ? local.hi.y() : local.lo.y(),
                                 (c & 4) ? local.hi.z() : local.lo.z()));
    return b;
  }

  bool intersect_mover(int m, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin,
                       double tmax, Hit& hit) const {
    const Mover& mover = (*movers_)[static_cast<std::size_t>(m)];
    bool found = false;
    const auto n_parts = static_cast<std::size_t>(first_part_[m + 1] - first_part_[m]);
    for (std::size_t j = 0; j < n_parts; ++j) {
      const PartPose& pp = parts_[static_cast<std::size_t>(first_part_[m]) + j];
      const Eigen::Vector3d o_p = pp.R.transpose() * (o - pp.t);
      const Eigen::Vector3d d_p = pp.R.transpose() * d;
      double t;
      Eigen::Vector3d n;
      if (sim::intersect(mover.parts[j].shape, o_p, d_p, tmin, tmax, t, n)) {
        tmax = t;
        found = true;
        hit.t = t;
        hit.tex_p = o_p + t * d_p;  // mover textures move with their part
        hit.tex_n = n;
        hit.normal = pp.R * n;
        hit.texture = &mover.textures[static_cast<std::size_t>(mover.parts[j].texture)];
        hit.primitive = static_cast<int>(j);
        hit.instance = m + 1;
      }
    }
    return found;
  }

  const std::vector<Mover>* movers_ = nullptr;
  double t_ = 0.0;
  std::vector<PartPose> parts_;
  std::vector<int> first_part_;
  std::vector<Aabb> boxes_;  ///< world boxes of the active movers
  std::vector<int> active_;  ///< mover index of each box
  Bvh bvh_;
};

}  // namespace dlivo::sim
