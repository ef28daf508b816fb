// Ground rule: beyond the paper. An undecided point that lies on the ground is static.
//
// Far ground is the sparsest structure a LiDAR sees: hit at grazing incidence, beyond the
// near edge of the field of view (a Mid-360 on a car sees the road only from 14 m on), each
// spot gets a few returns per second and never gathers K neighbours. The delayed queue then
// discards it, and the maps lose the one surface that holds a vehicle's height: on a
// generated Mid-360 street drive with ground-truth poses, 98 % of the road's 0.1 m voxels
// were missing from the static map. Movers stand on the ground but are not part of it: a
// point is ground when it is the lowest surface of its column in the short-term map, that
// surface spreads both ways (wider than a foot, unlike one scan line across a vertical face) and
// the point lies well below the sensor. A mover's points have its own lower body or the ground
// under them in their column, and a foot's patch is too narrow. The world's z axis must be up
// (gravity-aligned, as the estimator's world is).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include <dlivo/core/ensure.hpp>
#include <dlivo/dynamic/short_term_map.hpp>

namespace dlivo::dynamic {

struct GroundRuleSettings {
  /// false: the paper's rule, a point undecided at its last retry is discarded.
  bool enabled = true;
  /// Once the short-term map holds this much history, the rule judges an undecided point
  /// short of K neighbours at every retry, not only at its last one (any other undecided point
  /// at its last retry); negative: at the last retry only [s]. A road point released at its
  /// next retry is coloured from the image of the next frame, not from one taken 0.6 s
  /// later, through the car that has driven over it since, and it holds the vehicle's
  /// height from the next scan on. Before that much history, a column's view is one or two
  /// sweeps (what lies under a point is not seen yet) and the first scans' attitude is still
  /// settling: judged from the first scan on, the floor of an office walk's first two scans
  /// made the next six inconsistent with the LIO map.
  double every_retry_after = 0.5;
  double radius = 1.0;  ///< horizontal radius of the column around the point [m]
  double band = 0.1;    ///< points within this height of the point lie on its surface [m]
  /// The column reaches this far below the band: a point with any return there is on
  /// something standing (a mover's body, a car, a table), not on the ground [m].
  double depth = 1.0;
  /// Lower returns are looked for out to this horizontal radius, below a cone that falls by
  /// max_grade per metre from the band's floor (ground may slope): a car's hood or roof is
  /// the lowest surface of its own column when the car hides the road under it, but not
  /// of this wider one [m].
  double below_radius = 2.5;
  double max_grade = 0.1;  ///< [m/m]
  int min_support = 4;     ///< window points on the surface in the column, the point's own too []
  /// Their horizontal spread across its narrowest direction (standard deviation) [m]: a patch
  /// of ground spreads both ways, one scan line across a car's side or a wall's foot does not,
  /// nor does a foot.
  double min_spread = 0.15;
  /// The point lies at least this far below the sensor: further than the hood or roof of a car
  /// driving alongside a car-mounted sensor, whose top moves along itself, unseen by S-T
  /// normals, with its sides and the road under it below the field of view [m].
  double min_below_sensor = 1.0;
};

inline void validate(const GroundRuleSettings& s) {
  DLIVO_ENSURE(s.radius > 0.0 && s.band > 0.0 && s.depth >= 0.0 && s.below_radius >= 0.0 &&
                   s.max_grade >= 0.0 && s.min_support >= 1 && s.min_spread >= 0.0,
               "GroundRuleSettings: radius and band must be positive, depth, below_radius, "
               "max_grade and min_spread non-negative, min_support at least 1");
}

/// Whether q (world frame, z up), taken by a sensor at `origin`, lies on the ground by the
/// rule above, judged on the points of the short-term map.
inline bool on_ground(const ShortTermMap& map, const Eigen::Vector3f& q,
                      const Eigen::Vector3f& origin, const GroundRuleSettings& s) {
  if (!s.enabled || q.z() > origin.z() - static_cast<float>(s.min_below_sensor)) return false;
  const auto r = static_cast<float>(s.radius), band = static_cast<float>(s.band);
  const auto wide = static_cast<float>(std::max(s.radius, s.below_radius));
  const auto grade = static_cast<float>(s.max_grade);
  const float r2 = r * r, wide2 = wide * wide, floor = q.z() - band;
  const float bottom = floor - static_cast<float>(s.depth);
  // The column within `radius` first, its surface and anything under it: a point with
  // something under it, or with too little surface, fails on a box a sixth the size of the
  // wide one, whose search then never runs.
  int support = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sum_sq = Eigen::Matrix2d::Zero();
  const bool below_near = map.any_point_near_box(
      Eigen::Vector3f(q.x() - r, q.y() - r, bottom),
      Eigen::Vector3f(q.x() + r, q.y() + r, q.z() + band), [&](const search::TimedPoint& p) {
        const float dx = p.x - q.x(), dy = p.y - q.y();
        const float d2 = dx * dx + dy * dy;
        if (d2 > r2 || p.z < bottom || p.z > q.z() + band) return false;
        if (p.z < floor - grade * std::sqrt(d2)) return true;  // stands on it
        if (p.z < floor) return false;
        ++support;
        const Eigen::Vector2d d(dx, dy);
        sum += d;
        sum_sq += d * d.transpose();
        return false;
      });
  if (below_near || support < s.min_support) return false;
  const Eigen::Vector2d mean = sum / support;
  const Eigen::Matrix2d cov = sum_sq / support - mean * mean.transpose();
  // Smallest eigenvalue of the symmetric 2 x 2 spread.
  const double half_trace = 0.5 * cov.trace();
  const double gap = std::sqrt(std::max(0.0, half_trace * half_trace - cov.determinant()));
  if (half_trace - gap < s.min_spread * s.min_spread) return false;
  if (wide <= r) return true;
  // Then the ring out to below_radius, under the cone, which beyond `radius` lies at least
  // max_grade * radius under the floor.
  return !map.any_point_near_box(Eigen::Vector3f(q.x() - wide, q.y() - wide, bottom),
                                 Eigen::Vector3f(q.x() + wide, q.y() + wide, floor - grade * r),
                                 [&](const search::TimedPoint& p) {
                                   const float dx = p.x - q.x(), dy = p.y - q.y();
                                   const float d2 = dx * dx + dy * dy;
                                   return d2 > r2 && d2 <= wide2 && p.z >= bottom &&
                                          p.z < floor - grade * std::sqrt(d2);
                                 });
}

}  // namespace dlivo::dynamic
