// StClassifier: the S-T test of one query point against the short-term map: its K
// (bin-capped) nearest neighbours, the validity rules, the S-T normal and its reading, folded
// into stable / unstable / unknown with the reason.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <type_traits>

#include <dlivo/dynamic/settings.hpp>
#include <dlivo/dynamic/short_term_map.hpp>
#include <dlivo/dynamic/st_normal.hpp>
#include <dlivo/dynamic/temporal_bins.hpp>
#include <dlivo/search/knn.hpp>

namespace dlivo::dynamic {

/// The classification of one query point.
enum class PointState : std::uint8_t { kStable, kUnstable, kUnknown };

/// Why a query point got its state: the validity rule that failed, or the S-T reading.
enum class Reason : std::uint8_t {
  kStable,
  kUnstable,
  kTooFewNeighbours,
  kTooFar,
  kTooFewBins,
  kBinDominates,
  kAmbiguous,
  kGrazing,
  kSparseStable,  ///< at its last retry, stable on fewer than K neighbours
                  ///< (read_sparse_at_last_retry)
  kCount
};

struct PointEvaluation {
  PointState state = PointState::kUnknown;
  Reason reason = Reason::kTooFewNeighbours;
  float nt = 0.0f;        ///< |n_t| of the normal read (0 when not computed) [unitless]
  int neighbours = 0;     ///< neighbours found [count]; 0 when the search was skipped
  bool searched = false;  ///< the map was searched (not skipped as unable to fill)
};

template <typename Scalar = float>
class StClassifier {
  static_assert(std::is_floating_point_v<Scalar>,
                "StClassifier: Scalar must be float or double (the precision of the S-T "
                "covariance and its eigen-decomposition).");

 public:
  /// Neighbours fewer than this cannot define a 4D hyperplane with any redundancy.
  static constexpr int kMinFit = 5;

  explicit StClassifier(const DetectorSettings& s = {}) { configure(s); }

  void configure(const DetectorSettings& s) {
    DLIVO_ENSURE(s.neighbourhood.k >= kMinFit && s.neighbourhood.k < search::kMaxKnn,
                 "StClassifier: K must be in [5, 63]");
    DLIVO_ENSURE(s.search_radius >= s.neighbourhood.max_distance,
                 "StClassifier: search_radius must be >= neighbourhood.max_distance");
    DLIVO_ENSURE(s.neighbourhood.bin_width > 0.0, "StClassifier: bin_width must be > 0");
    DLIVO_ENSURE(s.st_normal.time_scale > 0.0, "StClassifier: time_scale must be > 0");
    settings_ = s;
    knn_.k = s.neighbourhood.k;
    knn_.bin_width = static_cast<float>(s.neighbourhood.bin_width);
    knn_.max_per_bin =
        s.balanced_bins
            ? std::max(1, static_cast<int>(s.neighbourhood.max_bin_share * s.neighbourhood.k))
            : 0;
  }

  /// Classify q taken at t_query (map clock) by a sensor at `origin`. With time_delayed off
  /// (the paper's "w/o TD") nothing is unknown: a point whose neighbourhood fails the validity
  /// rules, or whose reading is not trusted (ambiguous, grazing), is classified at once by the
  /// temporal component of the normal it has, stable when there are too few neighbours to
  /// fit one. `last_try`: a queued point's last retry, where read_sparse_at_last_retry applies.
  PointEvaluation evaluate(const ShortTermMap& map, const Eigen::Vector3f& q, float t_query,
                           const Eigen::Vector3f& origin, bool sensor_static,
                           bool last_try = false) {
    PointEvaluation ev;
    const double range = (q - origin).norm();
    search::TimedKnnParams params = knn_;
    params.max_radius = search_radius(range);
    if (settings_.time_delayed && cannot_fill(map, t_query)) {
      ev.reason = Reason::kTooFewNeighbours;  // what the search would find, without searching
      return ev;
    }
    const int n = search_(map.grid(), q, t_query, params, nb_);
    ev.neighbours = n;
    ev.searched = true;
    const NeighbourhoodStatus status =
        check_neighbourhood(nb_, n, t_query, settings_.neighbourhood, range);
    const bool td = settings_.time_delayed;
    if (status != NeighbourhoodStatus::kValid && td) {
      if (last_try && settings_.read_sparse_at_last_retry && sparse_stable(n, q, t_query, origin)) {
        ev.state = PointState::kStable;
        ev.reason = Reason::kSparseStable;
        return ev;
      }
      ev.reason = static_cast<Reason>(static_cast<int>(Reason::kTooFewNeighbours) +
                                      static_cast<int>(status) -
                                      static_cast<int>(NeighbourhoodStatus::kTooFewNeighbours));
      return ev;
    }
    if (n < kMinFit) {  // w/o TD and nothing to fit: keep the point
      ev.state = PointState::kStable;
      ev.reason = Reason::kTooFewNeighbours;
      return ev;
    }
    const auto cov = st_covariance<Scalar>(nb_, n, q, t_query,
                                           static_cast<Scalar>(settings_.st_normal.time_scale));
    const StNormal<Scalar> normal = read_st_normal<Scalar>(
        cov, (q - origin).template cast<Scalar>(), sensor_static, settings_.st_normal);
    ev.nt = static_cast<float>(normal.nt());
    switch (normal.reading) {
      case StReading::kStable:
        ev.state = PointState::kStable;
        ev.reason = Reason::kStable;
        break;
      case StReading::kUnstable:
        ev.state = PointState::kUnstable;
        ev.reason = Reason::kUnstable;
        break;
      case StReading::kAmbiguous:
        ev.state = td ? PointState::kUnknown : read_at_once(normal);
        ev.reason = Reason::kAmbiguous;
        break;
      case StReading::kGrazing:
        ev.state = td ? PointState::kUnknown : PointState::kUnstable;  // n_t is above tau
        ev.reason = Reason::kGrazing;
        break;
    }
    return ev;
  }

  /// The state an untrusted reading gets without TD: its selected normal's |n_t| alone.
  PointState read_at_once(const StNormal<Scalar>& normal) const {
    return normal.nt() > static_cast<Scalar>(settings_.st_normal.unstable_threshold)
               ? PointState::kUnstable
               : PointState::kStable;
  }

  /// Whether the bin cap makes K neighbours impossible for a query at t_query: the stored
  /// points span too few temporal bins (a window still filling, after start-up or a gap), so
  /// every search would widen to its threshold, at its costliest, and come back short.
  bool cannot_fill(const ShortTermMap& map, float t_query) const {
    if (knn_.max_per_bin <= 0) return false;
    float first = 0.0f, last = 0.0f;
    if (!map.point_time_range(first, last)) return true;
    const float inv = 1.0f / knn_.bin_width;
    const int bins =
        search::temporal_bin(last, t_query, inv) - search::temporal_bin(first, t_query, inv) + 1;
    return bins * knn_.max_per_bin < knn_.k;
  }

  /// Whether a query that found `found` (< K) neighbours, all within its search radius, in a
  /// map that has since changed only by the scans ending at or after `since` (absolute) [s]
  /// (added, or moved by a correction), must still come back short: an expired scan only
  /// takes neighbours away, so at most the points those scans put within the radius can have
  /// joined (a bin cap only accepts fewer). The query point and its origin must be as they
  /// were then. At a last try with read_sparse_at_last_retry, short means short of the
  /// fewest neighbours a sparse read accepts.
  bool stays_short(const ShortTermMap& map, const Eigen::Vector3f& q, const Eigen::Vector3f& origin,
                   int found, double since, bool last_try) const {
    const int needed =
        last_try && settings_.read_sparse_at_last_retry ? kMinFit : settings_.neighbourhood.k;
    if (found >= needed) return false;
    const float radius = search_radius((q - origin).norm());
    const auto missing = static_cast<std::size_t>(needed - found);
    return map.count_taken_since(q, radius, map.first_time_since(since), missing) < missing;
  }

  /// The neighbours of the last evaluate() (sorted by distance).
  const search::TimedNeighbor* neighbours() const { return nb_; }

 private:
  /// Whether the n neighbours found (sorted by distance) read stable on their own: those
  /// within the near threshold (neighbourhood.max_distance, whatever the range), at least
  /// kMinFit of them, satisfy every other validity rule with K taken as their number, and
  /// their S-T normal reads stable. Fewer neighbours are paid for with a tighter ball: the
  /// neighbours still span min_bins temporal bins, none dominating, close to the query, so
  /// the reading says the place held a surface at rest over several sweeps; a mover's few
  /// neighbours are spread along its path in time and do not read stable. (The range-grown
  /// ball let a few more mover returns through on the fixed corridor runs: RNR 2.64 / 1.26 ->
  /// 2.73 / 1.33 % at the same SRR.)
  bool sparse_stable(int n, const Eigen::Vector3f& q, float t_query,
                     const Eigen::Vector3f& origin) const {
    const NeighbourhoodRules& near = settings_.neighbourhood;
    const auto max_d2 = static_cast<float>(near.max_distance * near.max_distance);
    int within = 0;
    while (within < n && nb_[within].d2 <= max_d2) ++within;
    if (within < kMinFit) return false;
    NeighbourhoodRules rules = near;
    rules.k = within;
    if (check_neighbourhood(nb_, within, t_query, rules, 0.0) != NeighbourhoodStatus::kValid)
      return false;
    const auto cov = st_covariance<Scalar>(nb_, within, q, t_query,
                                           static_cast<Scalar>(settings_.st_normal.time_scale));
    // Read as for a resampled surface (sensor_static false: the noise floor, no scan-sheet
    // rule): among few neighbours exact degeneracies are common (returns on one line through
    // space-time), and only the floor makes them one null span, whose n_t then shows.
    return read_st_normal<Scalar>(cov, (q - origin).template cast<Scalar>(), false,
                                  settings_.st_normal)
               .reading == StReading::kStable;
  }

  /// The radius the search of a query `range` [m] from the sensor stops at [m]. With TD every
  /// failed rule gives "unknown", so the search may stop at the distance threshold (the
  /// costliest queries are the ones that fail); a too-far neighbourhood then reads as too
  /// few within it. Without TD the farther neighbours are used, so look for them.
  float search_radius(double range) const {
    const double max_d = max_neighbour_distance(settings_.neighbourhood, range);
    return settings_.time_delayed && settings_.stop_at_threshold
               ? static_cast<float>(max_d) * (1.0f + 1e-6f)
               : static_cast<float>(
                     std::max(settings_.search_radius, settings_.search_radius_factor * max_d));
  }

  DetectorSettings settings_;
  search::TimedKnnParams knn_;
  search::TimedKnnSearch search_;
  search::TimedNeighbor nb_[search::kMaxKnn];
};

}  // namespace dlivo::dynamic
