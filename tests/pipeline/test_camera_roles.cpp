// CameraRoles: which labelled points are surfaces for the camera, which mask the patches and
// which mask the colouring, under each switch.
#include <doctest/doctest.h>
#include <dlivo/pipeline/camera_roles.hpp>

#include <string>

namespace {

using dlivo::dynamic::Label;
using dlivo::pipeline::CameraRole;
using dlivo::pipeline::CameraRoles;
using dlivo::pipeline::CameraRoleSettings;

/// The roles of a point `range` [m] from the sensor as three letters: S (surface), P (masks
/// patches), C (masks colouring), '-' for a role it does not have.
std::string roles(const CameraRoles& roles, Label l, float range) {
  const CameraRole r = roles(l, range * range);
  return {r.surface ? 'S' : '-', r.masks_patches ? 'P' : '-', r.masks_colour ? 'C' : '-'};
}

}  // namespace

TEST_CASE("static points are surfaces, dynamic ones mask patches and colouring") {
  const CameraRoles r(CameraRoleSettings{}, dlivo::dynamic::NeighbourhoodRules{});
  for (const float range : {1.0f, 30.0f}) {
    CHECK(roles(r, Label::kStatic, range) == "S--");
    CHECK(roles(r, Label::kDynamic, range) == "-PC");
    CHECK(roles(r, Label::kDiscarded, range) == "---");
  }
}

TEST_CASE("pending points mask the colouring, and are surfaces from the sparse-sampling range") {
  dlivo::dynamic::NeighbourhoodRules rules;
  rules.max_distance = 0.35;
  rules.max_distance_per_metre = 0.03;
  const CameraRoles derived(CameraRoleSettings{}, rules);
  // Where 0.03 m per metre of range overtakes the fixed 0.35 m threshold.
  CHECK(derived.pending_surface_range() == doctest::Approx(0.35 / 0.03).epsilon(1e-6));
  CHECK(roles(derived, Label::kPending, 11.0f) == "--C");
  CHECK(roles(derived, Label::kPending, 12.0f) == "S-C");

  CameraRoleSettings fixed;
  fixed.pending_surface_range = 5.0;
  const CameraRoles at5(fixed, rules);
  CHECK(roles(at5, Label::kPending, 4.9f) == "--C");
  CHECK(roles(at5, Label::kPending, 5.1f) == "S-C");

  rules.max_distance_per_metre = 0.0;  // no range-grown threshold: never sparse
  const CameraRoles never(CameraRoleSettings{}, rules);
  CHECK(roles(never, Label::kPending, 1000.0f) == "--C");
}

TEST_CASE("pending points masking patches are never surfaces") {
  CameraRoleSettings s;
  s.pending_masks_patches = true;
  const CameraRoles r(s, dlivo::dynamic::NeighbourhoodRules{});
  CHECK(roles(r, Label::kPending, 1.0f) == "-PC");
  CHECK(roles(r, Label::kPending, 50.0f) == "-PC");
}

TEST_CASE("the ablation without the dynamic patch mask makes every point a surface") {
  CameraRoleSettings s;
  s.dynamic_patch_mask = false;
  const CameraRoles r(s, dlivo::dynamic::NeighbourhoodRules{});
  for (const Label l : {Label::kStatic, Label::kDynamic, Label::kPending, Label::kDiscarded})
    CHECK(roles(r, l, 3.0f) == "S--");
}
