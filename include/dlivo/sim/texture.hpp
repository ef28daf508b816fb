// Procedural surface textures: a colour as a function of the 3D surface point (and the face
// normal, which picks the 2D face coordinates), shared by the LiDAR intensity and the camera so
// both sensors see the same pattern.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <dlivo/sim/random.hpp>

namespace dlivo::sim {

struct Texture {
  enum class Kind : std::uint8_t { kSolid, kChecker, kStripes, kTiles, kNoise, kPosters };
  Kind kind = Kind::kSolid;              ///< the pattern
  Eigen::Vector3f c0{0.6f, 0.6f, 0.6f};  ///< first colour, linear RGB in [0, 1]
  Eigen::Vector3f c1{0.8f, 0.8f, 0.8f};  ///< second colour, linear RGB in [0, 1]
  double scale = 0.5;                    ///< pattern period (cell, stripe, tile, noise) [m]
  std::uint64_t seed = 0;                ///< varies tiles, noise and posters between surfaces
  int axis = 0;                          ///< stripes: 0 along the first face axis, 1 the second
};

namespace detail {

inline std::int64_t cell_of(double x) {
  return static_cast<std::int64_t>(std::floor(x));
}

/// One cheap mix per lattice cell: textures are evaluated once per ray, on hot paths.
inline double lattice(std::uint64_t seed, std::int64_t i, std::int64_t j) {
  return hash_unit(mix64(seed ^ (static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull) ^
                         (static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full)));
}

/// Value noise in [0, 1], C1 across cells (smoothstep blend of hashed lattice values).
inline double value_noise(std::uint64_t seed, double u, double v) {
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i = static_cast<std::int64_t>(fu);
  const auto j = static_cast<std::int64_t>(fv);
  double a = u - fu, b = v - fv;
  a = a * a * (3 - 2 * a);
  b = b * b * (3 - 2 * b);
  const double v00 = lattice(seed, i, j), v10 = lattice(seed, i + 1, j);
  const double v01 = lattice(seed, i, j + 1), v11 = lattice(seed, i + 1, j + 1);
  return (v00 * (1 - a) + v10 * a) * (1 - b) + (v01 * (1 - a) + v11 * a) * b;
}

/// Three octaves: enough structure for photometric alignment at 0.5-10 m.
inline double fbm(std::uint64_t seed, double u, double v) {
  return 0.55 * value_noise(seed, u, v) + 0.3 * value_noise(seed + 1, 2.03 * u, 2.03 * v) +
         0.15 * value_noise(seed + 2, 4.1 * u, 4.1 * v);
}

inline Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double s) {
  return a + static_cast<float>(s) * (b - a);
}

/// A saturated colour from a hash: posters need varied hues, not greys.
inline Eigen::Vector3f hue(double h) {
  const double r = 0.5 + 0.45 * std::cos(6.283185307179586 * h);
  const double g = 0.5 + 0.45 * std::cos(6.283185307179586 * (h - 1.0 / 3.0));
  const double b = 0.5 + 0.45 * std::cos(6.283185307179586 * (h - 2.0 / 3.0));
  return {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)};
}

inline Eigen::Vector3f poster(const Texture& tex, double u, double v) {
  // Cells of 1.2 x 1.6 scale; a poster covers the inner 80 % of two cells in three.
  const double cw = 1.2 * tex.scale, ch = 1.6 * tex.scale;
  const std::int64_t i = cell_of(u / cw), j = cell_of(v / ch);
  const double lu = u / cw - static_cast<double>(i), lv = v / ch - static_cast<double>(j);
  const std::uint64_t h = mix64(tex.seed ^ mix64(static_cast<std::uint64_t>(i) * 31 + 7) ^
                                (static_cast<std::uint64_t>(j) * 0x9E3779B97F4A7C15ull));
  if ((h & 3u) == 0 || lu < 0.1 || lu > 0.9 || lv < 0.1 || lv > 0.9) return tex.c0;
  const Eigen::Vector3f a = hue(hash_unit(mix64(h + 1)));
  const Eigen::Vector3f b = 0.25f * hue(hash_unit(mix64(h + 2)));
  const double x = (lu - 0.5) * cw, y = (lv - 0.5) * ch;
  const double f = 0.06 + 0.12 * hash_unit(mix64(h + 3));  // pattern period [m]
  switch ((h >> 2) % 4u) {
    case 0:  // checker
      return ((cell_of(x / f) + cell_of(y / f)) & 1) ? a : b;
    case 1:  // rings
      return (cell_of(std::sqrt(x * x + y * y) / f) & 1) ? a : b;
    case 2:  // diagonal stripes
      return (cell_of((x + y) / f) & 1) ? a : b;
    default:  // blobs
      return mix(b, a, fbm(h, x / (2 * f), y / (2 * f)) > 0.5 ? 1.0 : 0.0);
  }
}

}  // namespace detail

/// The colour of `tex` at surface point `p` whose outward normal is `n` (both in the frame the
/// texture is attached to). The two coordinates of the face are those orthogonal to the
/// dominant axis of `n`, so a pattern is planar on every face of a box.
inline Eigen::Vector3f texture_color(const Texture& tex, const Eigen::Vector3d& p,
                                     const Eigen::Vector3d& n) {
  const Eigen::Vector3d a = n.cwiseAbs();
  double u, v;
  if (a.z() >= a.x() && a.z() >= a.y()) {
    u = p.x();
    v = p.y();
  } else if (a.x() >= a.y()) {
    u = p.y();
    v = p.z();
  } else {
    u = p.x();
    v = p.z();
  }
  using K = Texture::Kind;
  const double s = tex.scale;
  switch (tex.kind) {
    case K::kSolid:
      return tex.c0;
    case K::kChecker:
      return ((detail::cell_of(u / s) + detail::cell_of(v / s)) & 1) ? tex.c1 : tex.c0;
    case K::kStripes:
      return (detail::cell_of((tex.axis == 0 ? u : v) / s) & 1) ? tex.c1 : tex.c0;
    case K::kTiles: {
      const double lu = u / s - std::floor(u / s), lv = v / s - std::floor(v / s);
      if (lu < 0.03 || lv < 0.03) return tex.c0;  // grout
      const double shade =
          detail::lattice(tex.seed, detail::cell_of(u / s), detail::cell_of(v / s));
      return detail::mix(tex.c0, tex.c1, 0.75 + 0.25 * shade);
    }
    case K::kNoise:
      return detail::mix(tex.c0, tex.c1, detail::fbm(tex.seed, u / s, v / s));
    case K::kPosters:
      return detail::poster(tex, u, v);
  }
  return tex.c0;
}

/// Rec. 601 luma in [0, 1]: what the LiDAR reports as reflectivity (times 255).
inline float luminance(const Eigen::Vector3f& c) {
  return std::clamp(0.299f * c.x() + 0.587f * c.y() + 0.114f * c.z(), 0.0f, 1.0f);
}

}  // namespace dlivo::sim
