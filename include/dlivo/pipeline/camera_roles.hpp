// CameraRoles: what each labelled LiDAR point of a scan does for the camera branch: give depth
// and visual map points (a static surface), mask the photometric patches it touches, mask the
// colouring of the output map, or several of these.
//
// Static points are surfaces; dynamic ones mask both the patches and the colouring. A pending
// point is no known mover but may become one, so it always masks the colouring; whether it
// also counts as a surface depends on its range. Beyond the range where a LiDAR's sample
// spacing, not the fixed neighbour threshold, sets the S-T neighbourhood
// (NeighbourhoodRules::max_distance / max_distance_per_metre, 11.7 m by default), structure
// is sampled too sparsely for the short-term map to decide soon, and waiting is the normal
// state of far walls and roads: on a Mid-360 street drive most of what the camera sees.
// Nearer, a pending point is as likely the leading edge of a mover entering free space.
#pragma once

#include <cmath>
#include <cstdint>

#include <dlivo/dynamic/labels.hpp>
#include <dlivo/dynamic/temporal_bins.hpp>

namespace dlivo::pipeline {

struct CameraRoleSettings {
  /// false (ablation): every point is a surface for the camera, as FAST-LIVO2 treats them:
  /// movers give depth and map points, and their patches stay in the update.
  bool dynamic_patch_mask = true;
  /// true: pending points mask the patches they touch, as dynamic points do, and are never
  /// surfaces. Each masks the 36 x 36 px coarsest footprint of a patch around it: on a sensor
  /// that leaves much of a scan pending (a Mid-360 street drive: about 1,000 pending points
  /// land in every image) the mask covers the image and the VIO has nothing to update with.
  bool pending_masks_patches = false;
  /// Pending points at least this far from the sensor are surfaces for the camera [m]; < 0:
  /// the detector's neighbourhood.max_distance / max_distance_per_metre; a value beyond the
  /// sensor's range: never. On the 20 s sequences of results.md, ATE [cm] of seeds 1 / 2 with
  /// pending points never surfaces -> from 11.7 m: Mid-360 drives 0.62 / 0.55 -> 0.42 / 0.35,
  /// Avia walks 1.38 / 1.11 -> 1.36 / 1.10, the OS1-32 walks unchanged (their rooms hold no
  /// pending point that far). Every pending point a surface (0): Mid-360 0.42 / 0.36, but
  /// Avia 1.46 / 1.13 and the second dense crowd 0.296 -> 0.308 (near movers still pending).
  double pending_surface_range = -1.0;
};

/// The roles of one point (any combination).
struct CameraRole {
  bool surface = false;        ///< gives depth and may become a visual map point
  bool masks_patches = false;  ///< excludes the photometric patches it touches
  bool masks_colour = false;   ///< excludes the colouring of output-map points near it
};

/// The range from which pending points are surfaces [m]: the setting, or where the rules'
/// neighbour threshold starts growing with range (never, 1e9 m, if it does not).
inline double pending_surface_range(const CameraRoleSettings& s,
                                    const dynamic::NeighbourhoodRules& rules) {
  if (s.pending_surface_range >= 0.0) return s.pending_surface_range;
  return rules.max_distance_per_metre > 0.0 ? rules.max_distance / rules.max_distance_per_metre
                                            : 1e9;
}

class CameraRoles {
 public:
  CameraRoles(const CameraRoleSettings& s, const dynamic::NeighbourhoodRules& rules)
      : s_(s), pending_range2_(squared(dlivo::pipeline::pending_surface_range(s, rules))) {}

  /// The roles of a point labelled `label`, `range2` [m^2] from the sensor.
  CameraRole operator()(dynamic::Label label, float range2) const {
    CameraRole r;
    if (label == dynamic::Label::kStatic || !s_.dynamic_patch_mask) {
      r.surface = true;
    } else if (label == dynamic::Label::kDynamic) {
      r.masks_patches = r.masks_colour = true;
    } else if (label == dynamic::Label::kPending) {
      r.masks_colour = true;
      if (s_.pending_masks_patches)
        r.masks_patches = true;
      else
        r.surface = range2 >= pending_range2_;
    }
    return r;
  }

  /// The range from which pending points are surfaces [m].
  float pending_surface_range() const { return std::sqrt(pending_range2_); }

 private:
  static float squared(double x) { return static_cast<float>(x * x); }

  CameraRoleSettings s_;
  float pending_range2_;
};

}  // namespace dlivo::pipeline
