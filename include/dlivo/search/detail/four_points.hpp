// Four stored time-stamped points at a time against one query: their squared spatial
// distances and their times in one SSE2 register each, lane i for point i. The neighbour
// search (knn.hpp) and the short-term map's occupancy test walk voxel rings this way; both
// must compute the distances exactly as their one-at-a-time tails do, so the arithmetic lives
// here once.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include <dlivo/search/timed_voxel_grid.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dlivo::search::detail {

/// Index of the lowest set bit of a non-zero mask.
inline int lowest_set_bit(std::uint64_t mask) {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctzll(mask);
#else
  int i = 0;
  while ((mask >> i & 1u) == 0) ++i;
  return i;
#endif
}

#if defined(__SSE2__)
/// The query as the lanes x, y, z, t of a stored point, its t lane 0 so that the difference
/// keeps each point's own time.
inline __m128 query_lanes(const Eigen::Vector3f& q) {
  return _mm_set_ps(0.0f, q.z(), q.y(), q.x());
}

struct FourPoints {
  __m128 d2;  ///< squared distance of each point to the query [m^2]
  __m128 t;   ///< time of each point [s]
};

/// pts[0..4) against the query lanes `q` (query_lanes): (dx^2 + dy^2) + dz^2 per point, the
/// order of the scalar code's dx * dx + dy * dy + dz * dz.
inline FourPoints four_points(const TimedPoint* pts, __m128 q) {
  __m128 a = _mm_sub_ps(_mm_loadu_ps(&pts[0].x), q);
  __m128 b = _mm_sub_ps(_mm_loadu_ps(&pts[1].x), q);
  __m128 c = _mm_sub_ps(_mm_loadu_ps(&pts[2].x), q);
  __m128 d = _mm_sub_ps(_mm_loadu_ps(&pts[3].x), q);
  _MM_TRANSPOSE4_PS(a, b, c, d);  // a = dx of the four points, b = dy, c = dz, d = t
  return {_mm_add_ps(_mm_add_ps(_mm_mul_ps(a, a), _mm_mul_ps(b, b)), _mm_mul_ps(c, c)), d};
}
#endif

}  // namespace dlivo::search::detail
