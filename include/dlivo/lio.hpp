// LiDAR-inertial update: point-to-plane residuals against the static map, and the estimator.
#pragma once

#include <dlivo/lio/estimator.hpp>
#include <dlivo/lio/health.hpp>
#include <dlivo/lio/point_to_plane.hpp>
