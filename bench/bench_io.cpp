// Camera image decoding, the bulk of dlivo_run's read stage: PNG through libpng (the
// baseline) and through the fast path (libdeflate and our unfilter, io/detail/png_fast.hpp),
// on the generator's 640 x 480 RGB office frames encoded as its sequence writer does.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include <dlivo/io/png.hpp>
#include <dlivo/sim/generator.hpp>

namespace {

/// Ten consecutive camera frames of the generated office walk, PNG-encoded in memory.
const std::vector<std::vector<std::uint8_t>>& office_pngs() {
  static const std::vector<std::vector<std::uint8_t>> files = [] {
    dlivo::sim::SequenceSpec spec;
    spec.seconds = 2.05;
    spec.seed = 1;
    dlivo::sim::Generator gen(spec);
    std::vector<std::vector<std::uint8_t>> out;
    dlivo::Image img;
    for (int k = 10; k < 20; ++k) {
      gen.image(k, img);
      out.push_back(dlivo::io::encode_png(img));
    }
    return out;
  }();
  return files;
}

template <typename Decode>
void decode_loop(benchmark::State& state, Decode&& decode) {
  const auto& files = office_pngs();
  std::size_t k = 0, pixels = 0;
  for (auto _ : state) {
    const auto& f = files[k++ % files.size()];
    const dlivo::Image img = decode(f);
    pixels += static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
    benchmark::DoNotOptimize(img.data.data());
  }
  state.counters["Mpixel_per_s"] =
      benchmark::Counter(static_cast<double>(pixels) * 1e-6, benchmark::Counter::kIsRate);
}

void BM_PngDecode_Libpng(benchmark::State& state) {
  decode_loop(state, [](const std::vector<std::uint8_t>& f) {
    return dlivo::io::decode_png_with_libpng(f.data(), f.size(), "bench");
  });
}
BENCHMARK(BM_PngDecode_Libpng)->Unit(benchmark::kMillisecond);

/// decode_png: the fast path when built with libdeflate, libpng otherwise.
void BM_PngDecode(benchmark::State& state) {
  decode_loop(state, [](const std::vector<std::uint8_t>& f) {
    return dlivo::io::decode_png(f.data(), f.size(), "bench");
  });
}
BENCHMARK(BM_PngDecode)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
