// S-T normals of analytic neighbourhoods: a static plane reads n_t = 0, a plane moving along
// its normal at v reads |n_t| = (v / s) / sqrt(1 + (v / s)^2), motion along the surface is not
// seen, a line is ambiguous, a surface seen edge-on is not trusted, and on a fixed sensor's
// scan sheet the in-sheet normal carries the motion, and scan lines sliding over a static wall
// are not read as a mover once the sensor noise is accounted for.
#include <doctest/doctest.h>
#include <dlivo/dynamic/st_normal.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

using dlivo::dynamic::read_st_normal;
using dlivo::dynamic::st_covariance;
using dlivo::dynamic::StNormalSettings;
using dlivo::dynamic::StReading;
using dlivo::search::TimedNeighbor;

namespace {

/// Neighbours on the plane through q with unit normal n moving at speed v along n:
/// p(u, w, t) = q + u a + w b + v t n, (u, w) on a 6 cm grid (a K-neighbourhood's extent),
/// t over several sweeps.
std::vector<TimedNeighbor> moving_plane(const Eigen::Vector3f& q, const Eigen::Vector3f& n, float v,
                                        float noise = 0.0f, unsigned seed = 1) {
  const Eigen::Vector3f a = n.unitOrthogonal(), b = n.cross(a);
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, noise > 0 ? noise : 1.0f);
  std::vector<TimedNeighbor> out;
  for (int k = 0; k < 5; ++k)
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j) {
        const float t = -0.1f * static_cast<float>(k) + 0.003f * static_cast<float>(i + j);
        Eigen::Vector3f p =
            q + 0.06f * static_cast<float>(i) * a + 0.06f * static_cast<float>(j) * b + v * t * n;
        if (noise > 0) p += g(rng) * n;
        out.push_back({p.x(), p.y(), p.z(), t, (p - q).squaredNorm()});
      }
  return out;
}

template <typename T>
dlivo::dynamic::StNormal<T> normal_of(const std::vector<TimedNeighbor>& nb,
                                      const Eigen::Vector3f& q, const Eigen::Vector3f& los,
                                      bool sensor_static, const StNormalSettings& s = {}) {
  const auto cov = st_covariance<T>(nb.data(), static_cast<int>(nb.size()), q, 0.0f,
                                    static_cast<T>(s.time_scale));
  return read_st_normal<T>(cov, los.cast<T>(), sensor_static, s);
}

}  // namespace

TEST_CASE_TEMPLATE("a static plane reads n_t = 0 and stable", T, float, double) {
  const Eigen::Vector3f q(3.0f, 1.0f, 0.5f), n = Eigen::Vector3f(1, 0.3f, 0.1f).normalized();
  const auto nb = moving_plane(q, n, 0.0f);
  const auto s = normal_of<T>(nb, q, n, false);
  CHECK(s.reading == StReading::kStable);
  CHECK(s.nt() < T(1e-4));
  // The spatial part is the plane normal.
  CHECK(std::abs(s.normal().template head<3>().dot(n.cast<T>())) ==
        doctest::Approx(1.0).epsilon(1e-4));
}

TEST_CASE_TEMPLATE("a plane moving along its normal reads |n_t| = (v/s) / sqrt(1 + (v/s)^2)", T,
                   float, double) {
  const Eigen::Vector3f q(2.0f, -1.0f, 0.2f), n = Eigen::Vector3f(-1, 0.2f, 0).normalized();
  for (const double scale : {1.0, 0.5, 2.0}) {
    for (const float v : {0.1f, 0.5f, 1.2f, 3.0f}) {
      StNormalSettings set;
      set.time_scale = scale;
      const auto nb = moving_plane(q, n, v);
      const auto s = normal_of<T>(nb, q, n, false, set);
      const double r = v / scale;
      CAPTURE(scale);
      CAPTURE(v);
      // Noise-free samples lie exactly on the hyperplane: only rounding separates the two.
      CHECK(static_cast<double>(s.nt()) == doctest::Approx(r / std::sqrt(1 + r * r)).epsilon(1e-3));
      CHECK(s.reading == (r / std::sqrt(1 + r * r) > set.unstable_threshold ? StReading::kUnstable
                                                                            : StReading::kStable));
    }
  }
}

TEST_CASE("measurement noise biases |n_t| by no more than the noise over the swept distance") {
  // With noise sigma along n and the plane sweeping v * 0.4 s over the five sweeps, the fitted
  // hyperplane tilts by about sigma / (v * 0.4 s / 2): a 1 cm noise on a 1 m/s plane moves
  // |n_t| by a few hundredths.
  const Eigen::Vector3f q(4, 0, 0), n(1, 0, 0);
  const float v = 1.0f;
  const double expected = v / std::sqrt(1.0 + v * v);
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto nb = moving_plane(q, n, v, 0.01f, seed);
    const auto s = normal_of<float>(nb, q, n, false);
    CHECK(std::abs(static_cast<double>(s.nt()) - expected) < 0.05);
    CHECK(s.reading == StReading::kUnstable);
  }
}

TEST_CASE("motion along the surface is not seen") {
  // A plane z = 0 whose samples slide along x at 1.5 m/s: the 4D points still satisfy z = 0.
  const Eigen::Vector3f q(0, 0, 0);
  std::vector<TimedNeighbor> nb;
  for (int k = 0; k < 5; ++k)
    for (int i = -3; i <= 3; ++i)
      for (int j = -1; j <= 1; ++j) {
        const float t = -0.1f * static_cast<float>(k);
        nb.push_back({0.06f * i + 1.5f * t, 0.08f * j, 0.0f, t, 0.0f});
      }
  const auto s = normal_of<float>(nb, q, Eigen::Vector3f(0, 0, 1), false);
  CHECK(s.reading == StReading::kStable);
  CHECK(s.nt() < 1e-4f);
}

TEST_CASE("a thin neighbourhood whose null space contains motion is ambiguous") {
  // Points on a line along x that moves along y: the 4D set is two-dimensional; its normal
  // space holds both z (static) and the moving-line normal, so no reading can be trusted.
  const Eigen::Vector3f q(0, 0, 0);
  std::vector<TimedNeighbor> nb;
  for (int k = 0; k < 5; ++k)
    for (int i = -4; i <= 4; ++i) {
      const float t = -0.1f * static_cast<float>(k);
      nb.push_back({0.02f * i, 1.0f * t, 0.0f, t, 0.0f});
    }
  const auto s = normal_of<float>(nb, q, Eigen::Vector3f(0, 1, 1).normalized(), false);
  CHECK(s.reading == StReading::kAmbiguous);
}

TEST_CASE("an unstable normal seen edge-on is not trusted (grazing guard)") {
  const Eigen::Vector3f q(3, 0, 0), n(0, 0, 1);
  const auto nb = moving_plane(q, n, 1.0f);
  // Line of sight along x lies in the plane: the surface is seen edge-on.
  CHECK(normal_of<float>(nb, q, Eigen::Vector3f(1, 0, 0), false).reading == StReading::kGrazing);
  // Tilted 20 degrees out of the plane it is trusted again.
  const Eigen::Vector3f los(std::cos(0.35f), 0, std::sin(0.35f));
  CHECK(normal_of<float>(nb, q, los, false).reading == StReading::kUnstable);
}

TEST_CASE("on a fixed sensor the scan sheet's own normal is skipped for the in-sheet one") {
  // One scan ring of a fixed sensor: every sample lies on the sheet z = 0, which contains the
  // line of sight (x). A wall x = 4 - v t approaches along the line of sight; range noise
  // keeps its in-sheet hyperplane from being exactly flat.
  const Eigen::Vector3f q(4, 0, 0);
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.0f, 0.01f);
  std::vector<TimedNeighbor> nb;
  const float v = 1.2f;
  for (int k = 0; k < 4; ++k)
    for (int i = -3; i <= 3; ++i) {
      const float t = -0.1f * static_cast<float>(k);
      nb.push_back({4.0f - v * t + g(rng), 0.02f * i, 0.0f, t, 0.0f});
    }
  const Eigen::Vector3f los(1, 0, 0);
  // Read plainly (no sheet rule, no noise floor), the sheet's normal (z, n_t = 0) hides the
  // motion.
  StNormalSettings plain_settings;
  plain_settings.noise_sigma = 0.0;
  const auto plain = normal_of<float>(nb, q, los, false, plain_settings);
  CHECK(plain.selected == 0);
  CHECK(plain.reading == StReading::kStable);
  // With the sensor known fixed, the in-sheet normal is read and shows it.
  const auto sheet = normal_of<float>(nb, q, los, true);
  CHECK(sheet.selected == 1);
  CHECK(sheet.reading == StReading::kUnstable);
  CHECK(static_cast<double>(sheet.nt()) ==
        doctest::Approx(v / std::sqrt(1.0 + v * v)).epsilon(0.05));
}

TEST_CASE("scan lines sliding over a static wall are no mover once sensor noise is accounted") {
  // A moving sensor (or a non-repetitive pattern) lays each sweep's few lines on a wall
  // y = 0 a little further along x: x = x_k - c t, z free, y range noise. The best 4D fit then
  // trades the wall's noisy normal for the sliding lines' exact one, an apparent mover.
  const Eigen::Vector3f q(0, 0, 0);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.015f);   // range noise across the wall [m]
  std::normal_distribution<float> jitter(0.0f, 0.004f);  // line placement [m]
  std::vector<TimedNeighbor> nb;
  for (int k = 0; k < 4; ++k)
    for (int i = -2; i <= 2; ++i) {
      const float t = -0.1f * static_cast<float>(k);
      nb.push_back({-0.6f * t + jitter(rng), noise(rng), 0.05f * static_cast<float>(i), t, 0.0f});
    }
  const Eigen::Vector3f los = Eigen::Vector3f(0.4f, 1.0f, 0.1f).normalized();
  StNormalSettings exact;
  exact.noise_sigma = 0.0;
  const auto plain = normal_of<float>(nb, q, los, false, exact);
  CHECK(plain.reading == StReading::kUnstable);  // the artefact
  // With the noise floor the wall's normal joins the null span: the reading is not trusted.
  CHECK(normal_of<float>(nb, q, los, false).reading == StReading::kAmbiguous);
  // A fixed sensor with a repeating pattern samples the same lines every sweep: no floor.
  CHECK(normal_of<float>(nb, q, los, true).reading == plain.reading);
  StNormalSettings livox;
  livox.repeating_pattern = false;  // its fixed pattern still slides: the floor applies
  CHECK(normal_of<float>(nb, q, los, true, livox).reading == StReading::kAmbiguous);
}
