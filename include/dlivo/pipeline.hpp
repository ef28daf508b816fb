// The composed system: Pipeline<LidarTraits, CameraTraits> and its settings and results.
#pragma once

#include <dlivo/pipeline/camera_branch.hpp>
#include <dlivo/pipeline/feed_order.hpp>
#include <dlivo/pipeline/frame_result.hpp>
#include <dlivo/pipeline/known_poses.hpp>
#include <dlivo/pipeline/pipeline.hpp>
#include <dlivo/pipeline/settings.hpp>
#include <dlivo/pipeline/stage_timing.hpp>
#include <dlivo/pipeline/stream.hpp>
