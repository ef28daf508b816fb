// The dlivo_eval tool end to end: a synthetic run folder with known answers, missing parts as
// n/a, the ate subcommand on a real pair, and non-zero exits with clear errors on bad input.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <dlivo/io.hpp>
#include <dlivo/io/calib_yaml.hpp>
#include <dlivo/io/png.hpp>

#include "io/io_test_util.hpp"
#include "tool_run.hpp"

namespace fs = std::filesystem;

namespace {
std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

/// A sequence gt/ and a run whose estimate is the ground truth seen from another frame.
void make_folders(const fs::path& seq, const fs::path& run_dir, const Eigen::Isometry3d& T_gt_est) {
  fs::create_directories(seq / "gt/labels");
  fs::create_directories(run_dir / "labels");
  std::vector<dlivo::StampedPose> gt, est;
  for (int i = 0; i <= 40; ++i) {
    dlivo::StampedPose p;
    p.stamp_ns = 1700000000100000000 + i * 100000000LL;
    const double a = 2 * M_PI * i / 40.0;  // a closed loop: ends where it starts
    p.p = Eigen::Vector3d(3 * std::cos(a), 2 * std::sin(a), 0.1 * std::sin(2 * a));
    gt.push_back(p);
    dlivo::StampedPose e = p;
    e.p = T_gt_est.inverse() * p.p;
    e.q = Eigen::Quaterniond(T_gt_est.inverse().linear() * p.q.toRotationMatrix());
    if (i == 40) e.p += Eigen::Vector3d(0.3, 0.4, 0);  // 0.5 m of drift at the end
    est.push_back(e);
  }
  dlivo::io::write_tum(seq / "gt/trajectory.tum", gt);
  dlivo::io::write_tum(run_dir / "trajectory.tum", est);
  // Scan 1: 2 TP, 1 FN, 1 FP, 3 TN, 1 unknown static. Scan 2 has no run labels; scan 3 no GT.
  dlivo::io::write_labels(seq / "gt/labels/1.bin", {1, 1, 1, 0, 0, 0, 0, 0});
  dlivo::io::write_labels(run_dir / "labels/1.bin", {1, 1, 0, 1, 0, 0, 0, 2});
  dlivo::io::write_labels(seq / "gt/labels/2.bin", {0});
  dlivo::io::write_labels(run_dir / "labels/3.bin", {0, 0});
  // Static cloud: 10 voxels along x; the map holds 8 of them (in the estimator frame) + 2
  // voxels of residue.
  std::vector<Eigen::Vector3f> gt_pts;
  dlivo::io::PlyCloud map;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d c(0.1 * i + 0.075, 0.075, 0.075);  // mid-voxel on the default grid
    gt_pts.push_back(c.cast<float>());
    if (i < 8) map.points.push_back((T_gt_est.inverse() * c).cast<float>());
  }
  map.points.push_back((T_gt_est.inverse() * Eigen::Vector3d(5.075, 5.075, 0.075)).cast<float>());
  map.points.push_back((T_gt_est.inverse() * Eigen::Vector3d(6.075, 5.075, 0.075)).cast<float>());
  dlivo::io::write_pcd_xyz(seq / "gt/static_points.pcd", gt_pts);
  dlivo::io::write_ply(run_dir / "static_map.ply", map);
}
}  // namespace

TEST_CASE("dlivo_eval scores a run folder with known answers") {
  const fs::path exe = dlivo_test::built_tool("dlivo_eval");
  if (exe.empty()) return;
  dlivo_test::TempDir dir("tool");
  // The alignment error from the drifted end pose stays far below the 0.05 m to the faces.
  const Eigen::Isometry3d T =
      Eigen::Translation3d(1, 2, 0.5) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  make_folders(dir / "seq", dir / "run", T);
  const dlivo_test::ToolRun r =
      dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq") + " --json");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const auto j = nlohmann::json::parse(r.output);
  // One displaced end pose out of 41: the alignment spreads it; the RMSE stays below
  // 0.5 / sqrt(41) = 0.078 m and far above zero.
  CHECK(j["ate"]["pairs"] == 41);
  CHECK(j["ate"]["rmse"].get<double>() > 0.03);
  CHECK(j["ate"]["rmse"].get<double>() < 0.078);
  CHECK(j["end_to_start_m"].get<double>() == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(j["gt_end_to_start_m"].get<double>() < 1e-6);
  CHECK(j["labels"]["tp"] == 2);
  CHECK(j["labels"]["fn"] == 1);
  CHECK(j["labels"]["fp"] == 1);
  CHECK(j["labels"]["tn"] == 3);
  CHECK(j["labels"]["unknown_static"] == 1);
  CHECK(j["labels"]["precision"].get<double>() == doctest::Approx(2.0 / 3.0));
  CHECK(j["labels"]["run_scans_without_gt"] == 1);
  CHECK(j["labels"]["gt_scans_without_run"] == 1);
  CHECK(j["map"]["aligned"] == true);
  CHECK(j["map"]["gt_voxels"] == 10);
  CHECK(j["map"]["srr"].get<double>() == doctest::Approx(0.2));
  CHECK(j["map"]["rnr"].get<double>() == doctest::Approx(0.2));

  const dlivo_test::ToolRun text = dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq"));
  CHECK(text.status == 0);
  CHECK(text.output.find("ATE RMSE [m]") != std::string::npos);
  CHECK(text.output.find("SRR") != std::string::npos);
}

TEST_CASE("dlivo_eval scores where the map's camera colours came from") {
  const fs::path exe = dlivo_test::built_tool("dlivo_eval");
  if (exe.empty()) return;
  dlivo_test::TempDir dir("tool_colors");
  const fs::path seq = dir / "seq", run_dir = dir / "run";
  fs::create_directories(seq / "gt/cam0_instances");
  fs::create_directories(run_dir);
  // A 64 x 48 camera looking along the body z axis; the body moves 1 m along x per image.
  dlivo::Calibration calib;
  dlivo::CameraCalibration cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 50;
  cam.cx = 32;
  cam.cy = 24;
  calib.camera = cam;
  dlivo::io::write_calibration(seq / "calib.yaml", calib);
  const dlivo::TimeNs s0 = 1700000000100000000;
  std::vector<dlivo::StampedPose> est;
  for (int i = 0; i < 3; ++i) {
    dlivo::StampedPose p;
    p.stamp_ns = s0 + i * 100000000LL;
    p.p = Eigen::Vector3d(i, 0, 0);
    est.push_back(p);
  }
  dlivo::io::write_tum(run_dir / "trajectory.tum", est);
  // Instance images of the first two stamps (none of the third): a mover fills columns >= 40.
  for (int i = 0; i < 2; ++i) {
    dlivo::Image inst;
    inst.stamp_ns = est[static_cast<std::size_t>(i)].stamp_ns;
    inst.width = 64;
    inst.height = 48;
    inst.channels = 1;
    inst.data.assign(64 * 48, 0);
    for (int y = 0; y < 48; ++y)
      for (int x = 40; x < 64; ++x) inst.data[static_cast<std::size_t>(y * 64 + x)] = 3;
    dlivo::io::write_png(seq / "gt/cam0_instances" / (std::to_string(inst.stamp_ns) + ".png"),
                         inst);
  }
  // Points at 5 m depth: u = 32 + 10 x (x in metres to the right of the camera).
  dlivo::io::PlyCloud map;
  auto add = [&](int pose, double x, double z, double time) {
    map.points.push_back(
        Eigen::Vector3f(static_cast<float>(pose + x), 0.0f, static_cast<float>(z)));
    map.colors.push_back({10, 20, 30});
    map.color_times.push_back(time);
  };
  const double t0 = dlivo::ns_to_s(s0), t1 = dlivo::ns_to_s(s0 + 100000000LL),
               t2 = dlivo::ns_to_s(s0 + 200000000LL);
  add(0, 0.0, 5, t0);   // u = 32: static
  add(0, 1.0, 5, t0);   // u = 42: the mover
  add(0, 1.02, 5, t0);  // u = 42.2, in the voxel of the last one: the mover
  add(1, 0.7, 5, t1);   // u = 39: its right neighbour shows the mover
  add(1, 0.6, 5, t1);   // u = 38: static
  add(0, 0.0, -5, t0);  // behind the camera: coloured, not from a mover
  add(2, 0.0, 5, t2);   // no instance image at t2: not scored
  add(0, 1.0, 5, 0.0);  // the intensity gray: not a camera colour
  dlivo::io::write_ply(run_dir / "static_map.ply", map);

  const dlivo_test::ToolRun r = dlivo_test::run_tool(exe, q(run_dir) + " " + q(seq) + " --json");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const auto j = nlohmann::json::parse(r.output);
  CHECK(j["map"] == nullptr);  // no gt/static_points.pcd: the colours are scored anyway
  CHECK(j["colors"]["colored_points"] == 6);
  CHECK(j["colors"]["mover_points"] == 3);
  CHECK(j["colors"]["unmatched_points"] == 1);
  CHECK(j["colors"]["colored_voxels"] == 5);
  CHECK(j["colors"]["mover_voxels"] == 2);
  CHECK(j["colors"]["mover_point_share"].get<double>() == doctest::Approx(0.5));
  CHECK(j["colors"]["mover_voxel_share"].get<double>() == doctest::Approx(0.4));
  CHECK(j["colors"]["mover_points_on_movers"] == nullptr);  // needs the ground-truth clouds

  // With the ground truth's clouds and trajectory: the mover colours of (1, 0, 5) and
  // (1.02, 0, 5) sit on a mover's returns, the one of (1.7, 0, 5) on static structure.
  dlivo::io::write_tum(seq / "gt/trajectory.tum", est);
  dlivo::io::write_pcd_xyz(seq / "gt/static_points.pcd",
                           {map.points[0], map.points[3], map.points[4]});
  dlivo::io::write_pcd_xyz(seq / "gt/dynamic_points.pcd",
                           {map.points[1], Eigen::Vector3f(1.0f, 0.0f, 5.01f)});
  const dlivo_test::ToolRun located =
      dlivo_test::run_tool(exe, q(run_dir) + " " + q(seq) + " --json");
  REQUIRE_MESSAGE(located.status == 0, located.output);
  const auto jl = nlohmann::json::parse(located.output);
  CHECK(jl["colors"]["mover_points"] == 3);
  CHECK(jl["colors"]["mover_points_on_movers"] == 2);
  CHECK(jl["colors"]["mover_points_on_static"] == 1);
  fs::remove(seq / "gt/static_points.pcd");

  // A map without colour times (an older run, another tool's PLY): n/a with the reason.
  map.color_times.clear();
  dlivo::io::write_ply(run_dir / "static_map.ply", map);
  const dlivo_test::ToolRun old = dlivo_test::run_tool(exe, q(run_dir) + " " + q(seq));
  CHECK(old.status == 0);
  CHECK(old.output.find("colours: n/a (static_map.ply has no color_time property)") !=
        std::string::npos);
}

TEST_CASE("dlivo_eval reports missing parts as n/a") {
  const fs::path exe = dlivo_test::built_tool("dlivo_eval");
  if (exe.empty()) return;
  dlivo_test::TempDir dir("tool_na");
  make_folders(dir / "seq", dir / "run", Eigen::Isometry3d::Identity());
  fs::remove(dir / "run/static_map.ply");
  fs::remove_all(dir / "seq/gt/labels");
  const dlivo_test::ToolRun r =
      dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq") + " --json");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const auto j = nlohmann::json::parse(r.output);
  CHECK(j["map"].is_null());
  CHECK(j["labels"].is_null());
  CHECK(j["ate"]["pairs"] == 41);
  CHECK(j["notes"].size() == 2);
  fs::remove(dir / "seq/gt/trajectory.tum");
  const dlivo_test::ToolRun t = dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq"));
  CHECK(t.status == 0);
  CHECK(t.output.find("ATE RMSE [m]            n/a") != std::string::npos);
  CHECK(t.output.find("end-to-start [m]        0.5") != std::string::npos);
}

TEST_CASE("dlivo_eval ate scores a real pair like evo_ape -a") {
  const fs::path exe = dlivo_test::built_tool("dlivo_eval");
  if (exe.empty()) return;
  const auto root = dlivo_test::shared_data();
  if (root.empty()) return;
  const fs::path d = root / "trajectories";
  const dlivo_test::ToolRun r =
      dlivo_test::run_tool(exe, "ate " + q(d / "V102_groundtruth.csv") + " " + q(d / "V102.txt") +
                                    " --format euroc --json");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const auto j = nlohmann::json::parse(r.output);
  CHECK(j["pairs"] == 798);
  CHECK(std::abs(j["rmse"].get<double>() - 0.091727115) < 1e-5);  // evo_reference.py
  const dlivo_test::ToolRun k = dlivo_test::run_tool(
      exe, "ate " + q(d / "KITTI_00_gt.txt") + " " + q(d / "KITTI_00_ORB.txt") + " --format kitti");
  CHECK(k.status == 0);
  CHECK(k.output.find("rmse  1.30345") != std::string::npos);
}

TEST_CASE("dlivo_eval fails clearly on bad input") {
  const fs::path exe = dlivo_test::built_tool("dlivo_eval");
  if (exe.empty()) return;
  dlivo_test::TempDir dir("tool_bad");
  make_folders(dir / "seq", dir / "run", Eigen::Isometry3d::Identity());
  dlivo_test::ToolRun r = dlivo_test::run_tool(exe, q(dir / "nothing") + " " + q(dir / "seq"));
  CHECK(r.status != 0);
  CHECK(r.output.find("run folder not found") != std::string::npos);
  dlivo_test::write_text(dir / "run/trajectory.tum", "1 2 3\n");
  r = dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq"));
  CHECK(r.status != 0);
  CHECK(r.output.find("trajectory.tum: line 1") != std::string::npos);
  r = dlivo_test::run_tool(exe, "ate " + q(dir / "seq/gt/trajectory.tum"));
  CHECK(r.status != 0);
  r = dlivo_test::run_tool(exe, "ate " + q(dir / "seq/gt/trajectory.tum") + " " +
                                    q(dir / "seq/gt/trajectory.tum") + " --format bogus");
  CHECK(r.status != 0);
  r = dlivo_test::run_tool(exe, q(dir / "run") + " " + q(dir / "seq") + " --voxel -1");
  CHECK(r.status != 0);
}
