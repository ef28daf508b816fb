// The tools end to end under faults: dlivo_sim --fault writes a faulty sequence folder, and
// dlivo_run survives it, names each fault on stderr and counts it in summary.json.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <dlivo/io/csv.hpp>

#include "tool_run.hpp"

namespace fs = std::filesystem;

TEST_CASE("faults: dlivo_sim --fault writes the faults and dlivo_run names them") {
  const fs::path bin(DLIVO_BIN_DIR);
  std::error_code ec;
  if (!fs::is_regular_file(bin / "dlivo_sim", ec) || !fs::is_regular_file(bin / "dlivo_run", ec)) {
    MESSAGE("dlivo_sim / dlivo_run not built: skipping");
    return;
  }
  const fs::path dir =
      fs::temp_directory_path() / ("dlivo_faults_tools_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const fs::path seq = dir / "seq", out = dir / "out";
  const dlivo_test::ToolRun sim =
      dlivo_test::run_tool(bin / "dlivo_sim",
                           "--seconds 5 --no-camera --seed 4 --fault lidar-dropout:1.95:2.95 "
                           "--fault nan-points:3.5:4 --fault imu-gap:4.2:4.5 --fault "
                           "empty-scans:1.45:1.65 --out '" +
                               seq.string() + "'");
  REQUIRE_MESSAGE(sim.status == 0, sim.output);
  // 50 scans of 0.1 s, the 10 starting at 2.0 ... 2.9 s dropped.
  CHECK(dlivo::io::read_file_index(seq / "lidar0" / "data.csv").size() == 40);

  const dlivo_test::ToolRun run = dlivo_test::run_tool(
      bin / "dlivo_run", "'" + seq.string() + "' --out '" + out.string() + "' -q");
  CHECK_MESSAGE(run.status == 0, run.output);
  CHECK(run.output.find("warning: 1 LiDAR dropouts (longest 1.0") != std::string::npos);
  CHECK(run.output.find("non-finite points were skipped") != std::string::npos);  // the reader
  CHECK(run.output.find("IMU gaps (longest 0.30") != std::string::npos);
  CHECK(run.output.find("2 empty scans") != std::string::npos);
  std::ifstream js(out / "summary.json");
  REQUIRE(js.good());
  const nlohmann::json j = nlohmann::json::parse(js);
  CHECK(j["scans"].get<int>() == 40);
  CHECK(j["scans_with_pose"].get<int>() == 40);
  CHECK(j["health"]["lidar_gaps"].get<int>() == 1);
  CHECK(j["health"]["imu_gaps"].get<int>() == 1);
  CHECK(j["health"]["empty_scans"].get<int>() == 2);
  CHECK(j["health"]["restarts"].get<int>() == 0);
  CHECK(j["health"]["peak_rss_mib"].get<double>() > 0.0);
  MESSAGE("dlivo_run warnings:\n" << run.output);
  fs::remove_all(dir, ec);
}
