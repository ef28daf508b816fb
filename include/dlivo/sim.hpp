// Synthetic sequences: scenes, movers, LiDAR patterns, IMU and camera synthesis.
#pragma once

#include <dlivo/sim/actors.hpp>
#include <dlivo/sim/bvh.hpp>
#include <dlivo/sim/camera_render.hpp>
#include <dlivo/sim/faults.hpp>
#include <dlivo/sim/generator.hpp>
#include <dlivo/sim/hit.hpp>
#include <dlivo/sim/imu_synthesis.hpp>
#include <dlivo/sim/lidar_pattern.hpp>
#include <dlivo/sim/movers.hpp>
#include <dlivo/sim/point_union.hpp>
#include <dlivo/sim/primitives.hpp>
#include <dlivo/sim/random.hpp>
#include <dlivo/sim/scene.hpp>
#include <dlivo/sim/scenes.hpp>
#include <dlivo/sim/texture.hpp>
#include <dlivo/sim/trajectory.hpp>
#include <dlivo/sim/world.hpp>
