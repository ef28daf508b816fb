// Analytic trajectories: derivatives against central differences, rest at the start, origin.
#include <doctest/doctest.h>

#include <dlivo/sim/scenes.hpp>
#include <dlivo/sim/trajectory.hpp>

using namespace dlivo::sim;

namespace {
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

std::vector<TrajectorySettings> all_motions() {
  std::vector<TrajectorySettings> out;
  const std::pair<const char*, const char*> cases[] = {
      {"office", "walk"},  {"corridor", "walk"}, {"poster_wall", "walk"}, {"street", "walk"},
      {"street", "drive"}, {"office", "fixed"},  {"office", "walk-rest"}, {"office", "walk-spin"}};
  for (const auto& [scene, motion] : cases) {
    LayoutOptions o;
    o.scene = scene;
    o.motion = motion;
    o.seconds = 12;
    o.movers = false;
    out.push_back(make_layout(o).trajectory);
  }
  return out;
}
}  // namespace

TEST_CASE("velocity, acceleration and body rate match central differences") {
  // Step h = 1e-4 s: truncation h^2 * (third derivative ~ 1e2) ~ 1e-6, rounding 1e-16 / h.
  const double h = 1e-4;
  for (const TrajectorySettings& s : all_motions()) {
    const Trajectory traj(s);
    for (double t = 0.05; t < 12.0; t += 0.173) {
      const TrajectoryState x = traj.at(t), xp = traj.at(t + h), xm = traj.at(t - h);
      const Eigen::Vector3d v_num = (xp.p - xm.p) / (2 * h);
      const Eigen::Vector3d a_num = (xp.v - xm.v) / (2 * h);
      // omega (body) = log(R(t-h)^T R(t+h)) / 2h.
      const Eigen::Vector3d w_num = log_so3(xm.R.transpose() * xp.R) / (2 * h);
      CHECK((x.v - v_num).norm() < 1e-5);
      CHECK((x.a - a_num).norm() < 1e-4);
      CHECK((x.omega - w_num).norm() < 1e-5);
      CHECK((x.R.transpose() * x.R - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    }
  }
}

TEST_CASE("every motion starts at the origin with zero yaw and rests at least a second") {
  for (const TrajectorySettings& s : all_motions()) {
    const Trajectory traj(s);
    const TrajectoryState x0 = traj.at(0.0);
    CHECK(x0.p.norm() < 1e-12);
    const Eigen::Vector3d fwd = x0.R.col(0);
    CHECK(std::abs(std::atan2(fwd.y(), fwd.x())) < 1e-9);
    for (double t = 0.0; t < 1.0; t += 0.05) {
      const TrajectoryState x = traj.at(t);
      CHECK(x.v.norm() == 0.0);
      CHECK(x.a.norm() == 0.0);
      CHECK(x.omega.norm() == 0.0);
      CHECK((x.R - x0.R).norm() == 0.0);
    }
  }
}

TEST_CASE("the motions move at their documented speeds") {
  const auto motions = all_motions();
  auto mean_speed = [](const TrajectorySettings& s) {
    const Trajectory traj(s);
    double sum = 0;
    int n = 0;
    for (double t = 4.0; t < 12.0; t += 0.01, ++n) sum += traj.at(t).v.norm();
    return sum / n;
  };
  for (std::size_t i = 0; i < 4; ++i) {  // walks: 0.8 - 1.6 m/s
    CHECK(mean_speed(motions[i]) > 0.7);
    CHECK(mean_speed(motions[i]) < 1.6);
  }
  CHECK(mean_speed(motions[4]) > 5.0);  // drive
  CHECK(mean_speed(motions[4]) < 10.0);
  CHECK(mean_speed(motions[5]) == 0.0);  // fixed
}

TEST_CASE("walk-rest stops for good and walk-spin turns 90 degrees fast, both exactly") {
  const auto motions = all_motions();
  const Trajectory rest(motions[6]), spin(motions[7]), walk(motions[0]);
  // walk-rest: the stop ramps down 2 s after the speed-up (4.2 s) over 1 s; from 5.2 s the
  // body is exactly still, at the place it stopped.
  const TrajectoryState stopped = rest.at(5.2);
  for (double t = 5.2; t < 12.0; t += 0.37) {
    const TrajectoryState x = rest.at(t);
    CHECK(x.v.norm() == 0.0);
    CHECK(x.omega.norm() == 0.0);
    CHECK((x.p - stopped.p).norm() < 1e-12);  // the path integral sums three ramps
  }
  CHECK(stopped.p.norm() > 2.0);       // it did walk first
  CHECK(rest.at(4.0).v.norm() > 0.7);  // at walking speed before the stop
  // Identical to the walk up to the stop.
  CHECK((rest.at(4.1).p - walk.at(4.1).p).norm() < 1e-12);
  // walk-spin: 1.5 s after the speed-up (3.7 s) a yaw of pi/2 over 0.3 s; the peak rate of
  // the quintic smoothstep is 15/8 of the mean rate: 1.875 * (pi/2) / 0.3 = 9.82 rad/s.
  double peak = 0.0;
  for (double t = 3.6; t < 4.1; t += 0.001) peak = std::max(peak, spin.at(t).omega.norm());
  CHECK(peak > 9.6);
  CHECK(peak < 10.3);
  const Eigen::Matrix3d turn = walk.at(4.5).R.transpose() * spin.at(4.5).R;
  CHECK(Eigen::AngleAxisd(turn).angle() == doctest::Approx(3.14159265358979 / 2).epsilon(1e-9));
  CHECK((spin.at(4.5).p - walk.at(4.5).p).norm() < 1e-12);  // the path itself is unchanged
}
