// A short-term map of one second: 10 sweeps at 10 Hz, each holding the points `at(k)` returns
// for sweep k, stamped at the sweep's end and taken from `origin`. For tests of rules that read
// a hand-placed window (sparse readings, the ground rule).
#pragma once

#include <Eigen/Core>
#include <vector>

#include <dlivo/dynamic/short_term_map.hpp>

namespace dlivo_test {

template <typename At>
dlivo::dynamic::ShortTermMap sweep_window(At&& at,
                                          const Eigen::Vector3d& origin = Eigen::Vector3d::Zero()) {
  dlivo::dynamic::ShortTermMap map;
  for (int k = 0; k < 10; ++k) {
    const std::vector<Eigen::Vector3f> pts = at(k);
    const double end = 0.1 * (k + 1);
    const std::vector<double> times(pts.size(), end);
    map.insert_scan(pts.data(), times.data(), nullptr, pts.size(), origin, end);
  }
  return map;
}

}  // namespace dlivo_test
