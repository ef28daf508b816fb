// The detector end to end on small generated scenes: a static room stays static, a walking
// box is found, a stopped walker stays dynamic while the memory lasts and turns static after,
// invalid points never enter the maps, the w/o-TD and disabled modes behave as specified, and
// at the last retry a sparse spot at rest turns static while a sparse mover is discarded, and
// skipping the searches of queued points that must still come back short changes nothing.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detector.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "scene_fixture.hpp"

using dlivo::dynamic::DetectorSettings;
using dlivo::dynamic::DynamicDetector;
using dlivo::dynamic::Fate;
using dlivo::dynamic::Label;

namespace {
dlivo_test::Scene room() {
  dlivo_test::Scene s;
  s.obstacles.push_back({{2.0, 1.5, 0.0}, {3.0, 2.5, 1.0}});      // a desk
  s.obstacles.push_back({{-3.0, -4.0, 0.0}, {-2.0, -3.5, 2.0}});  // a cabinet
  return s;
}

/// Share of a scan's ground-truth movers labelled dynamic, and of static points labelled so.
struct Shares {
  double mover_dynamic = 0, static_dynamic = 0;
  std::size_t movers = 0;
};
Shares shares(const dlivo_test::Scan& scan, const std::vector<Label>& labels) {
  Shares s;
  std::size_t stat = 0, sd = 0, md = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (scan.gt[i]) {
      ++s.movers;
      md += labels[i] == Label::kDynamic;
    } else {
      ++stat;
      sd += labels[i] == Label::kDynamic;
    }
  }
  s.mover_dynamic = s.movers ? static_cast<double>(md) / s.movers : 0.0;
  s.static_dynamic = stat ? static_cast<double>(sd) / stat : 0.0;
  return s;
}
}  // namespace

TEST_CASE("a static room is static: pending only until three sweeps exist, then decided late") {
  const dlivo_test::Scene scene = room();
  DynamicDetector<> det;
  std::vector<Label> labels;
  std::size_t late_static = 0, late_other = 0;
  for (int k = 0; k < 25; ++k) {
    const auto scan = dlivo_test::render(scene, k);
    det.classify(scan.view(static_cast<std::uint64_t>(k)), labels);
    std::size_t pending = 0, dynamic = 0;
    for (Label l : labels) pending += l == Label::kPending, dynamic += l == Label::kDynamic;
    CHECK(dynamic == 0);
    if (k < 2) CHECK(pending > labels.size() / 2);  // one or two sweeps: too few bins
    if (k >= 3) CHECK(pending < labels.size() / 200);
    for (const auto& r : det.released()) (r.fate == Fate::kStatic ? late_static : late_other) += 1;
  }
  // The first sweeps' points were released static once the third sweep arrived.
  CHECK(late_static > 30000);
  CHECK(late_other < late_static / 100);
}

TEST_CASE("a pedestrian walking across the room is labelled dynamic") {
  dlivo_test::Scene scene = room();
  scene.movers.push_back(dlivo_test::walker({-3.0, 2.0}, {3.0, 0.5}, 1.2, 0.0));
  DynamicDetector<> det;
  std::vector<Label> labels;
  double recall = 0, fp = 0;
  int frames = 0;
  for (int k = 0; k < 40; ++k) {
    const auto scan = dlivo_test::render(scene, k);
    det.classify(scan.view(static_cast<std::uint64_t>(k)), labels);
    if (k < 10) continue;
    const Shares s = shares(scan, labels);
    REQUIRE(s.movers > 100);
    recall += s.mover_dynamic;
    fp += s.static_dynamic;
    ++frames;
  }
  MESSAGE("walker: recall " << recall / frames << ", static labelled dynamic " << fp / frames);
  CHECK(recall / frames > 0.9);
  CHECK(fp / frames < 0.005);
}

TEST_CASE("a pedestrian who stops stays dynamic within the memory window, static after it") {
  dlivo_test::Scene scene = room();
  // Walks 2 s, stops for 5 s at (0, 1.25), walks on.
  scene.movers.push_back(dlivo_test::walker({-2.4, 1.25}, {2.4, 1.25}, 1.2, 0.0, 5.0));
  const double stop_begins = 2.0;
  for (const bool memory : {true, false}) {
    CAPTURE(memory);
    DetectorSettings s;
    s.memory.enabled = memory;  // 3 s by default
    DynamicDetector<> det(s);
    std::vector<Label> labels;
    double during = 0, after = 0;
    int n_during = 0, n_after = 0;
    for (int k = 0; k < 72; ++k) {
      const auto scan = dlivo_test::render(scene, k, 2);
      det.classify(scan.view(static_cast<std::uint64_t>(k)), labels);
      const double t = scan.end_time - stop_begins;  // time since it stopped
      const Shares sh = shares(scan, labels);
      if (t > 1.2 && t < 2.6) during += sh.mover_dynamic, ++n_during;
      if (t > 3.8 && t < 4.8) after += sh.mover_dynamic, ++n_after;
    }
    during /= n_during;
    after /= n_after;
    MESSAGE("memory " << memory << ": dynamic share while stopped " << during << ", after "
                      << after);
    if (memory) {
      CHECK(during > 0.8);  // well past the time its S-T normals turned stable
      CHECK(after < 0.2);   // the memory faded 3 s after it last moved
    } else {
      CHECK(during < 0.3);  // what the paper describes: a stopped mover leaks
    }
  }
}

TEST_CASE("invalid points are labelled invalid and never enter the maps") {
  const dlivo_test::Scene scene = room();
  DynamicDetector<> det;
  std::vector<Label> labels;
  std::size_t valid_total = 0;
  for (int k = 0; k < 12; ++k) {
    auto scan = dlivo_test::render(scene, k, 4);
    scan.valid.assign(scan.points.size(), 1);
    for (std::size_t i = 0; i < scan.points.size(); i += 5) scan.valid[i] = 0;
    scan.points[1] = Eigen::Vector3f(NAN, 0, 0);
    scan.times[2] = NAN;
    det.classify(scan.view(static_cast<std::uint64_t>(k)), labels);
    std::size_t valid = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const bool ok = scan.valid[i] && i != 1 && i != 2;
      valid += ok;
      CHECK((labels[i] == Label::kInvalid) == !ok);
    }
    if (k >= 2) valid_total += valid;
  }
  // The map holds the last ten scans' valid points, nothing else.
  CHECK(det.short_term_map().num_points() == valid_total);
}

TEST_CASE("without TD nothing is pending; with detection off everything valid is static") {
  const dlivo_test::Scene scene = room();
  DetectorSettings no_td;
  no_td.time_delayed = false;
  DetectorSettings off;
  off.enabled = false;
  DynamicDetector<> a(no_td), b(off);
  std::vector<Label> la, lb;
  for (int k = 0; k < 5; ++k) {
    const auto scan = dlivo_test::render(scene, k, 4);
    a.classify(scan.view(static_cast<std::uint64_t>(k)), la);
    b.classify(scan.view(static_cast<std::uint64_t>(k)), lb);
    for (Label l : la) CHECK(l != Label::kPending);
    for (Label l : lb) CHECK(l == Label::kStatic);
    CHECK(a.released().empty());
  }
  CHECK(b.short_term_map().num_points() == 0);
}

TEST_CASE("a pose correction moves the current scan and its queued points") {
  const dlivo_test::Scene scene = room();
  DynamicDetector<> det;
  std::vector<Label> labels;
  const auto scan = dlivo_test::render(scene, 0, 4);
  det.classify(scan.view(0), labels);
  REQUIRE(det.queue().size() > 0);  // the first sweep is undecided
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.translation() = Eigen::Vector3d(0.0, 0.0, 0.25);
  det.correct_current(delta);
  double z_map = 0, z_queue = 0;
  std::size_t n_queue = 0;
  det.short_term_map().grid().for_each_point(
      [&](const dlivo::search::TimedPoint& p) { z_map += p.z; });
  det.queue().for_each(
      [&](const dlivo::dynamic::PendingEntry& e, const dlivo::dynamic::PendingMember*) {
        z_queue += e.q.z();
        ++n_queue;
      });
  double z_scan = 0;
  for (const auto& p : scan.points) z_scan += p.z();
  CHECK(z_map / det.short_term_map().num_points() ==
        doctest::Approx(z_scan / scan.points.size() + 0.25).epsilon(1e-4));
  CHECK(n_queue > 0);
  CHECK_THROWS_AS(DynamicDetector<>().correct_current(delta), dlivo::Error);
}

TEST_CASE("a sparse spot at rest is static at its last retry; a sparse mover is discarded") {
  // A fixed sensor, far and sparse returns: one per sweep on a spot at rest 20 m away, one per
  // sweep on a surface coming towards the sensor at 1 m/s. Neither ever has K = 20 neighbours.
  auto run = [](bool sparse_read, Fate& spot_fate, Fate& mover_fate, int& decided_at) {
    DetectorSettings s;
    s.read_sparse_at_last_retry = sparse_read;
    DynamicDetector<> det(s);
    std::vector<Label> labels;
    spot_fate = mover_fate = Fate::kDynamic;
    decided_at = -1;
    for (int k = 0; k < 10; ++k) {
      const float jitter = 0.004f * static_cast<float>((k * 7) % 5 - 2);
      const std::vector<Eigen::Vector3f> points{
          {20.0f + jitter, 0.0f, jitter}, {21.0f - 0.1f * static_cast<float>(k), 10.0f, 0.0f}};
      const std::vector<double> times(2, 0.1 * (k + 1));
      dlivo::dynamic::ScanView view;
      view.scan_id = static_cast<std::uint64_t>(k);
      view.points = points.data();
      view.times = times.data();
      view.size = points.size();
      view.end_time = times[0];
      det.classify(view, labels);
      if (k == 0) CHECK(labels == std::vector<Label>{Label::kPending, Label::kPending});
      for (const auto& r : det.released()) {
        if (r.scan_id != 0) continue;
        (r.index == 0 ? spot_fate : mover_fate) = r.fate;
        decided_at = k;
      }
    }
  };
  Fate spot = Fate::kDynamic, mover = Fate::kDynamic;
  int at = -1;
  run(true, spot, mover, at);
  CHECK(spot == Fate::kStatic);
  CHECK(mover == Fate::kDiscarded);
  CHECK(at == 6);               // the sixth re-evaluation, as without the reading
  run(false, spot, mover, at);  // the paper's rule
  CHECK(spot == Fate::kDiscarded);
  CHECK(mover == Fate::kDiscarded);
  CHECK(at == 6);
}

TEST_CASE("skipping the searches of queued points still short changes no decision") {
  // A walking sensor, sparse columns (far walls short of K for their whole wait), two walkers,
  // and a pose correction of up to 20 cm after every frame: the counts of the newest points
  // that decide a skip must see the corrected scans and never miss a neighbour the search
  // would find, and a reading taken before its point moved must not bound its retry.
  dlivo_test::Scene scene = room();
  scene.movers.push_back(dlivo_test::walker({-3.0, 2.0}, {3.0, 0.5}, 1.2, 0.0));
  scene.movers.push_back(dlivo_test::walker({3.0, -2.0}, {-2.5, -1.0}, 0.8, 0.3));
  // Without corrections (known poses) a point's first reading bounds its first retry too.
  for (const auto& [sparse_read, corrected] :
       {std::pair{true, true}, std::pair{false, true}, std::pair{true, false}}) {
    DetectorSettings with, without;
    with.read_sparse_at_last_retry = without.read_sparse_at_last_retry = sparse_read;
    without.skip_short_retries = false;
    DynamicDetector<> a(with), b(without);
    std::vector<Label> la, lb;
    std::size_t skipped = 0, released = 0, differ = 0;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 24; ++k) {
      scene.origin = Eigen::Vector3d(-1.0 + 0.08 * k, 0.02 * k, 1.2);
      const auto scan = dlivo_test::render(scene, k, 4);
      a.classify(scan.view(static_cast<std::uint64_t>(k)), la);
      b.classify(scan.view(static_cast<std::uint64_t>(k)), lb);
      CHECK(b.stats().short_skipped == 0);
      skipped += a.stats().short_skipped;
      for (std::size_t i = 0; i < la.size(); ++i) differ += la[i] != lb[i];
      REQUIRE(a.released().size() == b.released().size());
      for (std::size_t i = 0; i < a.released().size(); ++i) {
        const auto &ra = a.released()[i], &rb = b.released()[i];
        differ += ra.scan_id != rb.scan_id || ra.index != rb.index || ra.fate != rb.fate;
      }
      released += a.released().size();
      Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
      delta.linear() =
          Eigen::AngleAxisd(0.004 * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      delta.translation() = Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 0.05 * u(rng));
      if (!corrected) continue;
      a.correct_current(delta);
      b.correct_current(delta);
    }
    MESSAGE("sparse read " << sparse_read << ", corrected " << corrected << ": " << skipped
                           << " searches skipped, " << released << " late decisions");
    CHECK(differ == 0);
    CHECK(skipped > 200);
    CHECK(released > 1000);
  }
}
