// align_poses: whole-pose alignment recovers a rotation about a straight path that positions
// alone leave free, and aligns a fixed sensor by its orientation.
#include <doctest/doctest.h>
#include <dlivo/eval/pose_alignment.hpp>

#include <cmath>
#include <random>
#include <vector>

using dlivo::StampedPose;

namespace {
double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}
dlivo::eval::PosePairs identity_pairs(std::size_t n) {
  dlivo::eval::PosePairs p;
  for (std::size_t i = 0; i < n; ++i) p.ref.push_back(i), p.est.push_back(i);
  return p;
}
}  // namespace

TEST_CASE("a straight drive: poses fix the rotation about the path") {
  // 600 m along x at constant height, 3 cm of lateral and vertical noise in the estimate, which
  // lives in a frame rotated 10 degrees about the path.
  const Eigen::Matrix3d R_true =
      Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d t_true(2.0, -1.0, 0.5);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.03);
  std::vector<StampedPose> ref, est;
  for (int i = 0; i < 300; ++i) {
    StampedPose r;
    r.stamp_ns = i;
    r.p = Eigen::Vector3d(2.0 * i, 0.5 * std::sin(0.05 * i), 1.5);  // a lane change or two
    r.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * std::sin(0.1 * i), Eigen::Vector3d::UnitZ()));
    ref.push_back(r);
    StampedPose e = r;  // est = T^-1 * ref, with position noise
    e.p = R_true.transpose() * (r.p - t_true) + Eigen::Vector3d(0, noise(rng), noise(rng));
    e.q = Eigen::Quaterniond(R_true.transpose() * r.q.toRotationMatrix());
    est.push_back(e);
  }
  const auto a = dlivo::eval::align_poses(ref, est, identity_pairs(ref.size()));
  CHECK(angle_between(a.R, R_true) * 180.0 / M_PI < 0.2);
  CHECK(a.scale == 1.0);
  // Positions alone: the noise decides the rotation about the path.
  Eigen::Matrix3Xd x(3, 300), y(3, 300);
  for (int i = 0; i < 300; ++i)
    x.col(i) = est[static_cast<std::size_t>(i)].p, y.col(i) = ref[static_cast<std::size_t>(i)].p;
  const auto b = dlivo::eval::umeyama(x, y, false);
  MESSAGE("rotation error: poses " << angle_between(a.R, R_true) * 180.0 / M_PI
                                   << " deg, positions only "
                                   << angle_between(b.R, R_true) * 180.0 / M_PI << " deg");
  CHECK(angle_between(b.R, R_true) > angle_between(a.R, R_true));
}

TEST_CASE("a fixed sensor is aligned by its orientation") {
  StampedPose r, e;
  r.p = Eigen::Vector3d(1, 2, 3);
  r.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  std::vector<StampedPose> ref(5, r), est(5, e);  // est: identity, ref: the true pose
  const auto a = dlivo::eval::align_poses(ref, est, identity_pairs(5));
  CHECK(angle_between(a.R, r.q.toRotationMatrix()) < 1e-9);
  CHECK((a.t - r.p).norm() < 1e-9);
}
