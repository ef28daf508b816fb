// Rigid alignment of an estimated trajectory to a reference using whole poses (positions and
// orientations), for scoring maps built in the estimate's frame.
//
// The ATE aligns positions only (the field's convention, as evo does). For a map that is not
// enough: on a nearly straight path the positions barely fix the rotation about the path, and
// a rotation of a few degrees about a 600 m line moves the map's far points by metres. Each
// pose contributes its position and the tips of its unit axes (p + R e_x, p + R e_y,
// p + R e_z), so the orientations fix what the positions leave free.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/eval/associate.hpp>
#include <dlivo/eval/umeyama.hpp>

namespace dlivo::eval {

/// SE(3) (no scale) alignment taking est's poses onto ref's, over the matched pairs.
inline Similarity align_poses(const std::vector<StampedPose>& ref,
                              const std::vector<StampedPose>& est, const PosePairs& pairs,
                              double axis_length = 1.0) {
  DLIVO_ENSURE(pairs.size() > 0, "align_poses: no pose pairs");
  DLIVO_ENSURE(axis_length > 0.0, "align_poses: axis_length must be positive");
  const auto n = static_cast<Eigen::Index>(pairs.size());
  Eigen::Matrix3Xd x(3, 4 * n), y(3, 4 * n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Isometry3d a = est[pairs.est[static_cast<std::size_t>(k)]].isometry();
    const Eigen::Isometry3d b = ref[pairs.ref[static_cast<std::size_t>(k)]].isometry();
    x.col(4 * k) = a.translation();
    y.col(4 * k) = b.translation();
    for (int axis = 0; axis < 3; ++axis) {
      x.col(4 * k + 1 + axis) = a * (axis_length * Eigen::Vector3d::Unit(axis));
      y.col(4 * k + 1 + axis) = b * (axis_length * Eigen::Vector3d::Unit(axis));
    }
  }
  return umeyama(x, y, false);
}

}  // namespace dlivo::eval
