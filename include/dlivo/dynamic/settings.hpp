// DetectorSettings: every setting of the dynamic detector in one plain struct, with the
// paper's defaults (K = 20, >= 3 temporal bins, 6 retries, 1 s window) and units on each field.
#pragma once

#include <dlivo/dynamic/consistency.hpp>
#include <dlivo/dynamic/delayed_queue.hpp>
#include <dlivo/dynamic/ground_rule.hpp>
#include <dlivo/dynamic/mover_memory.hpp>
#include <dlivo/dynamic/short_term_map.hpp>
#include <dlivo/dynamic/st_normal.hpp>
#include <dlivo/dynamic/stable_readings.hpp>
#include <dlivo/dynamic/temporal_bins.hpp>

namespace dlivo::dynamic {

struct DetectorSettings {
  /// false: detection off, every valid point is labelled static and nothing is stored.
  bool enabled = true;
  /// false: the paper's "w/o TD" variant. Points whose neighbourhood fails the validity rules
  /// are classified at once from the neighbours they have; nothing is queued.
  bool time_delayed = true;
  /// S-T normals are computed for one point per voxel of this edge (the one nearest the
  /// voxel's centroid) and the reading is shared by the voxel's points [m]; <= 0: every point.
  double query_voxel = 0.2;
  /// Coarse-to-fine reading: S-T normals are read first on voxels of 2^coarse_levels x
  /// query_voxel, then one level finer at a time, only in and around the voxels of the
  /// coarser level that do not read stable (movers, undecided places) [count]; 0: every
  /// query voxel is read. Static structure is decided at the coarsest level.
  int coarse_levels = 1;
  /// Timestamp-aware neighbour selection: at most floor(max_bin_share * K) of the K neighbours
  /// come from one temporal bin, so a mover's past surfaces enter its neighbourhood instead of
  /// K points of its current sweep. false: the plain K nearest.
  bool balanced_bins = true;
  /// Neighbours are searched within this radius [m], or within this multiple of the query's
  /// farthest-neighbour threshold if larger (>= neighbourhood.max_distance; only the
  /// difference lets the too-far rule trip separately from the too-few rule).
  double search_radius = 0.5;
  double search_radius_factor = 1.4;  ///< [ratio]
  /// With time_delayed on, search only up to the farthest-neighbour threshold: the state is
  /// the same (a failed rule is "unknown" either way) and the failing queries, the costliest,
  /// stop early; the too-far reason is then reported as too few neighbours.
  bool stop_at_threshold = true;
  /// At a queued point's last retry, a neighbourhood still short of K within the distance
  /// threshold is read from the neighbours it has, if at least 5 of them span min_bins
  /// temporal bins with none dominating: a stable reading makes the point static, anything
  /// else discards it as before. Far structure sampled sparsely never gathers K neighbours
  /// however long it waits (a fixed sensor samples the same spots at every sweep), so the
  /// paper's rule discards it and the map loses those places. false: the paper's rule.
  bool read_sparse_at_last_retry = true;
  /// A queued point that came back short of neighbours is not searched again while the
  /// points added since within its search radius cannot make up the shortfall (a count of
  /// the newest scans' points instead of a search). Speed only: the decisions are the same.
  bool skip_short_retries = true;
  /// All scan origins of the window within this distance: the sensor counts as fixed [m].
  double sensor_static_tolerance = 0.02;

  /// Reuse of recent stable readings at the coarsest level (stable_readings.hpp); with
  /// reuse.max_age = 0 every query voxel is read at every frame.
  StableReuseSettings reuse;

  ShortTermMapSettings short_term;
  NeighbourhoodRules neighbourhood;
  StNormalSettings st_normal;
  DelayedQueueSettings queue;
  GroundRuleSettings ground;  ///< undecided points on the ground are static
  ConsistencySettings consistency;
  MoverMemorySettings memory;
};

}  // namespace dlivo::dynamic
