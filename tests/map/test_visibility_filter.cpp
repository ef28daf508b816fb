// VisibilityFilter: a point that later scans see through is dropped, structure they see is
// kept (early), points without evidence are kept at the end of their wait, a beam grazing
// past a surface point does not count, and the buffer stays bounded.
#include <doctest/doctest.h>
#include <dlivo/map/visibility_filter.hpp>

#include <vector>

namespace {

using Filter = dlivo::map::VisibilityFilter<int>;

/// Returns of a flat wall at x = wall_x, facing a sensor at the origin.
std::vector<Eigen::Vector3f> wall(float wall_x) {
  std::vector<Eigen::Vector3f> out;
  for (int j = -60; j <= 60; ++j)
    for (int k = -30; k <= 30; ++k) out.push_back({wall_x, 0.02f * j, 0.02f * k});
  return out;
}

struct Run {
  std::vector<int> kept, dropped;
  std::vector<dlivo::map::VisibilityFrameStats> frames;
};

/// Holds `points` (item i for points[i]) in frame 0, then runs `frames` frames of `scan`.
Run run(Filter& f, const std::vector<Eigen::Vector3f>& points,
        const std::vector<Eigen::Vector3f>& scan, int frames) {
  Run r;
  for (std::size_t i = 0; i < points.size(); ++i) f.hold(static_cast<int>(i), points[i]);
  for (int k = 0; k < frames; ++k)
    r.frames.push_back(
        f.end_frame(Eigen::Vector3f::Zero(), scan.data(), scan.size(), r.kept, r.dropped));
  return r;
}

}  // namespace

TEST_CASE("a point in front of a wall that later scans see through is dropped") {
  Filter f;
  const int hold = f.settings().hold_frames;
  // Item 0: a mover's point 2 m in front of the wall; item 1: a wall point.
  const Run r = run(f, {{3.0f, 0.1f, 0.0f}, {5.0f, -0.2f, 0.1f}}, wall(5.0f), hold + 1);
  REQUIRE(r.dropped.size() == 1);
  CHECK(r.dropped[0] == 0);
  REQUIRE(r.kept.size() == 1);
  CHECK(r.kept[0] == 1);
  // The wall point is seen by every scan: it leaves early, the mover's only at the end.
  CHECK(r.frames[static_cast<std::size_t>(f.settings().early_accept)].released == 1);
  CHECK(r.frames.back().dropped == 1);
  CHECK(f.held() == 0);
}

TEST_CASE("the point's own frame does not vote, and one seen-through scan is not enough") {
  Filter f;
  std::vector<int> kept, dropped;
  const std::vector<Eigen::Vector3f> w = wall(5.0f);
  f.hold(7, {3.0f, 0.0f, 0.0f});
  f.end_frame(Eigen::Vector3f::Zero(), w.data(), w.size(), kept, dropped);  // its own scan
  f.end_frame(Eigen::Vector3f::Zero(), w.data(), w.size(), kept, dropped);  // one vote
  const std::vector<Eigen::Vector3f> nothing;
  for (int k = 0; k < f.settings().hold_frames; ++k)
    f.end_frame(Eigen::Vector3f::Zero(), nothing.data(), 0, kept, dropped);
  CHECK(dropped.empty());
  REQUIRE(kept.size() == 1);
  CHECK(kept[0] == 7);
}

TEST_CASE("points without evidence are kept: out of view, occluded, or too far") {
  dlivo::map::VisibilityFilterSettings s;
  s.max_range = 10.0;
  Filter f(s);
  const std::vector<Eigen::Vector3f> points{
      {-3.0f, 0.0f, 0.0f},  // behind the sensor: no return in its direction
      {4.5f, 0.0f, 0.3f},   // behind an object at 2 m: occluded
      {0.0f, 12.0f, 0.0f},  // beyond max_range, in front of a far wall
  };
  std::vector<Eigen::Vector3f> scan = wall(5.0f);
  for (int k = -5; k <= 5; ++k) scan.push_back({2.0f, 0.0f, 0.12f + 0.01f * k});
  for (int j = -30; j <= 30; ++j)
    for (int k = -10; k <= 10; ++k) scan.push_back({0.02f * j, 20.0f, 0.02f * k});
  const Run r = run(f, points, scan, s.hold_frames + 1);
  CHECK(r.dropped.empty());
  CHECK(r.kept.size() == 3);
}

TEST_CASE("a beam that passes a floor point at a grazing angle does not see through it") {
  Filter f;
  // Sensor 1.5 m above a floor; the point lies on the floor 10 m away, and the scan's return
  // in its cell hits the floor 0.8 m farther: that beam passes ~11 cm above the point.
  const Eigen::Vector3f origin(0.0f, 0.0f, 1.5f);
  const Eigen::Vector3f on_floor(10.0f, 0.0f, 0.0f);
  const std::vector<Eigen::Vector3f> scan{{10.8f, 0.0f, 0.0f}};
  std::vector<int> kept, dropped;
  f.hold(1, on_floor);
  for (int k = 0; k <= f.settings().hold_frames; ++k)
    f.end_frame(origin, scan.data(), scan.size(), kept, dropped);
  CHECK(dropped.empty());
  CHECK(kept.size() == 1);
  // The same return straight behind a point in the air does see through it.
  Filter g;
  kept.clear();
  g.hold(2, origin + 0.5f * (scan[0] - origin));
  for (int k = 0; k <= g.settings().hold_frames; ++k)
    g.end_frame(origin, scan.data(), scan.size(), kept, dropped);
  REQUIRE(dropped.size() == 1);
  CHECK(dropped[0] == 2);
}

TEST_CASE("flush decides every waiting point; the buffer stays bounded") {
  Filter f;
  const int hold = f.settings().hold_frames;
  const std::vector<Eigen::Vector3f> w = wall(5.0f);
  std::vector<int> kept, dropped;
  std::size_t most_held = 0;
  for (int frame = 0; frame < 5 * hold; ++frame) {
    for (int i = 0; i < 100; ++i) f.hold(frame * 100 + i, {-1.0f, 0.01f * i, 0.0f});
    kept.clear();
    dropped.clear();
    const auto stats = f.end_frame(Eigen::Vector3f::Zero(), w.data(), w.size(), kept, dropped);
    most_held = std::max(most_held, stats.held);
    if (frame > hold) CHECK(kept.size() == 100);  // no evidence: each frame's points leave
  }
  CHECK(most_held == static_cast<std::size_t>(100 * hold));
  kept.clear();
  const auto last = f.flush(kept, dropped);
  CHECK(last.released == static_cast<std::size_t>(100 * hold));
  CHECK(kept.size() == static_cast<std::size_t>(100 * hold));
  CHECK(f.held() == 0);
}

TEST_CASE("points released early leave the buffer before their wait would end") {
  Filter f;
  const int hold = f.settings().hold_frames;
  const int early = f.settings().early_accept;
  const std::vector<Eigen::Vector3f> w = wall(5.0f);
  std::vector<int> kept, dropped;
  std::size_t most_buffered = 0, most_held = 0;
  for (int frame = 0; frame < 5 * hold; ++frame) {
    // Points on the wall itself: every later scan sees them, none sees through.
    for (int i = 0; i < 100; ++i) f.hold(frame * 100 + i, w[static_cast<std::size_t>(i)]);
    f.end_frame(Eigen::Vector3f::Zero(), w.data(), w.size(), kept, dropped);
    most_buffered = std::max(most_buffered, f.buffered());
    most_held = std::max(most_held, f.held());
  }
  CHECK(dropped.empty());
  // After a frame, the points of the last `early` frames wait for their remaining votes.
  CHECK(most_held == static_cast<std::size_t>(100 * early));
  // Decided entries are compacted away once they fill half the buffer.
  CHECK(most_buffered <= 2 * most_held + 100);
  CHECK(most_buffered < static_cast<std::size_t>(100 * hold));
  f.flush(kept, dropped);
  CHECK(kept.size() == static_cast<std::size_t>(100 * 5 * hold));
  CHECK(f.held() == 0);
  CHECK(f.buffered() == 0);
}

TEST_CASE("visibility filter settings are checked") {
  dlivo::map::VisibilityFilterSettings s;
  s.hold_frames = 0;
  CHECK_THROWS(Filter{s});
  s = {};
  s.margin_absolute = -1.0;
  CHECK_THROWS(Filter{s});
}

TEST_CASE("with keep_unseen off only confirmed points are kept; seen through ends the wait") {
  dlivo::map::VisibilityFilterSettings s;
  s.keep_unseen = false;
  s.early_accept = 3;
  Filter f(s);
  // Item 0: a wall point (seen by every scan), item 1: a point 2 m in front of the wall (seen
  // through by every scan), item 2: behind the sensor (no evidence at all).
  const Run r = run(f, {{5.0f, -0.2f, 0.1f}, {3.0f, 0.1f, 0.0f}, {-3.0f, 0.0f, 0.0f}}, wall(5.0f),
                    s.hold_frames + 1);
  REQUIRE(r.kept.size() == 1);
  CHECK(r.kept[0] == 0);
  REQUIRE(r.dropped.size() == 2);
  // Seen through by the first scan after its own: decided then, not after the wait.
  CHECK(r.dropped[0] == 1);
  CHECK(r.frames[1].dropped == 1);
  CHECK(r.frames[3].released == 1);  // the wall point: its third sighting
  // The point without evidence is not kept when its wait ends.
  CHECK(r.dropped[1] == 2);
  CHECK(r.frames.back().dropped == 1);
  CHECK(f.held() == 0);
}
