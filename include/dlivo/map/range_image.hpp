// RangeImage: the nearest return of one scan per direction cell (azimuth x elevation around the
// scan's origin, world axes), to ask of any point whether the scan saw through it.
//
// A later scan "sees through" a point p when, in p's direction cell, even its nearest return lies
// well beyond p: the beam crossed p's place and found it empty. The nearest return makes the test
// conservative: a cell that holds any return near p (or in front of it) gives no such evidence.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/prefetch.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dlivo::map {

struct RangeImageSettings {
  /// Cell size along azimuth and elevation [deg]. Narrower than a spinning LiDAR's beam spacing
  /// (OS1-32: 1.4 deg vertically): a cell then holds one beam, and the range of a grazing surface
  /// varies little across it.
  double azimuth_resolution = 0.25;
  double elevation_resolution = 0.25;
};

namespace detail {

/// atan2(y, x) within 1e-4 rad: an odd polynomial of degree 7 for atan on [0, 1] (coefficients
/// fitted for the least maximum error), folded into the four quadrants. Cells are 4e-3 rad wide.
inline float fast_atan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay);
  if (hi == 0.0f) return 0.0f;
  const float a = std::min(ax, ay) / hi;
  const float s = a * a;
  float r = a * (0.99921381f + s * (-0.3211749f + s * (0.14626429f + s * -0.03898639f)));
  constexpr float kHalfPi = 1.57079632679f, kPi = 3.14159265359f;
  if (ay > ax) r = kHalfPi - r;
  if (x < 0.0f) r = kPi - r;
  return y < 0.0f ? -r : r;
}

#if defined(__SSE2__)
/// fast_atan2 of four lanes: the same operations in the same order, so the same results.
inline __m128 fast_atan2_4(__m128 y, __m128 x) {
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
  const __m128 hi = _mm_max_ps(ax, ay);
  const __m128 a = _mm_div_ps(_mm_min_ps(ax, ay), hi);
  const __m128 s = _mm_mul_ps(a, a);
  __m128 r = _mm_mul_ps(s, _mm_set1_ps(-0.03898639f));
  r = _mm_mul_ps(s, _mm_add_ps(_mm_set1_ps(0.14626429f), r));
  r = _mm_mul_ps(s, _mm_add_ps(_mm_set1_ps(-0.3211749f), r));
  r = _mm_mul_ps(a, _mm_add_ps(_mm_set1_ps(0.99921381f), r));
  auto select = [](__m128 mask, __m128 if_set, __m128 if_clear) {
    return _mm_or_ps(_mm_and_ps(mask, if_set), _mm_andnot_ps(mask, if_clear));
  };
  r = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(_mm_set1_ps(1.57079632679f), r), r);
  r = select(_mm_cmplt_ps(x, _mm_setzero_ps()), _mm_sub_ps(_mm_set1_ps(3.14159265359f), r), r);
  r = select(_mm_cmplt_ps(y, _mm_setzero_ps()), _mm_xor_ps(r, sign), r);
  return _mm_andnot_ps(_mm_cmpeq_ps(hi, _mm_setzero_ps()), r);  // 0 where x = y = 0
}
#endif

}  // namespace detail

class RangeImage {
 public:
  explicit RangeImage(const RangeImageSettings& s = {}) { configure(s); }

  /// Sets the resolution and allocates the cells (all empty).
  void configure(const RangeImageSettings& s) {
    DLIVO_ENSURE(s.azimuth_resolution > 0.0 && s.elevation_resolution > 0.0 &&
                     s.azimuth_resolution <= 90.0 && s.elevation_resolution <= 90.0,
                 "range image: resolutions must be in (0, 90] deg");
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    inv_az_ = static_cast<float>(1.0 / (s.azimuth_resolution * kDeg));
    inv_el_ = static_cast<float>(1.0 / (s.elevation_resolution * kDeg));
    cols_ = static_cast<int>(std::ceil(360.0 / s.azimuth_resolution));
    rows_ = static_cast<int>(std::ceil(180.0 / s.elevation_resolution)) + 1;
    const std::size_t cells = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_);
    nearest_.assign(cells, kEmpty);
    point_.assign(cells, Eigen::Vector3f::Zero());
    touched_.clear();
  }

  /// Replaces the image with the returns points[0..n) seen from `origin` (world frame).
  void build(const Eigen::Vector3f& origin, const Eigen::Vector3f* points, std::size_t n) {
    for (const std::uint32_t c : touched_) nearest_[c] = kEmpty;
    touched_.clear();
    origin_ = origin;
    std::uint32_t cells[kBatch];
    float ranges[kBatch];
    for (std::size_t first = 0; first < n; first += kBatch) {
      const std::size_t m = std::min(kBatch, n - first);
      cells_of([&](std::size_t j) -> const Eigen::Vector3f& { return points[first + j]; }, m, cells,
               ranges);
      for (std::size_t j = 0; j < m; ++j) {
        const std::uint32_t c = cells[j];
        if (c == kNoCell) continue;
        float& slot = nearest_[c];
        if (slot == kEmpty) touched_.push_back(c);
        if (ranges[j] < slot) slot = ranges[j], point_[c] = points[first + j];
      }
    }
  }

  /// The nearest return in p's cell: its range [m] (0 when the cell holds no return) and, in
  /// `where`, the return itself; p's own range from the origin in `range`.
  float nearest_return(const Eigen::Vector3f& p, float& range,
                       Eigen::Vector3f* where = nullptr) const {
    std::uint32_t c = kNoCell;
    cells_of([&](std::size_t) -> const Eigen::Vector3f& { return p; }, 1, &c, &range);
    return nearest_in(c, where);
  }

  /// Points per batch of cells_of() that callers size their buffers for.
  static constexpr std::size_t kBatch = 64;
  static constexpr std::uint32_t kNoCell = 0xffffffffu;

  /// The cells of n <= kBatch points (`point(j)` gives point j) and their ranges from the
  /// origin, four at a time; kNoCell for a point at the origin, too far or not finite. The
  /// cells' slots are prefetched: a caller that looks them up next (nearest_in) finds them
  /// arriving instead of missing the cache one at a time.
  template <typename PointOf>
  void cells_of(PointOf&& point, std::size_t n, std::uint32_t* cells, float* ranges) const {
    DLIVO_ENSURE(n <= kBatch, "RangeImage::cells_of: at most kBatch points per call");
    alignas(16) float dx[kBatch + 3], dy[kBatch + 3], dz[kBatch + 3];
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3f d = point(j) - origin_;
      dx[j] = d.x(), dy[j] = d.y(), dz[j] = d.z();
    }
    for (std::size_t j = n; j < ((n + 3) & ~std::size_t{3}); ++j) dx[j] = dy[j] = dz[j] = 0.0f;
    std::size_t j = 0;
#if defined(__SSE2__)
    alignas(16) std::int32_t col[4], row[4];
    alignas(16) float range4[4];
    for (; j < n; j += 4) {
      const __m128 x = _mm_load_ps(dx + j), y = _mm_load_ps(dy + j), z = _mm_load_ps(dz + j);
      const __m128 horizontal = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)));
      const __m128 range =
          _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(horizontal, horizontal), _mm_mul_ps(z, z)));
      const __m128 az = _mm_add_ps(detail::fast_atan2_4(y, x), _mm_set1_ps(kPi));
      const __m128 el = _mm_add_ps(detail::fast_atan2_4(z, horizontal), _mm_set1_ps(0.5f * kPi));
      // min(int(v), last) == int(min(v, last)) for v >= 0 and an integer last.
      _mm_store_si128(reinterpret_cast<__m128i*>(col),
                      _mm_cvttps_epi32(_mm_min_ps(_mm_mul_ps(az, _mm_set1_ps(inv_az_)),
                                                  _mm_set1_ps(static_cast<float>(cols_ - 1)))));
      _mm_store_si128(reinterpret_cast<__m128i*>(row),
                      _mm_cvttps_epi32(_mm_min_ps(_mm_mul_ps(el, _mm_set1_ps(inv_el_)),
                                                  _mm_set1_ps(static_cast<float>(rows_ - 1)))));
      _mm_store_ps(range4, range);
      for (std::size_t l = 0; l < 4 && j + l < n; ++l) {
        ranges[j + l] = range4[l];
        cells[j + l] = cell_at(row[l], col[l], range4[l]);
      }
    }
#endif
    for (; j < n; ++j) {  // without SSE2: the same operations one point at a time
      const float horizontal = std::sqrt(dx[j] * dx[j] + dy[j] * dy[j]);
      ranges[j] = std::sqrt(horizontal * horizontal + dz[j] * dz[j]);
      cells[j] = kNoCell;
      if (cell_at(0, 0, ranges[j]) == kNoCell) continue;        // no conversion of a NaN to int
      const float az = detail::fast_atan2(dy[j], dx[j]) + kPi;  // [0, 2 pi]
      const float el = detail::fast_atan2(dz[j], horizontal) + 0.5f * kPi;  // [0, pi]
      cells[j] = cell_at(static_cast<int>(std::min(az * inv_az_, static_cast<float>(cols_ - 1))),
                         static_cast<int>(std::min(el * inv_el_, static_cast<float>(rows_ - 1))),
                         ranges[j]);
    }
    for (std::size_t k = 0; k < n; ++k)
      if (cells[k] != kNoCell) dlivo::prefetch(&nearest_[cells[k]]);
  }

  /// The nearest return of cell c (from cells_of): its range [m], 0 when the cell holds no
  /// return or c is kNoCell; the return itself in `where`.
  float nearest_in(std::uint32_t c, Eigen::Vector3f* where = nullptr) const {
    if (c == kNoCell || nearest_[c] == kEmpty) return 0.0f;
    if (where != nullptr) *where = point_[c];
    return nearest_[c];
  }

  const Eigen::Vector3f& origin() const {
    return origin_;
  }
  std::size_t occupied_cells() const {
    return touched_.size();
  }
  int cols() const {
    return cols_;
  }
  int rows() const {
    return rows_;
  }

 private:
  static constexpr float kEmpty = 3.0e38f;
  static constexpr float kPi = 3.14159265359f;

  std::uint32_t cell_at(int row, int col, float range) const {
    if (!(range > 1e-3f) || !(range < 1e6f)) return kNoCell;  // also rejects NaN
    return static_cast<std::uint32_t>(row) * static_cast<std::uint32_t>(cols_) +
           static_cast<std::uint32_t>(col);
  }

  float inv_az_ = 1.0f, inv_el_ = 1.0f;
  int cols_ = 0, rows_ = 0;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  std::vector<float> nearest_;          ///< nearest range per cell, kEmpty where none
  std::vector<Eigen::Vector3f> point_;  ///< the nearest return of each cell
  std::vector<std::uint32_t> touched_;  ///< cells set by the last build, to clear them cheaply
};

}  // namespace dlivo::map
