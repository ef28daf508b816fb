// Evaluation: ATE with Umeyama alignment (evo conventions), voxel SRR / RNR, label precision
// and recall.
#pragma once

#include <dlivo/eval/associate.hpp>
#include <dlivo/eval/ate.hpp>
#include <dlivo/eval/label_metrics.hpp>
#include <dlivo/eval/pose_alignment.hpp>
#include <dlivo/eval/umeyama.hpp>
#include <dlivo/eval/voxel_metrics.hpp>
