// LIO stage: median ms per frame of each step (predict = IMU propagation + range filter +
// undistortion, update = downsampling + iterated point-to-plane update, insert = map growth)
// and the ATE RMSE (SE(3)-aligned, as evo_ape -a) on generated sequences. Times are thread
// CPU time in ms; the benchmark's own time is their sum over the sequence.
//
//   bench_lio [--seconds=20] [--cases=office/os1-32/walk,street/mid360/drive,office/avia/walk]
//             [--mask=gt|all] [--insert=down|full] [--downsample=0.5]
// --mask=gt uses the generator's static labels (a perfect dynamic detector), all every point.
// The estimator runs with the settings dlivo_run takes for the case's sensor
// (pipeline::default_settings_for its calibration); --downsample overrides its voxel [m].
#include <benchmark/benchmark.h>
#include <dlivo/lio/estimator.hpp>
#include <dlivo/pipeline/settings.hpp>
#include <dlivo/sim/generator.hpp>

#include <algorithm>
#include <ctime>
#include <sstream>
#include <string>

namespace {

struct Options {
  double seconds = 20.0;
  std::string cases = "office/os1-32/walk,street/mid360/drive,office/avia/walk";
  bool gt_mask = true;
  bool insert_full = false;
  double downsample = -1.0;  ///< < 0: the sensor's default
};
Options g_opt;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double ate_rmse(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt) {
  if (est.size() < 3) return -1.0;
  Eigen::Matrix3Xd a(3, est.size()), b(3, gt.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) = est[i];
    b.col(static_cast<Eigen::Index>(i)) = gt[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  double sum = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i)
    sum += ((T.topLeftCorner<3, 3>() * est[i] + T.topRightCorner<3, 1>()) - gt[i]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(est.size()));
}

// Stage times are thread CPU time: on a shared machine wall time also counts the time other
// processes held the core, CPU time is what this thread spent.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  }
};
double ms_since(double t) {
  return Clock::now() - t;
}

void run_case(benchmark::State& state, const dlivo::sim::SequenceSpec& spec) {
  for (auto _ : state) {
    dlivo::sim::Generator gen(spec);
    dlivo::lio::EstimatorSettings es = dlivo::pipeline::default_settings_for(gen.calibration()).lio;
    if (g_opt.downsample > 0) es.downsample_voxel = g_opt.downsample;
    dlivo::lio::Estimator est(gen.calibration(), es);
    const auto& imu = gen.imu().noisy;
    std::size_t next_imu = 0;
    dlivo::sim::SimScan sim;
    dlivo::lio::Prediction pred;
    std::vector<std::uint8_t> mask;
    std::vector<Eigen::Vector3f> world;
    std::vector<double> t_pred, t_upd, t_ins, t_all, n_upd, n_res, n_it, n_as;
    std::vector<Eigen::Vector3d> e, g;
    double lio_seconds = 0.0;
    for (int k = 0; k < gen.scan_count(); ++k) {
      gen.scan(k, sim);  // not timed
      const dlivo::TimeNs end = sim.scan.end_ns;
      while (next_imu < imu.size() && imu[next_imu].stamp_ns <= end + 5'000'000)
        est.add_imu(imu[next_imu++]);
      const auto t0 = Clock::now();
      if (!est.predict(sim.scan, pred)) continue;
      const double a = ms_since(t0);
      mask.clear();
      if (g_opt.gt_mask)
        for (const auto l : sim.labels) mask.push_back(l == 0 ? 1 : 0);
      const auto t1 = Clock::now();
      const auto r = est.update(mask);
      const double b = ms_since(t1);
      const auto t2 = Clock::now();
      if (!r.map_initialised) {
        if (g_opt.insert_full) {
          const Eigen::Isometry3d T = est.pose();
          world.clear();
          for (const auto& p : pred.points)
            if (mask.empty() || mask[p.index])
              world.push_back((T * p.p.cast<double>()).cast<float>());
          est.insert(world);
        } else {
          est.insert_update_points();
        }
      }
      const double c = ms_since(t2);
      t_pred.push_back(a);
      t_upd.push_back(b);
      t_ins.push_back(c);
      t_all.push_back(a + b + c);
      n_upd.push_back(r.update_points);
      n_res.push_back(r.residuals);
      n_it.push_back(r.iterations);
      n_as.push_back(r.associations);
      lio_seconds += (a + b + c) * 1e-3;
      e.push_back(est.pose().translation());
      g.push_back(gen.pose_at(end).p);
    }
    state.SetIterationTime(lio_seconds);
    state.counters["ate_cm"] = ate_rmse(e, g) * 100.0;
    state.counters["predict_ms"] = median(t_pred);
    state.counters["update_ms"] = median(t_upd);
    state.counters["insert_ms"] = median(t_ins);
    state.counters["lio_ms"] = median(t_all);
    state.counters["lio_ms_max"] =
        t_all.empty() ? 0.0 : *std::max_element(t_all.begin(), t_all.end());
    state.counters["update_points"] = median(n_upd);
    state.counters["residuals"] = median(n_res);
    state.counters["iterations"] = median(n_it);
    state.counters["associations"] = median(n_as);
    state.counters["scans"] = static_cast<double>(t_all.size());
    state.counters["map_MB"] = static_cast<double>(est.map().memory_bytes()) / 1e6;
    state.counters["imu_gaps"] = est.health().imu_gaps;
  }
}

bool flag(const std::string& arg, const std::string& name, std::string& value) {
  const std::string prefix = "--" + name + "=";
  if (arg.rfind(prefix, 0) != 0) return false;
  value = arg.substr(prefix.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    std::string v;
    if (flag(arg, "seconds", v))
      g_opt.seconds = std::stod(v);
    else if (flag(arg, "cases", v))
      g_opt.cases = v;
    else if (flag(arg, "mask", v))
      g_opt.gt_mask = v != "all";
    else if (flag(arg, "insert", v))
      g_opt.insert_full = v == "full";
    else if (flag(arg, "downsample", v))
      g_opt.downsample = std::stod(v);
  }
  std::stringstream cases(g_opt.cases);
  std::string c;
  while (std::getline(cases, c, ',')) {
    dlivo::sim::SequenceSpec spec;
    std::stringstream parts(c);
    std::getline(parts, spec.scene, '/');
    std::getline(parts, spec.lidar, '/');
    std::getline(parts, spec.motion, '/');
    spec.seconds = g_opt.seconds;
    spec.camera = false;
    spec.seed = 101;
    benchmark::RegisterBenchmark(("LIO/" + c).c_str(), run_case, spec)
        ->Iterations(1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
