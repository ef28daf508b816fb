// The whole dynamic stage per frame on the simulator's sequences (OS1-32, about 30k points per
// sweep), fixed sensor and walking sensor (true poses): one classify() per iteration over 40
// sweeps after a 20-sweep warm-up. *_Street_Drive_Mid360 is the Mid-360 street drive (about
// 14k points per sweep) with the detector settings dlivo_run takes for that sensor: sparse
// returns, so most queries come back short and the delayed queue is large.
//
// The per-stage medians (process CPU time, from FrameStats) are reported as counters [ms]: map
// update, delayed re-evaluation, S-T normals and validation, consistency check with memory and
// labelling; `queries` counts full S-T evaluations, `reused` the query voxels that kept a recent
// stable reading, `short_skipped` the queued points not searched again as still short of
// neighbours and `queue_entries` the queue's size after the frame. The Time/CPU columns are the
// whole classify(). The *_NoReuse runs read every query voxel at every frame: the baseline of
// the stable-reading reuse, measured in the same run; *_NoSkip searches every queued point at
// every frame (skip_short_retries off), the baseline of that skip.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/pipeline/settings.hpp>
#include <dlivo/sensors/mid360.hpp>
#include <dlivo/sim/generator.hpp>
#include <map>
#include <string>
#include <vector>

namespace {

using namespace dlivo;

/// Process CPU time as a std::chrono clock: stage times that other work on a shared machine
/// inflates less than wall time does.
struct CpuClock {
  using rep = double;
  using period = std::micro;
  using duration = std::chrono::duration<rep, period>;
  using time_point = std::chrono::time_point<CpuClock>;
  static constexpr bool is_steady = true;
  static time_point now() {
    return time_point(duration(1e6 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC));
  }
};
struct BenchTraits : dynamic::DefaultDetectorTraits {
  using Clock = CpuClock;
};

struct Sweep {
  std::vector<Eigen::Vector3f> points;
  std::vector<double> times;
  Eigen::Vector3d origin;
  double end;
};

const std::vector<Sweep>& sweeps(const std::string& scene, const std::string& motion,
                                 const std::string& lidar) {
  static std::map<std::string, std::vector<Sweep>> cache;
  const std::string name = scene + "/" + motion + "/" + lidar;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  sim::SequenceSpec spec;
  spec.scene = scene;
  spec.motion = motion;
  spec.lidar = lidar;
  spec.camera = false;
  spec.seconds = 6.0;
  sim::Generator gen(spec);
  const Eigen::Isometry3d T_il = gen.calibration().lidar.T_imu_lidar;
  std::vector<Sweep> out;
  sim::SimScan s;
  for (int k = 0; k < gen.scan_count(); ++k) {
    gen.scan(k, s);
    Sweep w;
    const double t0 = gen.seconds_of(s.scan.start_ns);
    for (const LidarPoint& q : s.scan.points) {
      const double t = t0 + q.t;
      w.points.push_back(
          ((gen.trajectory().at(t).pose() * T_il) * q.p.cast<double>()).cast<float>());
      w.times.push_back(t);
    }
    w.end = gen.seconds_of(s.scan.end_ns);
    w.origin = (gen.trajectory().at(w.end).pose() * T_il).translation();
    out.push_back(std::move(w));
  }
  return cache.emplace(name, std::move(out)).first->second;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void run(benchmark::State& state, const std::string& scene, bool time_delayed,
         const std::string& motion = "fixed", bool reuse = true, bool skip_short = true,
         const std::string& lidar = "os1-32",
         dynamic::DetectorSettings settings = dynamic::DetectorSettings{}) {
  const auto& sw = sweeps(scene, motion, lidar);
  settings.time_delayed = time_delayed;
  if (!reuse) settings.reuse.max_age = 0;
  settings.skip_short_retries = skip_short;
  dynamic::DynamicDetector<BenchTraits> det(settings);
  std::vector<dynamic::Label> labels;
  const std::size_t warm = 20;
  double clock = 0.0;  // sweeps are replayed with their times shifted forward
  std::size_t k = 0;
  auto view = [&](std::size_t i, std::vector<double>& times) {
    const Sweep& s = sw[i % sw.size()];
    const double shift = clock;
    times.resize(s.times.size());
    for (std::size_t j = 0; j < times.size(); ++j) times[j] = s.times[j] + shift;
    dynamic::ScanView v;
    v.scan_id = i;
    v.points = s.points.data();
    v.times = times.data();
    v.size = s.points.size();
    v.origin = s.origin;
    v.end_time = s.end + shift;
    return v;
  };
  std::vector<double> times;
  // Replays wrap around: restart the sequence's clock one full length later each time.
  auto advance = [&] {
    ++k;
    if (k % sw.size() == 0) clock += sw.back().end + 0.1;
  };
  for (; k < warm; advance()) det.classify(view(k, times), labels);
  std::vector<double> map_ms, queue_ms, st_ms, scc_ms, total_ms, queries, reused, skipped, queued;
  std::size_t points = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto v = view(k, times);
    state.ResumeTiming();
    det.classify(v, labels);
    state.PauseTiming();
    const auto& st = det.stats();
    map_ms.push_back(st.map_ms);
    queue_ms.push_back(st.queue_ms);
    st_ms.push_back(st.st_ms);
    scc_ms.push_back(st.scc_ms);
    total_ms.push_back(st.total_ms);
    queries.push_back(static_cast<double>(st.queries));
    reused.push_back(static_cast<double>(st.reused));
    skipped.push_back(static_cast<double>(st.short_skipped));
    queued.push_back(static_cast<double>(st.queue_entries));
    points += v.size;
    advance();
    state.ResumeTiming();
  }
  state.counters["map_ms"] = median(map_ms);
  state.counters["queue_ms"] = median(queue_ms);
  state.counters["st_ms"] = median(st_ms);
  state.counters["scc_ms"] = median(scc_ms);
  state.counters["total_ms"] = median(total_ms);
  state.counters["queries"] = median(queries);
  state.counters["reused"] = median(reused);
  state.counters["short_skipped"] = median(skipped);
  state.counters["queue_entries"] = median(queued);
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(map_ms.size());
}

void BM_Dynamic_Office(benchmark::State& s) {
  run(s, "office", true);
}
void BM_Dynamic_Corridor(benchmark::State& s) {
  run(s, "corridor", true);
}
void BM_Dynamic_PosterWall(benchmark::State& s) {
  run(s, "poster_wall", true);
}
void BM_Dynamic_Office_NoTD(benchmark::State& s) {
  run(s, "office", false);
}
void BM_Dynamic_Office_Walk(benchmark::State& s) {
  run(s, "office", true, "walk");
}
void BM_Dynamic_Corridor_Walk(benchmark::State& s) {
  run(s, "corridor", true, "walk");
}
void BM_Dynamic_Office_NoReuse(benchmark::State& s) {
  run(s, "office", true, "fixed", false);
}
void BM_Dynamic_Office_Walk_NoReuse(benchmark::State& s) {
  run(s, "office", true, "walk", false);
}
void BM_Dynamic_Corridor_Walk_NoSkip(benchmark::State& s) {
  run(s, "corridor", true, "walk", true, false);
}
void BM_Dynamic_Street_Drive_Mid360(benchmark::State& s) {
  run(s, "street", true, "drive", true, true, "mid360",
      pipeline::default_settings<sensors::Mid360>().detector);
}
BENCHMARK(BM_Dynamic_Office)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Corridor)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_PosterWall)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Office_NoTD)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Office_Walk)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Corridor_Walk)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Office_NoReuse)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Office_Walk_NoReuse)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Corridor_Walk_NoSkip)->Iterations(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dynamic_Street_Drive_Mid360)->Iterations(40)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
