// dlivo_run's label files take the late labels: a map point that later scans see through turns
// dynamic in its own scan's file, and a dynamic point that later scans see again in place
// turns static, both written up to two seconds after that scan.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tool_run.hpp"

namespace {

namespace fs = std::filesystem;

nlohmann::json read_json_file(const fs::path& path) {
  std::ifstream f(path);
  REQUIRE_MESSAGE(f.good(), path.string());
  return nlohmann::json::parse(f);
}

}  // namespace

TEST_CASE("dlivo_run: points seen through later are relabelled dynamic in the label files") {
  const fs::path bin(DLIVO_BIN_DIR);
  std::error_code ec;
  for (const char* tool : {"dlivo_sim", "dlivo_run", "dlivo_eval"})
    if (dlivo_test::built_tool(tool).empty()) return;
  const fs::path dir = fs::temp_directory_path() / ("dlivo_run_labels_" + std::to_string(getpid()));
  fs::remove_all(dir, ec);
  const fs::path seq = dir / "seq";
  const dlivo_test::ToolRun sim = dlivo_test::run_tool(
      bin / "dlivo_sim", "--scene office --motion fixed --seconds 4 --seed 2 --no-camera --out '" +
                             seq.string() + "'");
  REQUIRE_MESSAGE(sim.status == 0, sim.output);

  // The same run with and without the visibility filter (both without the seen-again test):
  // the detector's labels are the same, so the filter's relabelling is the whole difference
  // between the two label folders. Then the default run adds the seen-again relabelling.
  struct Scored {
    nlohmann::json summary, labels;
  };
  auto run_and_score = [&](const std::string& name, const std::string& flags) {
    const fs::path out = dir / name;
    const dlivo_test::ToolRun run =
        dlivo_test::run_tool(bin / "dlivo_run", "'" + seq.string() + "' --poses '" +
                                                    (seq / "gt" / "trajectory_imu.tum").string() +
                                                    "' --out '" + out.string() + "' -q " + flags);
    REQUIRE_MESSAGE(run.status == 0, run.output);
    const dlivo_test::ToolRun eval = dlivo_test::run_tool(
        bin / "dlivo_eval", "'" + out.string() + "' '" + seq.string() + "' --json");
    REQUIRE_MESSAGE(eval.status == 0, eval.output);
    return Scored{read_json_file(out / "summary.json"),
                  nlohmann::json::parse(eval.output)["labels"]};
  };
  const Scored with = run_and_score("with", "--no-seen-again");
  const Scored without = run_and_score("without", "--no-visibility");
  const Scored both = run_and_score("both", "");

  const auto seen_through = with.summary["map_points_seen_through"].get<long>();
  MESSAGE("fixed office 4 s: " << seen_through << " map points seen through; true positives "
                               << without.labels["tp"] << " -> " << with.labels["tp"] << ", recall "
                               << without.labels["recall"] << " -> " << with.labels["recall"]);
  REQUIRE(seen_through > 100);
  CHECK(without.summary["map_points_seen_through"].get<long>() == 0);
  CHECK(with.summary["dynamic_points"].get<long>() ==
        without.summary["dynamic_points"].get<long>() + seen_through);
  // Every relabelled point reached its scan's file (none fell out of the window of open
  // files), and they are the movers the detector missed.
  const long tp_gain = with.labels["tp"].get<long>() - without.labels["tp"].get<long>();
  const long fp_gain = with.labels["fp"].get<long>() - without.labels["fp"].get<long>();
  CHECK(tp_gain + fp_gain == seen_through);
  CHECK(tp_gain >= 0.9 * static_cast<double>(seen_through));
  CHECK(with.labels["recall"].get<double>() > without.labels["recall"].get<double>());

  // Seen again in place: dynamic points turn static, mostly structure the detector mistook.
  const auto seen_again = both.summary["dynamic_points_seen_again"].get<long>();
  const long tp_loss = with.labels["tp"].get<long>() - both.labels["tp"].get<long>();
  const long fp_loss = with.labels["fp"].get<long>() - both.labels["fp"].get<long>();
  MESSAGE("fixed office 4 s: " << seen_again << " dynamic points seen again; false positives "
                               << with.labels["fp"] << " -> " << both.labels["fp"] << ", F1 "
                               << with.labels["f1"] << " -> " << both.labels["f1"]);
  REQUIRE(seen_again > 100);
  CHECK(with.summary["dynamic_points_seen_again"].get<long>() == 0);
  CHECK(without.summary["dynamic_points_seen_again"].get<long>() == 0);
  CHECK(both.summary["dynamic_points"].get<long>() ==
        with.summary["dynamic_points"].get<long>() - seen_again);
  CHECK(both.summary["map_points_seen_through"].get<long>() == seen_through);
  CHECK(tp_loss + fp_loss == seen_again);
  CHECK(fp_loss >= 0.75 * static_cast<double>(seen_again));
  CHECK(both.labels["f1"].get<double>() > with.labels["f1"].get<double>());
  fs::remove_all(dir, ec);
}
