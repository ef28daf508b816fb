// dlivo_run killed mid-run: after SIGKILL every output line and label file on disk is whole
// (the trajectory parses, each label file matches its scan's point count); after SIGTERM or
// SIGINT the run finishes its frame, closes valid files and says it was interrupted.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <dlivo/io/csv.hpp>
#include <dlivo/io/labels.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/io/ply.hpp>

#include "tool_run.hpp"

namespace fs = std::filesystem;

namespace {

/// A scratch folder of this process, removed at the end of the test.
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / (name + "_" + std::to_string(getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

/// Starts `exe args...` with stdout and stderr to `log`; returns its pid.
pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::FILE* f = std::fopen(log.c_str(), "w");
    if (f != nullptr) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> argv;
    std::string exe_s = exe.string();
    argv.push_back(exe_s.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe_s.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid, int* signal_number = nullptr) {
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  if (signal_number != nullptr) *signal_number = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

/// Waits until `file` has at least `lines` lines or the process ended; false on timeout.
bool wait_for_lines(pid_t pid, const fs::path& file, std::size_t lines, double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
         timeout_s) {
    if (line_count(file) >= lines) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;  // ended early
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Every trajectory line is whole: 8 finite numbers, a unit quaternion, increasing stamps,
/// and the file ends with a newline. Returns the stamps.
std::vector<long long> check_trajectory(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  REQUIRE(!text.empty());
  CHECK(text.back() == '\n');
  std::istringstream lines(text);
  std::string line;
  std::vector<long long> stamps;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double v[8];
    int n = 0;
    while (n < 8 && ls >> v[n]) ++n;
    REQUIRE_MESSAGE(n == 8, "trajectory line '" << line << "'");
    std::string rest;
    const bool trailing = static_cast<bool>(ls >> rest);
    CHECK_FALSE(trailing);
    for (double x : v) CHECK(std::isfinite(x));
    const double qn = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
    CHECK(qn == doctest::Approx(1.0).epsilon(1e-6));
    const auto stamp = static_cast<long long>(std::llround(v[0] * 1e9));
    if (!stamps.empty()) CHECK(stamp > stamps.back());
    stamps.push_back(stamp);
  }
  return stamps;
}

/// Every label file present is whole and has one label per point of its scan; returns how
/// many there are.
std::size_t check_labels(const fs::path& out, const fs::path& seq) {
  std::map<long long, std::string> scan_file;
  for (const auto& e : dlivo::io::read_file_index(seq / "lidar0" / "data.csv"))
    scan_file[static_cast<long long>(e.stamp_ns)] = e.filename;
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(out / "labels")) {
    const fs::path p = entry.path();
    if (p.extension() != ".bin") continue;  // a write in progress is a .tmp sibling
    const long long stamp = std::stoll(p.stem().string());
    REQUIRE(scan_file.count(stamp) == 1);
    const dlivo::LidarScan scan =
        dlivo::io::read_pcd_scan(seq / "lidar0" / "data" / scan_file[stamp], stamp, stamp);
    const std::vector<std::uint8_t> labels = dlivo::io::read_labels(p);
    CHECK_MESSAGE(labels.size() == scan.points.size(), p.filename().string());
    ++files;
  }
  return files;
}

/// A generated sequence for the kill tests (OS1-32 office walk, no camera): long enough that
/// the run is still going when the signal comes.
bool make_sequence(const fs::path& sim, const fs::path& seq) {
  const fs::path log = seq.parent_path() / "sim.log";
  const pid_t pid = spawn(sim,
                          {"--scene", "office", "--lidar", "os1-32", "--motion", "walk",
                           "--seconds", "12", "--no-camera", "--seed", "2", "--out", seq.string()},
                          log);
  return wait_exit(pid) == 0;
}

}  // namespace

TEST_CASE("faults: after SIGKILL the trajectory and labels on disk are whole") {
  const fs::path sim = dlivo_test::built_tool("dlivo_sim"),
                 run = dlivo_test::built_tool("dlivo_run");
  if (sim.empty() || run.empty()) {
    MESSAGE("dlivo_sim / dlivo_run not built: skipping");
    return;
  }
  Scratch scratch("dlivo_faults_kill");
  const fs::path seq = scratch.dir / "seq", out = scratch.dir / "out";
  REQUIRE(make_sequence(sim, seq));
  // Two kills at different points of the run, so the kill lands at different places of a
  // frame (reading, processing, writing).
  for (const std::size_t after : {8u, 23u}) {
    CAPTURE(after);
    fs::remove_all(out);
    const pid_t pid = spawn(run, {seq.string(), "--out", out.string(), "-q"}, scratch.dir / "log");
    const bool reached = wait_for_lines(pid, out / "trajectory.tum", after, 300.0);
    REQUIRE_MESSAGE(reached, "dlivo_run ended or stalled before " << after << " poses");
    REQUIRE(kill(pid, SIGKILL) == 0);
    int sig = 0;
    wait_exit(pid, &sig);
    CHECK(sig == SIGKILL);
    const std::vector<long long> stamps = check_trajectory(out / "trajectory.tum");
    const std::size_t labels = check_labels(out, seq);
    MESSAGE("killed after " << stamps.size() << " poses, " << labels << " label files");
    CHECK(stamps.size() >= after);
    // The pose of a frame is written before its labels: at most the frame in progress differs.
    CHECK(labels + 1 >= stamps.size());
    CHECK(labels <= stamps.size() + 1);
    CHECK_FALSE(fs::exists(out / "summary.json"));  // no chance to finish: nothing pretends it did
  }
}

TEST_CASE("faults: SIGTERM and SIGINT end the run cleanly with valid files") {
  const fs::path sim = dlivo_test::built_tool("dlivo_sim"),
                 run = dlivo_test::built_tool("dlivo_run");
  if (sim.empty() || run.empty()) {
    MESSAGE("dlivo_sim / dlivo_run not built: skipping");
    return;
  }
  Scratch scratch("dlivo_faults_term");
  const fs::path seq = scratch.dir / "seq", out = scratch.dir / "out";
  REQUIRE(make_sequence(sim, seq));
  for (const int sig : {SIGTERM, SIGINT}) {
    CAPTURE(sig);
    fs::remove_all(out);
    const pid_t pid = spawn(run, {seq.string(), "--out", out.string(), "-q"}, scratch.dir / "log");
    REQUIRE(wait_for_lines(pid, out / "trajectory.tum", 10, 300.0));
    REQUIRE(kill(pid, sig) == 0);
    int got = 0;
    CHECK(wait_exit(pid, &got) == 130);  // the documented exit code of an interrupted run
    CHECK(got == 0);
    const std::vector<long long> stamps = check_trajectory(out / "trajectory.tum");
    const std::size_t labels = check_labels(out, seq);
    CHECK(labels == stamps.size());  // the frame in progress was finished
    REQUIRE(fs::exists(out / "summary.json"));
    std::ifstream js(out / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(js);
    CHECK(j["interrupted"].get<bool>());
    CHECK(j["scans"].get<std::size_t>() == labels);
    CHECK(j["scans"].get<std::size_t>() < 120);  // it did stop early
    // The static map is a whole PLY with the count the summary states.
    const dlivo::io::PlyCloud map = dlivo::io::read_ply(out / "static_map.ply");
    CHECK(map.points.size() == j["map_points"].get<std::size_t>());
  }
}
