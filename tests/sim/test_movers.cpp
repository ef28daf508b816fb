// Movers: walking and driving speeds, the pedestrian who stops, swinging limbs staying inside
// the bounds used for culling, and movers existing only over their knots.
#include <doctest/doctest.h>

#include <cmath>
#include <dlivo/sim/scenes.hpp>

using namespace dlivo::sim;

namespace {
Layout layout_of(const char* scene, const char* motion, double seconds, bool crowd = false) {
  LayoutOptions o;
  o.scene = scene;
  o.motion = motion;
  o.seconds = seconds;
  o.seed = 21;
  o.crowd = crowd;
  return make_layout(o);
}
}  // namespace

TEST_CASE("pedestrians walk at 0.8-1.6 m/s, cars drive at 5-10 m/s, and one pedestrian stops") {
  for (const char* scene : {"office", "corridor", "poster_wall", "street"}) {
    CAPTURE(scene);
    const Layout layout = layout_of(scene, std::string(scene) == "street" ? "drive" : "walk", 20);
    bool someone_stops = false;
    for (const Mover& m : layout.world.movers) {
      double longest_stop = 0, stop = 0;
      for (std::size_t k = 0; k + 1 < m.knot_t.size(); ++k) {
        const double dt = m.knot_t[k + 1] - m.knot_t[k];
        const double v = (m.knot_xy[k + 1] - m.knot_xy[k]).norm() / dt;
        if (v == 0.0) {
          stop += dt;
          longest_stop = std::max(longest_stop, stop);
          continue;
        }
        stop = 0;
        if (m.kind == Mover::Kind::kPedestrian) {
          CHECK(v >= 0.8 - 1e-9);
          CHECK(v <= 1.6 + 1e-9);
        } else {
          CHECK(v >= 5.0 - 1e-9);
          CHECK(v <= 10.0 + 1e-9);
        }
      }
      // End pauses last under a second; the mid-route stop lasts one second.
      if (longest_stop >= 0.99 && longest_stop <= 1.01) someone_stops = true;
      CHECK(m.knot_t.front() <= 0.0);
      CHECK(m.knot_t.back() >= 20.0);
    }
    if (std::string(scene) != "street") CHECK(someone_stops);
  }
}

TEST_CASE("swinging limbs stay inside the mover's local bounds") {
  const Layout layout = layout_of("office", "walk", 5);
  const Mover& m = layout.world.movers.front();
  REQUIRE(m.kind == Mover::Kind::kPedestrian);
  const Aabb b = m.local_bounds();
  double swing_seen = 0;
  for (double phase = 0; phase < 6.3; phase += 0.05) {
    for (const MoverPart& part : m.parts) {
      const Eigen::Isometry3d T = m.part_pose(part, phase);
      const Aabb s = part.shape.bounds();
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d q =
            T * Eigen::Vector3d((c & 1) ? s.hi.x() : s.lo.x(), (c & 2) ? s.hi.y() : s.lo.y(),
                                (c & 4) ? s.hi.z() : s.lo.z());
        CHECK((q.array() >= b.lo.array() - 1e-12).all());
        CHECK((q.array() <= b.hi.array() + 1e-12).all());
      }
      if (part.swing != 0)
        swing_seen = std::max(swing_seen, (T.linear() - part.rest.linear()).norm());
    }
  }
  CHECK(swing_seen > 0.3);  // the legs do swing
}

TEST_CASE("a mover's gait phase follows the distance walked, and it stands still while stopped") {
  Mover m;
  m.knot_t = {0, 1, 2, 3};
  m.knot_xy = {{0, 0}, {1.2, 0}, {1.2, 0}, {1.2, 1.2}};
  m.stride = 1.2;
  m.finalize();
  double p0, p1, p2;
  const Eigen::Isometry3d a = m.pose(1.2, &p0), b = m.pose(1.8, &p1);
  CHECK((a.translation() - b.translation()).norm() == 0.0);
  CHECK(p0 == doctest::Approx(p1));
  CHECK(p0 == doctest::Approx(2 * 3.14159265358979323846));
  // Heading during the stop is the last moving one (+x); after it, +y.
  CHECK(a.linear().col(0).isApprox(Eigen::Vector3d::UnitX()));
  CHECK(m.pose(2.5, &p2).linear().col(0).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  CHECK(m.active(0.0));
  CHECK_FALSE(m.active(3.1));
  CHECK_FALSE(m.active(-0.1));
}

TEST_CASE("crowd pedestrians exist only around their crossing and pass close to the sensor") {
  const Layout plain = layout_of("office", "walk", 10);
  const Layout crowd = layout_of("office", "walk", 10, true);
  REQUIRE(crowd.world.movers.size() > plain.world.movers.size() + 10);
  const Trajectory traj(crowd.trajectory);
  MoverSnapshot snap;
  int close = 0;
  for (std::size_t i = plain.world.movers.size(); i < crowd.world.movers.size(); ++i) {
    const Mover& m = crowd.world.movers[i];
    CHECK(m.knot_t.back() - m.knot_t.front() < 20.0);
    double nearest = 1e9;
    for (double t = m.knot_t.front(); t <= m.knot_t.back(); t += 0.1)
      nearest =
          std::min(nearest, (m.pose(t).translation().head<2>() - traj.at(t).p.head<2>()).norm());
    if (nearest < 3.5) ++close;
  }
  CHECK(close > 10);
}

TEST_CASE("the dense crowd walks one way around the sensor and never through it") {
  const Layout plain = layout_of("office", "walk", 6);
  LayoutOptions o;
  o.scene = "office";
  o.motion = "walk";
  o.seconds = 6;
  o.seed = 21;
  o.dense_crowd = true;
  const Layout dense = make_layout(o);
  REQUIRE(dense.world.movers.size() > plain.world.movers.size() + 100);
  const Trajectory traj(dense.trajectory);
  const Mover& first = dense.world.movers[plain.world.movers.size()];
  const Eigen::Vector2d flow = (first.knot_xy.back() - first.knot_xy.front()).normalized();
  double nearest = 1e9;
  int within_ring = 0;
  for (std::size_t i = plain.world.movers.size(); i < dense.world.movers.size(); ++i) {
    const Mover& m = dense.world.movers[i];
    const Eigen::Vector2d dir = (m.knot_xy.back() - m.knot_xy.front()).normalized();
    CHECK(dir.dot(flow) > std::cos(0.61));  // headings within +-0.3 rad of one flow direction
    double closest = 1e9;
    for (double t = std::max(0.0, m.knot_t.front()); t <= std::min(6.0, m.knot_t.back()); t += 0.01)
      closest =
          std::min(closest, (m.pose(t).translation().head<2>() - traj.at(t).p.head<2>()).norm());
    nearest = std::min(nearest, closest);
    if (closest < 4.0 + 1e-9) ++within_ring;
  }
  MESSAGE("closest approach of the dense crowd to the sensor: " << nearest << " m");
  CHECK(nearest > 0.78);  // the 0.8 m clearance, checked at 20 Hz when drawn
  CHECK(within_ring == static_cast<int>(dense.world.movers.size() - plain.world.movers.size()));
}
