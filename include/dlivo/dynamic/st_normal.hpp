// The spatio-temporal (S-T) normal of a neighbourhood and its reading: stable, unstable, or
// not trustworthy (degenerate or seen edge-on).
//
// Each neighbour is the 4D point [p - p_q; s (t - t_q)]. A surface moving with velocity v
// sweeps a 3D hyperplane in this space whose unit normal n = [n_s; n_t] satisfies
// n_s . v + s n_t = 0 (the paper's relation with the time axis scaled by s). With a unit
// spatial normal moving at speed v along itself, |n_t| = (v / s) / sqrt(1 + (v / s)^2):
// with s = 1 m/s a static surface reads 0, a pedestrian surface at 1.2 m/s reads 0.77, and the
// threshold 0.3 separates normal speeds below and above 0.31 m/s. Motion along the surface
// leaves the hyperplane in place and cannot be seen (the aperture problem); the detector's
// spatial consistency check recovers such points from their moving neighbours.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include <dlivo/dynamic/detail/sym_eigen4.hpp>
#include <dlivo/search/knn.hpp>

namespace dlivo::dynamic {

struct StNormalSettings {
  /// s [m/s]: one second of time counts as s metres in the 4D covariance. It sets the speed
  /// scale of n_t: a surface moving at s along its normal reads |n_t| = 1 / sqrt(2).
  double time_scale = 1.0;
  /// |n_t| above which a point is unstable [unitless, 0..1]; the normal speed it stands for is
  /// s * tau / sqrt(1 - tau^2) (0.31 m/s for 0.3 with s = 1 m/s).
  double unstable_threshold = 0.3;
  /// Eigenvalues up to this multiple of the read one span an ambiguous normal [ratio]: if
  /// some direction in that span has |n_t| above the threshold, the reading is not trusted.
  double degeneracy_ratio = 2.0;
  /// Spread the sensor's range noise alone gives a surface [m]: eigenvalues below its square
  /// cannot be told apart, so the near-null span reaches degeneracy_ratio x max(lambda, noise^2).
  /// It matters where each sweep samples a surface elsewhere (a moving sensor, a
  /// non-repetitive pattern): a few scan lines over a wall, each sweep's a little further
  /// along, fit a moving hyperplane a hair better than the wall. Where the sampling repeats (a
  /// fixed sensor with a repeating pattern) the scan-sheet rule covers it instead, and the
  /// floor stays at zero so thin movers keep a definite normal.
  double noise_sigma = 0.02;
  /// The LiDAR's pattern repeats from sweep to sweep (spinning sensors; false for Livox).
  bool repeating_pattern = true;
  /// Scan-sheet rule (fixed sensor only): if the smallest eigenvalue is below this share of
  /// the next and its normal is within asin(sheet_cos) of perpendicular to the line of sight,
  /// the neighbours lie on one scan ring's cone, not on the surface; read the next normal.
  double sheet_ratio = 0.1;
  double sheet_cos = 0.26;  ///< [unitless]; 0.26 = 15 degrees off perpendicular
  /// Grazing guard: an unstable normal within asin(grazing_cos) of perpendicular to the line
  /// of sight belongs to a surface seen edge-on, where range noise and the sliding footprint of
  /// the beams mimic motion; it is not trusted [unitless]; 0.1 = 5.7 degrees.
  double grazing_cos = 0.1;
};

/// How an S-T normal reads.
enum class StReading : std::uint8_t {
  kStable,     ///< |n_t| at or below the threshold for every direction of the null space
  kUnstable,   ///< a well-defined normal with |n_t| above the threshold
  kAmbiguous,  ///< thin or degenerate neighbourhood: the normal direction is not determined
  kGrazing,    ///< unstable, but the surface is seen edge-on
};

template <typename Scalar>
struct StNormal {
  detail::SymEigen4<Scalar> eig;  ///< eigenpairs of the 4D covariance, ascending [m^2]
  int selected = 0;               ///< the eigenvector read (1 after the scan-sheet rule)
  StReading reading = StReading::kAmbiguous;

  Eigen::Matrix<Scalar, 4, 1> normal() const { return eig.vectors.col(selected); }
  /// |n_t| of the normal read [unitless].
  Scalar nt() const { return std::abs(eig.vectors(3, selected)); }
};

/// Mean-centred 4D covariance (divided by n) of the neighbours, in coordinates relative to the
/// query so large world coordinates lose no precision.
template <typename Scalar>
Eigen::Matrix<Scalar, 4, 4> st_covariance(const search::TimedNeighbor* nb, int n,
                                          const Eigen::Vector3f& q, float t_query,
                                          Scalar time_scale) {
  static_assert(std::is_floating_point_v<Scalar>, "st_covariance: Scalar must be float or double.");
  using V4 = Eigen::Matrix<Scalar, 4, 1>;
  V4 mean = V4::Zero();
  for (int i = 0; i < n; ++i) {
    mean += V4(Scalar(nb[i].x - q.x()), Scalar(nb[i].y - q.y()), Scalar(nb[i].z - q.z()),
               time_scale * Scalar(nb[i].t - t_query));
  }
  mean /= Scalar(n);
  // The lower triangle, summed in fixed-size loops: Eigen's rankUpdate goes through its
  // dynamic-size kernel, a call and four variable-length columns per neighbour.
  Eigen::Matrix<Scalar, 4, 4> c = Eigen::Matrix<Scalar, 4, 4>::Zero();
  for (int i = 0; i < n; ++i) {
    const V4 d = V4(Scalar(nb[i].x - q.x()), Scalar(nb[i].y - q.y()), Scalar(nb[i].z - q.z()),
                    time_scale * Scalar(nb[i].t - t_query)) -
                 mean;
    for (int col = 0; col < 4; ++col)
      for (int row = col; row < 4; ++row) c(row, col) += d(col) * d(row);
  }
  c = c.template selfadjointView<Eigen::Lower>();
  return c / Scalar(n);
}

/// Decompose a 4D covariance and read its normal. `line_of_sight` points from the sensor to
/// the query (any length); `sensor_static` enables the scan-sheet rule and, with a repeating
/// pattern, takes the noise floor away.
template <typename Scalar>
StNormal<Scalar> read_st_normal(const Eigen::Matrix<Scalar, 4, 4>& cov,
                                const Eigen::Matrix<Scalar, 3, 1>& line_of_sight,
                                bool sensor_static, const StNormalSettings& s) {
  StNormal<Scalar> out;
  out.eig = detail::sym_eigen4(cov);
  const auto& val = out.eig.values;
  const auto& vec = out.eig.vectors;
  const Scalar los_norm = line_of_sight.norm();
  const bool resampled = !(sensor_static && s.repeating_pattern);
  const Scalar floor =
      resampled ? std::max(Scalar(s.noise_sigma * s.noise_sigma), Scalar(1e-12)) : Scalar(1e-12);
  const Scalar tau = Scalar(s.unstable_threshold);
  // |cos| between the spatial part of eigenvector j and the line of sight.
  auto los_cos = [&](int j) {
    const Scalar ns = vec.col(j).template head<3>().norm();
    if (ns <= Scalar(0) || los_norm <= Scalar(0)) return Scalar(1);
    return std::abs(vec.col(j).template head<3>().dot(line_of_sight)) / (ns * los_norm);
  };
  if (sensor_static && std::abs(vec(3, 0)) <= tau &&
      std::max(val[0], Scalar(0)) < Scalar(s.sheet_ratio) * val[1] &&
      los_cos(0) < Scalar(s.sheet_cos)) {
    out.selected = 1;
  }
  const int sel = out.selected;
  // The near-null space: eigenvalues within the degeneracy ratio of the selected one.
  const Scalar limit = Scalar(s.degeneracy_ratio) * std::max(val[sel], floor);
  Scalar nt2 = 0;
  int span = 0;
  for (int j = sel; j < 4 && val[j] <= limit; ++j) {  // always holds for j = sel
    nt2 += vec(3, j) * vec(3, j);
    ++span;
  }
  if (std::sqrt(nt2) <= tau) {
    out.reading = StReading::kStable;
  } else if (span > 1) {
    out.reading = StReading::kAmbiguous;
  } else if (los_cos(sel) < Scalar(s.grazing_cos)) {
    out.reading = StReading::kGrazing;
  } else {
    out.reading = StReading::kUnstable;
  }
  return out;
}

}  // namespace dlivo::dynamic
