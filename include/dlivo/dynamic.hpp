// Dynamic point detection: short-term map, S-T normals, temporal bins, delayed queue, DBSCAN,
// spatial consistency check, mover memory and the DynamicDetector that runs them per scan.
#pragma once

#include <dlivo/dynamic/consistency.hpp>
#include <dlivo/dynamic/dbscan.hpp>
#include <dlivo/dynamic/delayed_queue.hpp>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/dynamic/detector_traits.hpp>
#include <dlivo/dynamic/labels.hpp>
#include <dlivo/dynamic/mover_memory.hpp>
#include <dlivo/dynamic/recent_voxels.hpp>
#include <dlivo/dynamic/settings.hpp>
#include <dlivo/dynamic/short_term_map.hpp>
#include <dlivo/dynamic/st_classifier.hpp>
#include <dlivo/dynamic/st_normal.hpp>
#include <dlivo/dynamic/stable_readings.hpp>
#include <dlivo/dynamic/temporal_bins.hpp>
