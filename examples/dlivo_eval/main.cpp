// dlivo_eval: scores a dlivo_run output folder against a sequence's ground truth (ATE,
// end-to-start error, label metrics, map SRR / RNR), or any trajectory pair like evo_ape -a.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "dlivo_eval/run_eval.hpp"

namespace {

using nlohmann::json;

json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

std::string fixed(double v, int decimals = 6) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

json stats_json(const dlivo::eval::ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"sse", s.sse}};
}

json ate_json(const dlivo::eval::AteResult& r, bool aligned, bool scaled) {
  json j = stats_json(r.stats);
  j["pairs"] = r.pairs.size();
  j["ref_poses"] = r.ref_poses;
  j["est_poses"] = r.est_poses;
  j["alignment"] = !aligned                  ? "none"
                   : r.aligned_by_first_pose ? "first_pose"
                   : scaled                  ? "sim3"
                                             : "se3";
  if (aligned) {
    const auto& R = r.alignment.R;
    j["rotation"] = {
        {R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
    j["translation"] = {r.alignment.t.x(), r.alignment.t.y(), r.alignment.t.z()};
    j["scale"] = r.alignment.scale;
  }
  return j;
}

void print_stats(const dlivo::eval::ErrorStats& s) {
  std::printf(
      "       max  %s\n      mean  %s\n    median  %s\n       min  %s\n      rmse  %s\n"
      "       sse  %s\n       std  %s\n",
      fixed(s.max).c_str(), fixed(s.mean).c_str(), fixed(s.median).c_str(), fixed(s.min).c_str(),
      fixed(s.rmse).c_str(), fixed(s.sse).c_str(), fixed(s.std).c_str());
}

json report_json(const dlivo_eval::RunReport& rep) {
  json j;
  j["end_to_start_m"] = rep.est_end_to_start ? number(*rep.est_end_to_start) : json(nullptr);
  if (rep.trajectory) {
    j["ate"] = ate_json(rep.trajectory->ate, true, false);
    j["gt_end_to_start_m"] = rep.trajectory->gt_end_to_start;
  } else {
    j["ate"] = nullptr;
  }
  if (rep.labels) {
    const auto& c = rep.labels->counts;
    const auto& m = rep.labels->metrics;
    j["labels"] = {{"precision", number(m.precision)},
                   {"recall", number(m.recall)},
                   {"f1", number(m.f1)},
                   {"iou", number(m.iou)},
                   {"unknown_share", number(m.unknown_share)},
                   {"unknown_share_static", number(m.unknown_share_static)},
                   {"unknown_share_dynamic", number(m.unknown_share_dynamic)},
                   {"tp", c.tp},
                   {"fp", c.fp},
                   {"fn", c.fn},
                   {"tn", c.tn},
                   {"unknown_static", c.unknown_static},
                   {"unknown_dynamic", c.unknown_dynamic},
                   {"unscored", c.unscored},
                   {"scans", c.scans},
                   {"run_scans_without_gt", rep.labels->run_only},
                   {"gt_scans_without_run", rep.labels->gt_only}};
  } else {
    j["labels"] = nullptr;
  }
  if (rep.map) {
    const auto& m = rep.map->metrics;
    j["map"] = {{"srr", number(m.srr)},
                {"rnr", number(m.rnr)},
                {"voxel_size_m", rep.map->voxel_size},
                {"grid_offset_voxels", rep.map->grid_offset},
                {"aligned", rep.map->aligned},
                {"gt_voxels", m.gt_voxels},
                {"map_voxels", m.map_voxels},
                {"gt_voxels_missed", m.gt_missed},
                {"map_voxels_unmatched", m.map_unmatched},
                {"map_points", rep.map->map_points},
                {"gt_points", rep.map->gt_points},
                {"skipped_points", m.skipped_points}};
  } else {
    j["map"] = nullptr;
  }
  if (rep.color) {
    const auto& c = *rep.color;
    j["colors"] = {
        {"mover_voxel_share", number(c.voxel_share())},
        {"mover_point_share", number(c.point_share())},
        {"colored_voxels", c.colored_voxels},
        {"mover_voxels", c.mover_voxels},
        {"colored_points", c.colored_points},
        {"mover_points", c.mover_points},
        {"unmatched_points", c.unmatched},
        {"voxel_size_m", c.voxel_size},
        {"mover_points_on_movers", c.mover_on_movers ? json(*c.mover_on_movers) : json()},
        {"mover_points_on_static", c.mover_on_static ? json(*c.mover_on_static) : json()},
        {"near_distance_m", c.near_distance}};
  } else {
    j["colors"] = nullptr;
  }
  j["notes"] = rep.notes;
  return j;
}

void print_report(const dlivo_eval::RunReport& rep) {
  std::printf("trajectory\n");
  if (rep.trajectory) {
    const auto& a = rep.trajectory->ate;
    std::printf(
        "  ATE RMSE [m]            %s   (%zu pairs; %zu estimated, %zu reference poses; "
        "%s)\n",
        fixed(a.stats.rmse).c_str(), a.pairs.size(), a.est_poses, a.ref_poses,
        a.aligned_by_first_pose ? "aligned by the first pose: positions span no plane"
                                : "SE(3) aligned");
    std::printf("  ATE mean / median / max %s / %s / %s\n", fixed(a.stats.mean).c_str(),
                fixed(a.stats.median).c_str(), fixed(a.stats.max).c_str());
  } else {
    std::printf("  ATE RMSE [m]            n/a\n");
  }
  std::printf("  end-to-start [m]        %s",
              rep.est_end_to_start ? fixed(*rep.est_end_to_start).c_str() : "n/a");
  if (rep.trajectory)
    std::printf("   (ground truth: %s)", fixed(rep.trajectory->gt_end_to_start).c_str());
  std::printf("\nlabels (dynamic = positive, on decided points)\n");
  if (rep.labels) {
    const auto& m = rep.labels->metrics;
    const auto& c = rep.labels->counts;
    std::printf("  precision / recall      %s / %s\n", fixed(m.precision, 4).c_str(),
                fixed(m.recall, 4).c_str());
    std::printf("  F1 / IoU                %s / %s\n", fixed(m.f1, 4).c_str(),
                fixed(m.iou, 4).c_str());
    std::printf("  unknown share           %s   (static %s, dynamic %s)\n",
                fixed(m.unknown_share, 4).c_str(), fixed(m.unknown_share_static, 4).c_str(),
                fixed(m.unknown_share_dynamic, 4).c_str());
    std::printf("  points                  %zu decided, %zu unknown, %zu scans\n", c.decided(),
                c.unknown_static + c.unknown_dynamic, c.scans);
  } else {
    std::printf("  n/a\n");
  }
  std::printf("map (voxel %s m)\n", rep.map ? fixed(rep.map->voxel_size, 3).c_str() : "-");
  if (rep.map) {
    const auto& m = rep.map->metrics;
    std::printf("  SRR (static lost)       %s   (%zu of %zu ground-truth voxels)\n",
                fixed(m.srr, 4).c_str(), m.gt_missed, m.gt_voxels);
    std::printf("  RNR (map not static)    %s   (%zu of %zu map voxels)%s\n",
                fixed(m.rnr, 4).c_str(), m.map_unmatched, m.map_voxels,
                rep.map->aligned ? "" : "  [unaligned]");
  } else {
    std::printf("  n/a\n");
  }
  std::printf("colours (camera-coloured map points, voxel %s m)\n",
              rep.color ? fixed(rep.color->voxel_size, 3).c_str() : "-");
  if (rep.color) {
    const auto& c = *rep.color;
    std::printf("  from a mover, voxels    %s   (%zu of %zu coloured voxels)\n",
                fixed(c.voxel_share(), 4).c_str(), c.mover_voxels, c.colored_voxels);
    std::printf(
        "  from a mover, points    %s   (%zu of %zu coloured points%s)\n",
        fixed(c.point_share(), 4).c_str(), c.mover_points, c.colored_points,
        c.unmatched ? (", " + std::to_string(c.unmatched) + " without image or pose").c_str() : "");
    if (c.mover_on_movers && c.mover_on_static)
      std::printf("  mover colours on        %zu mover returns, %zu static points (within %s m)\n",
                  *c.mover_on_movers, *c.mover_on_static, fixed(c.near_distance, 2).c_str());
  } else {
    std::printf("  n/a\n");
  }
  for (const auto& n : rep.notes) std::printf("note: %s\n", n.c_str());
}

int run_ate(int argc, char** argv) {
  CLI::App app{"dlivo_eval ate: absolute trajectory error like `evo_ape FORMAT GT EST -a`",
               "dlivo_eval ate"};
  std::string gt_path, est_path, format = "tum";
  bool as_json = false, no_align = false, correct_scale = false;
  dlivo::eval::AteSettings settings;
  app.add_option("GT", gt_path, "reference trajectory")->required();
  app.add_option("EST", est_path, "estimated trajectory (TUM format, KITTI with --format kitti)")
      ->required();
  app.add_option("--format", format,
                 "tum (default), kitti (3x4 poses, paired by index) or euroc "
                 "(GT is an EuRoC ground-truth csv, EST is TUM)")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}));
  app.add_option("--t-max-diff", settings.association.max_diff_s,
                 "largest stamp difference of a pair [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--t-offset", settings.association.offset_s, "added to the estimate's stamps [s]");
  app.add_flag("--no-align", no_align, "score without Umeyama alignment");
  app.add_flag("--correct-scale", correct_scale, "Sim(3) alignment (evo -as)");
  app.add_flag("--json", as_json, "print one JSON object");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  using dlivo::io::TrajectoryFormat;
  const TrajectoryFormat gt_format = format == "kitti"   ? TrajectoryFormat::kKitti
                                     : format == "euroc" ? TrajectoryFormat::kEuroc
                                                         : TrajectoryFormat::kTum;
  const auto gt = dlivo::io::read_trajectory(gt_path, gt_format);
  const auto est = dlivo::io::read_trajectory(est_path, gt_format == TrajectoryFormat::kKitti
                                                            ? TrajectoryFormat::kKitti
                                                            : TrajectoryFormat::kTum);
  settings.association.by_index = gt_format == TrajectoryFormat::kKitti;
  settings.align = !no_align;
  settings.correct_scale = correct_scale;
  const auto r = dlivo::eval::compute_ate(gt, est, settings);
  if (as_json) {
    std::cout << ate_json(r, settings.align, settings.correct_scale).dump(2) << "\n";
    return 0;
  }
  std::printf("APE w.r.t. translation part (m)\n(%s)\n",
              !settings.align           ? "not aligned"
              : r.aligned_by_first_pose ? "aligned by the first pose: positions span no plane"
              : correct_scale           ? "with Sim(3) Umeyama alignment"
                                        : "with SE(3) Umeyama alignment");
  std::printf("%zu pairs (%zu reference, %zu estimated poses)\n\n", r.pairs.size(), r.ref_poses,
              r.est_poses);
  print_stats(r.stats);
  return 0;
}

int run_folders(int argc, char** argv) {
  CLI::App app{
      "dlivo_eval: score a dlivo_run output folder against SEQ_DIR/gt/ "
      "(or `dlivo_eval ate GT EST ...` for a trajectory pair)",
      "dlivo_eval"};
  std::string run_dir, seq_dir;
  bool as_json = false;
  dlivo::eval::VoxelMetricsSettings voxel;
  app.add_option("RUN_DIR", run_dir,
                 "dlivo_run output: trajectory.tum, labels/<stamp>.bin, static_map.ply")
      ->required();
  app.add_option("SEQ_DIR", seq_dir,
                 "sequence folder with gt/ (trajectory.tum, labels/, static_points.pcd)")
      ->required();
  app.add_option("--voxel", voxel.voxel_size, "voxel size of SRR / RNR [m] (default 0.1)")
      ->check(CLI::PositiveNumber);
  app.add_option(
      "--grid-offset", voxel.grid_offset,
      "shift of the voxel grid [voxels] (default 0; 0.25 for noiseless references with planes "
      "at round coordinates)");
  app.add_flag("--json", as_json, "print one JSON object");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const auto rep = dlivo_eval::evaluate_run(run_dir, seq_dir, voxel);
  if (as_json) {
    std::cout << report_json(rep).dump(2) << "\n";
  } else {
    print_report(rep);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::string(argv[1]) == "ate") return run_ate(argc - 1, argv + 1);
    return run_folders(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dlivo_eval: error: %s\n", e.what());
    return 1;
  }
}
