// feed_by_stamp: the one merge order of IMU samples and images every driver uses.
#include <doctest/doctest.h>
#include <dlivo/pipeline/feed_order.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace {

/// Merge two stamp lists, each fed up to its own limit; returns the order as "i<stamp>" /
/// "c<stamp>" tokens.
std::vector<std::string> merged(const std::vector<dlivo::TimeNs>& imu,
                                const std::vector<dlivo::TimeNs>& images, dlivo::TimeNs imu_until,
                                dlivo::TimeNs image_until) {
  std::vector<std::string> order;
  std::size_t i = 0, c = 0;
  auto due = [](const std::vector<dlivo::TimeNs>& v, std::size_t k,
                dlivo::TimeNs until) -> std::optional<dlivo::TimeNs> {
    if (k >= v.size()) return std::nullopt;
    return dlivo::pipeline::due(v[k], until);
  };
  dlivo::pipeline::feed_by_stamp([&] { return due(imu, i, imu_until); },
                                 [&] { return due(images, c, image_until); },
                                 [&] { order.push_back("i" + std::to_string(imu[i++])); },
                                 [&] { order.push_back("c" + std::to_string(images[c++])); });
  return order;
}

}  // namespace

TEST_CASE("due gives the stamp up to and including the limit, nothing after it") {
  CHECK(dlivo::pipeline::due(10, 10) == std::optional<dlivo::TimeNs>(10));
  CHECK(dlivo::pipeline::due(9, 10) == std::optional<dlivo::TimeNs>(9));
  CHECK_FALSE(dlivo::pipeline::due(11, 10).has_value());
}

TEST_CASE("feed_by_stamp merges by stamp, an image before a sample of the same stamp") {
  const auto order = merged({10, 20, 30, 40}, {20, 35}, 100, 100);
  CHECK(order == std::vector<std::string>{"i10", "c20", "i20", "i30", "c35", "i40"});
}

TEST_CASE("feed_by_stamp stops each source at its limit and never lets one run ahead") {
  // Images are due up to 30, the IMU up to 40: the image at 35 waits, the samples go on.
  CHECK(merged({10, 20, 30, 40, 50}, {15, 35}, 40, 30) ==
        std::vector<std::string>{"i10", "c15", "i20", "i30", "i40"});
  // Images due after the IMU's limit follow the last sample within it.
  CHECK(merged({10, 20}, {5, 25}, 20, 100) == std::vector<std::string>{"c5", "i10", "i20", "c25"});
  CHECK(merged({}, {}, 100, 100).empty());
}
