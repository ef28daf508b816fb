// The mover memory: a confirmed place stays dynamic for `duration` after the last
// confirmation (a shorter, given one for a moving sensor's stable readings), never where
// structure was there before the mover.
#include <doctest/doctest.h>
#include <dlivo/dynamic/mover_memory.hpp>

using dlivo::dynamic::MoverMemory;
using dlivo::dynamic::MoverMemorySettings;

TEST_CASE("the memory holds a place for its duration after the last confirmation") {
  MoverMemorySettings s;  // 3 s, 0.2 m voxels
  MoverMemory m(s);
  auto free_space = [](const Eigen::Vector3f&, const Eigen::Vector3f&) { return false; };
  const Eigen::Vector3f p(1.05f, 2.05f, 0.55f);
  for (unsigned f = 0; f < 10; ++f) {
    m.begin_frame(f);
    m.remember(p, 0.1f * static_cast<float>(f), free_space);
  }
  CHECK(m.holds(p, 0.9f));
  CHECK(m.holds(p, 0.9f + 2.99f));
  CHECK_FALSE(m.holds(p, 0.9f + 3.01f));
  CHECK(m.holds(Eigen::Vector3f(1.15f, 2.15f, 0.45f), 1.0f));        // same voxel
  CHECK_FALSE(m.holds(Eigen::Vector3f(1.25f, 2.05f, 0.55f), 1.0f));  // next voxel
  CHECK(m.arrival(p) == doctest::Approx(0.0f));
  // The short trail a moving sensor's stable readings get; never longer than the memory.
  CHECK(m.holds_for(p, 0.9f + 0.99f, s.moving_sensor_duration));
  CHECK_FALSE(m.holds_for(p, 0.9f + 1.01f, s.moving_sensor_duration));
  CHECK_FALSE(m.holds_for(p, 0.9f + 3.01f, 10.0));
  s.enabled = false;
  m.configure(s);
  CHECK_FALSE(m.holds(p, 1.0f));
}

TEST_CASE("a place that held structure before the mover came is never relabelled") {
  MoverMemory m;
  const Eigen::Vector3f p(0.1f, 0.1f, 0.05f);
  m.begin_frame(0);
  m.remember(p, 1.0f, [](const Eigen::Vector3f&, const Eigen::Vector3f&) { return true; });
  CHECK_FALSE(m.holds(p, 1.1f));
  CHECK_FALSE(m.confirmed_since(p, 0.5f));
  CHECK(m.shared_with_structure(p));
}
