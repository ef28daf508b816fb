// The dlivo_sim tool end to end: the folder it writes reads back through the io readers with
// consistent ground truth, and bad options fail with a message.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <unordered_set>
#include <vector>

#include <dlivo/core/voxel_key.hpp>
#include <dlivo/io/image.hpp>
#include <dlivo/io/labels.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/io/sequence.hpp>
#include <dlivo/io/tum.hpp>
#include <dlivo/sim/generator.hpp>

#include "tool_run.hpp"

namespace fs = std::filesystem;

namespace {
std::vector<std::uint8_t> raw_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("dlivo_sim writes a sequence folder that reads back with consistent ground truth") {
  const fs::path exe = dlivo_test::built_tool("dlivo_sim");
  if (exe.empty()) return;
  const fs::path out = fs::temp_directory_path() / "dlivo_test_sim_office";
  fs::remove_all(out);
  const dlivo_test::ToolRun r =
      dlivo_test::run_tool(exe,
                           "--scene office --lidar avia --motion walk --seconds 1.0 --seed 7 "
                           "--crowd --out '" +
                               out.string() + "'");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(r.output.find("dlivo_sim: office/avia/walk") != std::string::npos);
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);  // one summary line

  dlivo::io::SequenceReader seq(out);
  REQUIRE(seq.num_scans() == 10u);
  REQUIRE(seq.num_images() == 10u);
  CHECK(seq.imu().size() == 201u);
  CHECK(seq.calibration().lidar.model == "avia");
  const auto gt = dlivo::io::read_tum(out / "gt" / "trajectory.tum");
  const auto gt_imu = dlivo::io::read_tum(out / "gt" / "trajectory_imu.tum");
  REQUIRE(gt.size() == 10u);
  CHECK(gt_imu.size() == 201u);
  // The same spec in memory gives the same scans, labels and poses as the files.
  dlivo::sim::SequenceSpec spec;
  spec.lidar = "avia";
  spec.seconds = 1.0;
  spec.seed = 7;
  spec.crowd = true;
  dlivo::sim::Generator gen(spec);
  dlivo::sim::SimScan mem;
  int movers_in_view = 0;
  for (std::size_t k = 0; k < seq.num_scans(); k += 3) {
    const dlivo::LidarScan scan = seq.load_scan(k);
    gen.scan(static_cast<int>(k), mem);
    CHECK(seq.lidar_index()[k].stamp_ns == mem.scan.start_ns);
    REQUIRE(scan.points.size() == mem.scan.points.size());
    for (std::size_t i = 0; i < scan.points.size(); i += 101) {
      CHECK(scan.points[i].p == mem.scan.points[i].p);
      CHECK(scan.points[i].t == doctest::Approx(mem.scan.points[i].t).epsilon(1e-6));
    }
    const std::string name = std::to_string(mem.scan.start_ns) + ".bin";
    CHECK(dlivo::io::read_labels(out / "gt" / "labels" / name) == mem.labels);
    CHECK(raw_bytes(out / "gt" / "instances" / name) == mem.instances);
    CHECK(gt[k].stamp_ns == mem.scan.end_ns);
    CHECK((gt[k].p - gen.pose_at(mem.scan.end_ns).p).norm() < 1e-8);  // TUM prints 9 decimals
    // The camera's instance image of the scan: what each pixel shows, as rendered.
    dlivo::Image image;
    std::vector<std::uint8_t> pixel_instances;
    gen.image(static_cast<int>(k), image, &pixel_instances);
    const dlivo::Image inst = dlivo::io::read_image(out / "gt" / "cam0_instances" /
                                                    (std::to_string(image.stamp_ns) + ".png"));
    CHECK(inst.channels == 1);
    CHECK(inst.width == image.width);
    CHECK(inst.data == pixel_instances);
    movers_in_view += std::count_if(pixel_instances.begin(), pixel_instances.end(),
                                    [](std::uint8_t v) { return v != 0; }) > 0;
  }
  CHECK(movers_in_view > 0);  // the crowd is in view: the images are not all zero
  // Ground-truth clouds: one point per 1 cm voxel; the clean static points lie on static
  // surfaces, the measured ones within the range noise of them.
  const auto clean = dlivo::io::read_pcd_xyz(out / "gt" / "static_points_clean.pcd");
  std::unordered_set<dlivo::VoxelKey, dlivo::VoxelKeyHash> keys;
  for (const auto& p : clean) keys.insert(dlivo::voxel_key(p, 100.0));
  CHECK(keys.size() == clean.size());
  for (std::size_t i = 0; i < clean.size(); i += 997)
    CHECK(gen.world().scene.surface_distance(clean[i].cast<double>()) < 1e-5);
  const auto measured = dlivo::io::read_pcd_xyz(out / "gt" / "static_points.pcd");
  REQUIRE(!measured.empty());
  std::size_t within_noise = 0, checked = 0;
  for (std::size_t i = 0; i < measured.size(); i += 97, ++checked)
    within_noise +=
        gen.world().scene.surface_distance(measured[i].cast<double>()) < 4.0 * gen.range_noise();
  CHECK(static_cast<double>(within_noise) > 0.99 * static_cast<double>(checked));
  CHECK(!dlivo::io::read_pcd_xyz(out / "gt" / "dynamic_points.pcd").empty());
  std::ifstream js(out / "gt" / "scene.json");
  const auto j = nlohmann::json::parse(js);
  CHECK(j["t0_ns"].get<long long>() == 1700000000000000000LL);
  CHECK(j["n_scans"].get<int>() == 10);
  CHECK(j["primitives"].size() == gen.world().scene.primitives().size());
  CHECK(j["movers"].size() == gen.world().movers.size());
  CHECK(fs::exists(out / "gt" / "imu_clean.csv"));
  CHECK(fs::exists(out / "gt" / "imu_states.csv"));
  fs::remove_all(out);
}

TEST_CASE("dlivo_sim rejects bad options with a message and a non-zero exit") {
  const fs::path exe = dlivo_test::built_tool("dlivo_sim");
  if (exe.empty()) return;
  const fs::path out = fs::temp_directory_path() / "dlivo_test_sim_bad";
  dlivo_test::ToolRun r = dlivo_test::run_tool(exe, "--scene moon --out '" + out.string() + "'");
  CHECK(r.status != 0);
  CHECK(r.output.find("moon") != std::string::npos);
  r = dlivo_test::run_tool(exe, "--scene office --motion drive --out '" + out.string() + "'");
  CHECK(r.status != 0);
  CHECK(r.output.find("street") != std::string::npos);
  r = dlivo_test::run_tool(exe, "--seconds 1");
  CHECK(r.status != 0);  // --out is required
  fs::remove_all(out);
}
