// The delayed queue: undecided entries are re-evaluated at most max_retries times, then
// discarded; decisions release every member with its fate; capacity is bounded.
#include <doctest/doctest.h>
#include <dlivo/dynamic/delayed_queue.hpp>

#include <Eigen/Geometry>
#include <vector>

using namespace dlivo::dynamic;

namespace {
PendingEntry entry(std::uint64_t scan, float x) {
  PendingEntry e;
  e.scan_id = scan;
  e.q = Eigen::Vector3f(x, 0, 0);
  e.t = 0.1 * static_cast<double>(scan);
  return e;
}
std::vector<PendingMember> members(std::uint32_t first, int n) {
  std::vector<PendingMember> m;
  for (int i = 0; i < n; ++i)
    m.push_back({first + static_cast<std::uint32_t>(i), Eigen::Vector3f(1, 2, 3), 0.5});
  return m;
}
}  // namespace

TEST_CASE("an undecided entry is retried exactly max_retries times, then discarded") {
  DelayedQueue q;  // 6 retries
  std::vector<ReleasedPoint> released;
  const auto m = members(10, 3);
  q.push(entry(0, 1.0f), m.data(), m.size(), released);
  int calls = 0;
  for (int frame = 1; frame <= 10; ++frame) {
    released.clear();
    q.process(
        [&](const PendingEntry& e) {
          ++calls;
          CHECK(e.retries == frame - 1);
          return Decision::kRetry;
        },
        released);
    if (frame < 6) {
      CHECK(q.size() == 1);
      CHECK(released.empty());
    } else if (frame == 6) {
      CHECK(q.empty());
      REQUIRE(released.size() == 3);
      for (const ReleasedPoint& r : released) CHECK(r.fate == Fate::kDiscarded);
      CHECK(released[0].index == 10);
      CHECK(released[2].index == 12);
    }
  }
  CHECK(calls == 6);
}

TEST_CASE("decisions release every member with its fate and keep the others in order") {
  DelayedQueue q;
  std::vector<ReleasedPoint> released;
  for (int i = 0; i < 5; ++i) {
    const auto m = members(static_cast<std::uint32_t>(100 * i), i + 1);
    q.push(entry(static_cast<std::uint64_t>(i), static_cast<float>(i)), m.data(), m.size(),
           released);
  }
  CHECK(q.num_members() == 15);
  q.process(
      [](const PendingEntry& e) {
        if (e.scan_id == 1) return Decision::kStatic;
        if (e.scan_id == 3) return Decision::kDynamic;
        return Decision::kRetry;
      },
      released);
  REQUIRE(released.size() == 6);
  for (int i = 0; i < 2; ++i) CHECK(released[static_cast<std::size_t>(i)].fate == Fate::kStatic);
  for (int i = 2; i < 6; ++i) CHECK(released[static_cast<std::size_t>(i)].fate == Fate::kDynamic);
  CHECK(released[2].scan_id == 3);
  CHECK(released[5].index == 303);
  std::vector<std::uint64_t> left;
  q.for_each([&](const PendingEntry& e, const PendingMember* mem) {
    left.push_back(e.scan_id);
    CHECK(mem[0].index == 100 * e.scan_id);
  });
  CHECK(left == std::vector<std::uint64_t>{0, 2, 4});
  CHECK(q.num_members() == 9);
}

TEST_CASE("a full queue discards its oldest entries first") {
  DelayedQueueSettings s;
  s.max_entries = 3;
  s.max_members = 10;
  DelayedQueue q(s);
  std::vector<ReleasedPoint> released;
  for (int i = 0; i < 5; ++i) {
    const auto m = members(static_cast<std::uint32_t>(10 * i), 2);
    q.push(entry(static_cast<std::uint64_t>(i), 0), m.data(), m.size(), released);
  }
  CHECK(q.size() == 3);
  REQUIRE(released.size() == 4);  // entries 0 and 1
  CHECK(released[0].scan_id == 0);
  CHECK(released[3].scan_id == 1);
  // Members beyond the member capacity push out older entries too.
  const auto big = members(500, 7);
  q.push(entry(9, 0), big.data(), big.size(), released);
  CHECK(q.num_members() <= 10);
  CHECK(q.size() == 2);
  // An entry larger than the whole queue is discarded at once.
  released.clear();
  const auto huge = members(900, 11);
  CHECK_FALSE(q.push(entry(10, 0), huge.data(), huge.size(), released));
  CHECK(released.size() == 11);
}

TEST_CASE("a queue kept full by many arrivals stays within its capacities, oldest out first") {
  // Dense scans keep a queue full for many frames; every arrival must discard only what it
  // needs, and the live content must never exceed the capacities.
  DelayedQueueSettings s;
  s.max_entries = 100;
  s.max_members = 250;
  DelayedQueue q(s);
  std::vector<ReleasedPoint> released;
  std::uint64_t expected_next_discarded = 0;
  for (std::uint64_t i = 0; i < 5000; ++i) {
    const auto m = members(static_cast<std::uint32_t>(i), 1 + static_cast<int>(i % 4));
    released.clear();
    REQUIRE(q.push(entry(i, 0), m.data(), m.size(), released));
    CHECK(q.size() <= s.max_entries);
    CHECK(q.num_members() <= s.max_members);
    for (const ReleasedPoint& r : released) {
      CHECK(r.fate == Fate::kDiscarded);
      CHECK(r.scan_id >= expected_next_discarded);  // in arrival order
      expected_next_discarded = r.scan_id;
    }
  }
  // Just full: the newest entries are all still there.
  std::uint64_t newest = 0;
  q.for_each([&](const PendingEntry& e, const PendingMember*) { newest = e.scan_id; });
  CHECK(newest == 4999);
  CHECK(q.num_members() > s.max_members - 4);
}

TEST_CASE("correcting a scan moves its queued entries, flushing discards all") {
  DelayedQueue q;
  std::vector<ReleasedPoint> released;
  const auto m = members(0, 2);
  q.push(entry(1, 1.0f), m.data(), m.size(), released);
  q.push(entry(2, 2.0f), m.data(), m.size(), released);
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.translation() = Eigen::Vector3d(0, 0.5, 0);
  q.correct_scan(2, delta);
  std::vector<float> ys, member_ys;
  q.for_each([&](const PendingEntry& e, const PendingMember* mem) {
    ys.push_back(e.q.y());
    member_ys.push_back(mem[0].p.y());
  });
  CHECK(ys == std::vector<float>{0.0f, 0.5f});
  CHECK(member_ys == std::vector<float>{2.0f, 2.5f});
  q.flush(released);
  CHECK(q.empty());
  CHECK(released.size() == 4);
}
