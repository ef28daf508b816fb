// S-T normal throughput on a real short-term map (the simulator's office, OS1-32, fixed
// sensor: ten sweeps, 327k points): ours (incremental voxel grid, bin-capped exact knn,
// Jacobi 4x4) against a naive baseline (nanoflann kd-tree rebuilt per frame, plain knn,
// Eigen's generic solver), per query point; and the two 4x4 eigen-solvers alone.
#include <benchmark/benchmark.h>

#include <Eigen/Eigenvalues>
#include <dlivo/dynamic/detail/sym_eigen4.hpp>
#include <dlivo/dynamic/short_term_map.hpp>
#include <dlivo/dynamic/st_normal.hpp>
#include <dlivo/search/knn.hpp>
#include <dlivo/search/nanoflann_adapter.hpp>
#include <dlivo/search/point_grid.hpp>
#include <dlivo/sim/generator.hpp>

#include <vector>

namespace {

using namespace dlivo;

/// Ten sweeps of the office, world frame, and the query set of the newest one (one point per
/// 0.2 m voxel, as the detector reads them).
struct Window {
  std::vector<std::vector<Eigen::Vector3f>> points;
  std::vector<std::vector<double>> times;
  std::vector<double> ends;
  std::vector<Eigen::Vector3f> queries;
  std::vector<float> query_times;
  Eigen::Vector3f origin;
};

const Window& window() {
  static const Window w = [] {
    Window out;
    sim::SequenceSpec spec;
    spec.scene = "office";
    spec.motion = "fixed";
    spec.camera = false;
    spec.seconds = 1.0;
    sim::Generator gen(spec);
    const Eigen::Isometry3d T_il = gen.calibration().lidar.T_imu_lidar;
    sim::SimScan s;
    for (int k = 0; k < gen.scan_count(); ++k) {
      gen.scan(k, s);
      const double t0 = gen.seconds_of(s.scan.start_ns);
      out.points.emplace_back();
      out.times.emplace_back();
      for (const LidarPoint& q : s.scan.points) {
        const double t = t0 + q.t;
        out.points.back().push_back(
            ((gen.trajectory().at(t).pose() * T_il) * q.p.cast<double>()).cast<float>());
        out.times.back().push_back(t);
      }
      out.ends.push_back(gen.seconds_of(s.scan.end_ns));
    }
    out.origin = (gen.trajectory().at(out.ends.back()).pose() * T_il).translation().cast<float>();
    search::PointGrid grid;
    const auto& last = out.points.back();
    grid.build(last.data(), last.size(), 0.2f);
    for (std::size_t c = 0; c < grid.num_cells(); ++c) {
      const std::uint32_t i = *grid.cell_begin(c);
      out.queries.push_back(last[i]);
      out.query_times.push_back(static_cast<float>(out.times.back()[i] - out.ends.front()));
    }
    return out;
  }();
  return w;
}

dynamic::ShortTermMap build_map(const Window& w, double voxel = 0.32) {
  dynamic::ShortTermMapSettings settings;
  settings.voxel_size = voxel;
  dynamic::ShortTermMap map(settings);
  for (std::size_t k = 0; k < w.points.size(); ++k)
    map.insert_scan(w.points[k].data(), w.times[k].data(), nullptr, w.points[k].size(),
                    w.origin.cast<double>(), w.ends[k]);
  return map;
}

/// points/s (items_per_second) and the time per point ("per_point", s with SI prefix).
void set_rate(benchmark::State& state, std::size_t per_iteration) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * per_iteration));
  state.counters["per_point"] = benchmark::Counter(
      static_cast<double>(per_iteration),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

/// Ours: bin-capped exact knn on the incremental grid, covariance, Jacobi. Arguments: the
/// per-bin cap (6 = the detector's, 0 = plain knn) and the map voxel [mm] (320 = default).
void BM_StNormal_Ours(benchmark::State& state) {
  const Window& w = window();
  const dynamic::ShortTermMap map = build_map(w, static_cast<double>(state.range(1)) * 1e-3);
  search::TimedKnnParams p;
  p.k = 20;
  p.max_radius = 0.5f;
  p.max_per_bin = static_cast<int>(state.range(0));
  search::TimedKnnSearch knn;
  search::TimedNeighbor nb[search::kMaxKnn];
  const dynamic::StNormalSettings set;
  float sink = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < w.queries.size(); ++i) {
      const float tq = map.local_time(w.query_times[i] + w.ends.front());
      const int n = knn(map.grid(), w.queries[i], tq, p, nb);
      const auto cov = dynamic::st_covariance<float>(nb, n, w.queries[i], tq, 1.0f);
      sink += dynamic::read_st_normal<float>(cov, w.queries[i] - w.origin, true, set).nt();
    }
  }
  benchmark::DoNotOptimize(sink);
  set_rate(state, w.queries.size());
}
BENCHMARK(BM_StNormal_Ours)
    ->Args({6, 320})
    ->Args({0, 320})
    ->Args({6, 80})
    ->Args({6, 160})
    ->Args({6, 250})
    ->Unit(benchmark::kMillisecond);

/// The naive baseline: the kd-tree over the window rebuilt every frame, plain knn, Eigen's
/// generic solver. The rebuild is part of each frame, as in the paper's 23.45 ms.
void BM_StNormal_NaiveKdTree(benchmark::State& state) {
  const Window& w = window();
  std::vector<Eigen::Vector3f> all;
  std::vector<float> all_t;
  for (std::size_t k = 0; k < w.points.size(); ++k)
    for (std::size_t i = 0; i < w.points[k].size(); ++i) {
      all.push_back(w.points[k][i]);
      all_t.push_back(static_cast<float>(w.times[k][i] - w.ends.front()));
    }
  search::KdTree3f tree;
  std::uint32_t idx[20];
  float d2[20];
  search::TimedNeighbor nb[20];
  float sink = 0;
  for (auto _ : state) {
    tree.build(all.data(), all.size());
    for (std::size_t i = 0; i < w.queries.size(); ++i) {
      const std::size_t n = tree.knn(w.queries[i], 20, idx, d2);
      for (std::size_t j = 0; j < n; ++j)
        nb[j] = {all[idx[j]].x(), all[idx[j]].y(), all[idx[j]].z(), all_t[idx[j]], d2[j]};
      const auto cov = dynamic::st_covariance<float>(nb, static_cast<int>(n), w.queries[i],
                                                     w.query_times[i], 1.0f);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4f> es(cov);
      sink += std::abs(es.eigenvectors()(3, 0));
    }
  }
  benchmark::DoNotOptimize(sink);
  set_rate(state, w.queries.size());
}
BENCHMARK(BM_StNormal_NaiveKdTree)->Unit(benchmark::kMillisecond);

/// The covariances of the real queries, for the solver race.
const std::vector<Eigen::Matrix4f>& covariances() {
  static const std::vector<Eigen::Matrix4f> c = [] {
    const Window& w = window();
    const dynamic::ShortTermMap map = build_map(w);
    search::TimedKnnParams p;
    p.max_per_bin = 6;
    search::TimedNeighbor nb[search::kMaxKnn];
    std::vector<Eigen::Matrix4f> out;
    for (std::size_t i = 0; i < w.queries.size(); ++i) {
      const float tq = map.local_time(w.query_times[i] + w.ends.front());
      const int n = search::timed_knn(map.grid(), w.queries[i], tq, p, nb);
      if (n >= 5) out.push_back(dynamic::st_covariance<float>(nb, n, w.queries[i], tq, 1.0f));
    }
    return out;
  }();
  return c;
}

void BM_Eigen4_Jacobi(benchmark::State& state) {
  const auto& c = covariances();
  float sink = 0;
  for (auto _ : state)
    for (const auto& m : c) sink += dynamic::detail::sym_eigen4(m).vectors(3, 0);
  benchmark::DoNotOptimize(sink);
  set_rate(state, c.size());
}
BENCHMARK(BM_Eigen4_Jacobi);

void BM_Eigen4_EigenGeneric(benchmark::State& state) {
  const auto& c = covariances();
  float sink = 0;
  for (auto _ : state)
    for (const auto& m : c) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4f> es(m);
      sink += es.eigenvectors()(3, 0);
    }
  benchmark::DoNotOptimize(sink);
  set_rate(state, c.size());
}
BENCHMARK(BM_Eigen4_EigenGeneric);

}  // namespace

BENCHMARK_MAIN();
