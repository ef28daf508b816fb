// The spatial consistency check: a mover-shaped cluster in free space is accepted and grown
// to the whole object; a cluster lying on static structure is rejected; isolated and
// room-sized clusters are dropped; and the whole check, with its pruned growth, equals a
// brute-force reference of what its file comment states.
#include <doctest/doctest.h>
#include <dlivo/dynamic/consistency.hpp>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

using dlivo::dynamic::ConsistencySettings;
using dlivo::dynamic::SpatialConsistencyCheck;

namespace {
/// A floor patch (z = 0) and a person-sized block of points standing on it at x in [1, 1.4].
struct Setup {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint32_t> person;  ///< indices of the block's points
  dlivo::search::PointGrid grid;
};
Setup make_setup() {
  Setup s;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) s.points.emplace_back(0.05f * i, 0.05f * j, 0.0f);
  for (int i = 0; i <= 8; ++i)
    for (int k = 1; k <= 34; ++k) {
      s.person.push_back(static_cast<std::uint32_t>(s.points.size()));
      s.points.emplace_back(1.0f + 0.05f * i, 0.3f, 0.05f * k);
    }
  s.grid.build(s.points.data(), s.points.size(), 0.2f);
  return s;
}
}  // namespace

TEST_CASE("a cluster in free space is accepted and grown to the whole mover, not the floor") {
  Setup s = make_setup();
  SpatialConsistencyCheck scc;
  ConsistencySettings set;
  // Three unstable seeds (legs, torso, head) at one edge of the block; the floor is structure.
  const std::vector<std::uint32_t> seeds{s.person[5], s.person[17], s.person[30]};
  auto floor_is_structure = [](const Eigen::Vector3f& p) { return p.z() < 0.01f; };
  const auto& st = scc.run(s.points.data(), s.points.size(), s.grid, seeds.data(), seeds.size(),
                           floor_is_structure, set);
  CHECK(st.accepted >= 1);
  CHECK(st.rejected_static == 0);
  std::vector<std::uint8_t> dyn(s.points.size(), 0);
  for (std::uint32_t i : scc.dynamic_points()) dyn[i] = 1;
  std::size_t person_dynamic = 0, floor_dynamic = 0;
  for (std::uint32_t i : s.person) person_dynamic += dyn[i];
  for (std::size_t i = 0; i < s.points.size(); ++i)
    if (s.points[i].z() == 0.0f) floor_dynamic += dyn[i];
  CHECK(person_dynamic == s.person.size());  // growth covered the whole block
  CHECK(floor_dynamic == 0);
  CHECK(st.grown > 0);
}

TEST_CASE("a cluster lying on static structure is rejected as a false positive") {
  Setup s = make_setup();
  SpatialConsistencyCheck scc;
  ConsistencySettings set;
  set.max_cluster_extent = 2.0;  // [m]; the floor patch spans 2.8 m
  // Seeds on the floor itself, where everything is structure.
  const std::vector<std::uint32_t> seeds{0, 40, 800};
  auto floor_is_structure = [](const Eigen::Vector3f& p) { return p.z() < 0.01f; };
  const auto& st = scc.run(s.points.data(), s.points.size(), s.grid, seeds.data(), seeds.size(),
                           floor_is_structure, set);
  CHECK(st.clusters >= 1);
  CHECK(st.accepted == 0);
  CHECK(st.rejected_static >= 1);
  CHECK(scc.dynamic_points().empty());
  // A burst of unstable readings over the whole floor with no structure known (a first frame
  // without temporal support) makes one cluster larger than any mover.
  std::vector<std::uint32_t> burst;
  for (std::uint32_t i = 0; i < 41 * 41; i += 3) burst.push_back(i);
  const auto& st2 = scc.run(
      s.points.data(), s.points.size(), s.grid, burst.data(), burst.size(),
      [](const Eigen::Vector3f&) { return false; }, set);
  CHECK(st2.accepted == 0);
  CHECK(st2.rejected_large >= 1);
}

TEST_CASE("an isolated unstable point is dropped") {
  std::vector<Eigen::Vector3f> pts{{0, 0, 0}, {0.05f, 0, 0}, {5, 5, 5}};
  dlivo::search::PointGrid grid;
  grid.build(pts.data(), pts.size(), 0.2f);
  SpatialConsistencyCheck scc;
  const std::vector<std::uint32_t> seeds{0};
  const auto& st = scc.run(
      pts.data(), pts.size(), grid, seeds.data(), seeds.size(),
      [](const Eigen::Vector3f&) { return false; }, ConsistencySettings{});
  CHECK(st.accepted == 0);
  CHECK(scc.dynamic_points().empty());
}

namespace {
/// Person-sized blocks standing on a floor, far enough apart that each block's candidates
/// form one cluster and no growth can reach another block: the result is then a set that does
/// not depend on the order of the search, which the reference below computes by brute force.
struct BlockScene {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> eligible;
  std::vector<std::uint32_t> seeds;
};
BlockScene make_block_scene(std::mt19937& rng) {
  BlockScene s;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 30; ++j) s.points.emplace_back(0.1f * i, 0.1f * j, 0.0f);
  for (int b = 0; b < 4; ++b) {
    // Blocks at x = 1, 3.5, 6, 8.5 (the last stands where everything is structure); the
    // second is a few points in the air (one DBSCAN cluster) that must be dropped as isolated.
    const bool small = b == 1;
    const float x0 = 1.0f + 2.5f * static_cast<float>(b) + 0.3f * u(rng), y0 = 1.0f + u(rng);
    const float z0 = small ? 1.0f : 0.0f;
    const int nx = small ? 1 : 4 + static_cast<int>(5 * u(rng));
    const int nz = small ? 7 : 20 + static_cast<int>(15 * u(rng));
    const std::size_t first = s.points.size();
    for (int i = 0; i < nx; ++i)
      for (int k = 1; k <= nz; ++k)
        s.points.emplace_back(x0 + 0.05f * static_cast<float>(i), y0,
                              z0 + 0.05f * static_cast<float>(k) + 0.01f * u(rng));
    // Three seeds near one random member: the candidates are one ball, the rest is growth.
    const auto members = static_cast<float>(s.points.size() - first - 1);
    const std::size_t anchor = first + static_cast<std::size_t>(u(rng) * members);
    int taken = 0;
    for (std::size_t i = first; i < s.points.size() && taken < 3; ++i)
      if ((s.points[i] - s.points[anchor]).norm() < 0.12f) {
        s.seeds.push_back(static_cast<std::uint32_t>(i));
        ++taken;
      }
  }
  s.eligible.resize(s.points.size());
  for (auto& e : s.eligible) e = u(rng) < 0.9f ? 1 : 0;
  for (const std::uint32_t i : s.seeds) s.eligible[i] = 1;
  return s;
}

/// The consistency check as its file comment states it, with brute-force radius searches and
/// no pruning (DBSCAN is the tested PointDbscan; cluster ids do not matter here).
template <typename OnStructure>
std::vector<std::uint32_t> reference_consistency(const BlockScene& s, OnStructure&& on_structure,
                                                 const ConsistencySettings& set,
                                                 std::size_t& accepted) {
  const std::size_t n = s.points.size();
  auto within = [&](std::size_t i, std::size_t j, double r) {
    return (s.points[i] - s.points[j]).squaredNorm() <= static_cast<float>(r * r);
  };
  std::vector<std::uint32_t> candidates;
  for (std::size_t i = 0; i < n; ++i) {
    if (!s.eligible[i]) continue;
    for (const std::uint32_t seed : s.seeds)
      if (within(i, seed, set.upsample_radius)) {
        candidates.push_back(static_cast<std::uint32_t>(i));
        break;
      }
  }
  std::vector<Eigen::Vector3f> positions;
  for (const std::uint32_t i : candidates) positions.push_back(s.points[i]);
  std::vector<std::int32_t> labels;
  dlivo::dynamic::PointDbscan dbscan;
  const auto clusters =
      static_cast<std::size_t>(dbscan.run(positions.data(), positions.size(), set.dbscan, labels));
  std::vector<std::vector<std::size_t>> members(clusters);
  for (std::size_t c = 0; c < candidates.size(); ++c)
    if (labels[c] >= 0) members[static_cast<std::size_t>(labels[c])].push_back(c);
  std::vector<std::uint8_t> visited(n, 0);
  std::vector<std::uint32_t> dynamic;
  std::vector<Eigen::Vector3f> lo, hi;  // per dynamic point: its cluster's widened box
  accepted = 0;
  for (const auto& m : members) {
    Eigen::Vector3f box_lo = Eigen::Vector3f::Constant(1e30f), box_hi = -box_lo;
    std::size_t on_static = 0;
    for (const std::size_t c : m) {
      box_lo = box_lo.cwiseMin(positions[c]);
      box_hi = box_hi.cwiseMax(positions[c]);
      on_static += on_structure(positions[c]);
    }
    if (m.size() < static_cast<std::size_t>(set.min_cluster_points) ||
        static_cast<double>(on_static) > set.max_static_overlap * static_cast<double>(m.size()) ||
        (box_hi - box_lo).norm() > set.max_cluster_extent)
      continue;
    ++accepted;
    const Eigen::Vector3f margin = Eigen::Vector3f::Constant(static_cast<float>(set.grow_margin));
    for (const std::size_t c : m) {
      visited[candidates[c]] = 1;
      if (on_structure(positions[c])) continue;
      dynamic.push_back(candidates[c]);
      lo.push_back(box_lo - margin);
      hi.push_back(box_hi + margin);
    }
  }
  for (std::size_t f = 0; f < dynamic.size(); ++f)
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3f& p = s.points[j];
      if (visited[j] || !s.eligible[j] || !within(dynamic[f], j, set.grow_radius)) continue;
      if ((p.array() < lo[f].array()).any() || (p.array() > hi[f].array()).any()) continue;
      visited[j] = 1;
      if (on_structure(p)) continue;
      dynamic.push_back(static_cast<std::uint32_t>(j));
      lo.push_back(lo[f]);
      hi.push_back(hi[f]);
    }
  std::sort(dynamic.begin(), dynamic.end());
  return dynamic;
}
}  // namespace

TEST_CASE("the consistency check equals its brute-force reference (growth pruning is exact)") {
  std::mt19937 rng(7);
  auto on_structure = [](const Eigen::Vector3f& p) { return p.z() < 0.005f || p.x() > 8.0f; };
  ConsistencySettings set;
  SpatialConsistencyCheck scc;
  std::size_t grown = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const BlockScene s = make_block_scene(rng);
    dlivo::search::PointGrid grid;
    grid.build(s.points.data(), s.points.size(), 0.2f);  // the detector's query cells
    const auto& st = scc.run(s.points.data(), s.points.size(), grid, s.seeds.data(), s.seeds.size(),
                             on_structure, set, s.eligible.data());
    std::vector<std::uint32_t> got = scc.dynamic_points();
    std::sort(got.begin(), got.end());
    std::size_t accepted = 0;
    const std::vector<std::uint32_t> want = reference_consistency(s, on_structure, set, accepted);
    CAPTURE(trial);
    CHECK(st.accepted == accepted);
    CHECK(got == want);
    // The check rejects the block on structure and drops the small one.
    CHECK(st.rejected_static >= 1);
    CHECK(st.isolated >= 1);
    grown += st.grown;
  }
  CHECK(grown > 100);  // the growth, and so its pruning, did real work
}
