// PNG's fast path (io/detail/png_fast.hpp) against libpng, its reference: the same pixels on
// every filter type and layout it takes, and libpng's answer on everything it hands back.
#include <doctest/doctest.h>

#include <png.h>

#include <csetjmp>
#include <cstdint>
#include <string>
#include <vector>

#include <dlivo/io/png.hpp>
#include <dlivo/sim/random.hpp>

#include "io_test_util.hpp"

#if defined(DLIVO_WITH_LIBDEFLATE)

namespace {

/// What the test writer puts in a file besides the pixels.
struct PngLayout {
  int color = PNG_COLOR_TYPE_RGB;
  int depth = 8;
  int filters = PNG_ALL_FILTERS;  ///< the filters libpng may pick from, per row
  std::size_t idat_bytes = 8192;  ///< zlib buffer: the size of each IDAT chunk
  bool interlaced = false;
  bool gamma = false;  ///< a gAMA chunk (libpng converts such files to sRGB)
  bool srgb = false;   ///< an sRGB chunk (no conversion)
};

int channels_of(int color) {
  switch (color) {
    case PNG_COLOR_TYPE_GRAY:
      return 1;
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return 2;
    case PNG_COLOR_TYPE_RGB:
      return 3;
    default:
      return 4;
  }
}

/// Rows of noise over a ramp: smooth enough that every filter type wins some rows, noisy
/// enough that all byte values and Paeth's three picks occur.
std::vector<std::uint8_t> content(int w, int h, int channels, int bytes_per_sample,
                                  std::uint64_t seed) {
  dlivo::sim::Rng rng(seed);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h * channels * bytes_per_sample);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto ramp = static_cast<int>((i * 7) / static_cast<std::size_t>(w + 1));
    const int noise = rng.uniform() < 0.3 ? static_cast<int>(rng.uniform() * 256.0) : 0;
    out[i] = static_cast<std::uint8_t>(ramp + noise);
  }
  return out;
}

/// Runs body; false if libpng raised an error in it (the longjmp lands in this frame, whose
/// only locals are its arguments).
template <typename F>
bool with_png_errors(png_structp png, F&& body) {
  if (setjmp(png_jmpbuf(png))) return false;
  body();
  return true;
}

/// A PNG written by libpng's full API (the simplified one picks filters and chunks itself).
std::vector<std::uint8_t> write_with_libpng(int w, int h, const PngLayout& layout,
                                            std::uint64_t seed) {
  const int channels = layout.color == PNG_COLOR_TYPE_PALETTE ? 1 : channels_of(layout.color);
  const int bytes_per_sample = layout.depth == 16 ? 2 : 1;
  std::vector<std::uint8_t> pixels = content(w, h, channels, bytes_per_sample, seed);
  if (layout.color == PNG_COLOR_TYPE_PALETTE)
    for (auto& p : pixels) p = static_cast<std::uint8_t>(p % 16);
  std::vector<std::uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  REQUIRE((png != nullptr && info != nullptr));
  const bool written = with_png_errors(png, [&] {
    png_set_write_fn(
        png, &out,
        [](png_structp p, png_bytep data, png_size_t n) {
          auto* v = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(p));
          v->insert(v->end(), data, data + n);
        },
        [](png_structp) {});
    png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), layout.depth,
                 layout.color, layout.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_color palette[16];
    for (int i = 0; i < 16; ++i)
      palette[i] = {static_cast<png_byte>(16 * i), static_cast<png_byte>(255 - 16 * i),
                    static_cast<png_byte>(7 * i)};
    if (layout.color == PNG_COLOR_TYPE_PALETTE) png_set_PLTE(png, info, palette, 16);
    if (layout.gamma) png_set_gAMA(png, info, 1.0 / 1.8);
    if (layout.srgb) png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_set_filter(png, 0, layout.filters);
    png_set_compression_buffer_size(png, layout.idat_bytes);
    png_write_info(png, info);
    const std::size_t stride = static_cast<std::size_t>(w) * channels * bytes_per_sample;
    std::vector<png_bytep> rows(static_cast<std::size_t>(h));
    for (int y = 0; y < h; ++y) rows[static_cast<std::size_t>(y)] = pixels.data() + y * stride;
    png_write_image(png, rows.data());
    png_write_end(png, info);
  });
  png_destroy_write_struct(&png, &info);
  REQUIRE(written);
  return out;
}

bool fast(const std::vector<std::uint8_t>& png, dlivo::Image& out) {
  return dlivo::io::detail::decode_png_fast(png.data(), png.size(), dlivo::io::kMaxImageBytes,
                                            dlivo::io::kPngMaxExpansion, out);
}

void check_same(const dlivo::Image& a, const dlivo::Image& b) {
  CHECK(a.width == b.width);
  CHECK(a.height == b.height);
  CHECK(a.channels == b.channels);
  CHECK(a.data == b.data);
}

/// The byte offset of the first chunk of this type.
std::size_t chunk_at(const std::vector<std::uint8_t>& png, const char* type) {
  for (std::size_t p = 8; p + 12 <= png.size();) {
    if (std::equal(type, type + 4, png.begin() + static_cast<std::ptrdiff_t>(p + 4))) return p;
    p += 12 + dlivo::io::detail::read_be32(png.data() + p);
  }
  FAIL("no chunk " << type);
  return 0;
}

void append_chunk(std::vector<std::uint8_t>& png, const char* type,
                  const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> body(type, type + 4);
  body.insert(body.end(), payload.begin(), payload.end());
  auto be32 = [&](std::uint32_t v) {
    for (int b = 0; b < 4; ++b) png.push_back(static_cast<std::uint8_t>(v >> (24 - 8 * b)));
  };
  be32(static_cast<std::uint32_t>(payload.size()));
  png.insert(png.end(), body.begin(), body.end());
  be32(libdeflate_crc32(0, body.data(), body.size()));
}

/// An 8-bit gray PNG from its filtered rows (each row's filter byte, then its bytes), its
/// zlib stream split over `idat_parts` IDATs with a tEXt chunk between each two.
std::vector<std::uint8_t> handmade_png(std::uint32_t w, std::uint32_t h,
                                       const std::vector<std::uint8_t>& filtered, int idat_parts) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  std::vector<std::uint8_t> z(libdeflate_zlib_compress_bound(c, filtered.size()));
  z.resize(libdeflate_zlib_compress(c, filtered.data(), filtered.size(), z.data(), z.size()));
  libdeflate_free_compressor(c);
  REQUIRE(z.size() > static_cast<std::size_t>(idat_parts));
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  for (const std::uint32_t v : {w, h})
    for (int b = 0; b < 4; ++b) ihdr.push_back(static_cast<std::uint8_t>(v >> (24 - 8 * b)));
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});
  append_chunk(png, "IHDR", ihdr);
  const std::size_t part = z.size() / static_cast<std::size_t>(idat_parts);
  for (int i = 0; i < idat_parts; ++i) {
    const auto from = z.begin() + static_cast<std::ptrdiff_t>(part * static_cast<std::size_t>(i));
    const auto to = i + 1 == idat_parts ? z.end() : from + static_cast<std::ptrdiff_t>(part);
    if (i > 0) append_chunk(png, "tEXt", {'a', 0, 'b'});
    append_chunk(png, "IDAT", {from, to});
  }
  append_chunk(png, "IEND", {});
  return png;
}

}  // namespace

TEST_CASE("PNG fast path: every filter type, gray and RGB, one or many IDATs, equals libpng") {
  const int filters[] = {PNG_FILTER_NONE, PNG_FILTER_SUB,   PNG_FILTER_UP,
                         PNG_FILTER_AVG,  PNG_FILTER_PAETH, PNG_ALL_FILTERS};
  std::uint64_t seed = 1;
  for (const int color : {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_RGB})
    for (const int filter : filters)
      for (const std::size_t idat : {std::size_t{8192}, std::size_t{61}})
        for (const auto& [w, h] :
             {std::pair{1, 1}, std::pair{2, 9}, std::pair{7, 3}, std::pair{333, 40}}) {
          PngLayout layout;
          layout.color = color;
          layout.filters = filter;
          layout.idat_bytes = idat;
          layout.srgb = (seed % 2) == 0;
          const auto png = write_with_libpng(w, h, layout, seed++);
          CAPTURE(color);
          CAPTURE(filter);
          CAPTURE(idat);
          CAPTURE(w);
          dlivo::Image got;
          REQUIRE(fast(png, got));
          check_same(got, dlivo::io::decode_png_with_libpng(png.data(), png.size(), "ref"));
          check_same(dlivo::io::decode_png(png.data(), png.size(), "any"), got);
        }
}

TEST_CASE("PNG fast path: the simulator's and the project's own PNGs take it") {
  const auto root = dlivo_test::shared_data();
  if (!root.empty()) {
    std::vector<char> bytes;
    dlivo::io::detail::read_file_bytes(root / "sim_office_walk/cam0/data/1700000000100000000.png",
                                       bytes);
    const std::vector<std::uint8_t> png(bytes.begin(), bytes.end());
    dlivo::Image got;
    REQUIRE(fast(png, got));
    check_same(got, dlivo::io::decode_png_with_libpng(png.data(), png.size(), "ref"));
  }
  dlivo::Image img;
  img.width = 64;
  img.height = 48;
  img.channels = 3;
  img.data = content(64, 48, 3, 1, 7);
  const auto png = dlivo::io::encode_png(img);
  dlivo::Image got;
  REQUIRE(fast(png, got));
  CHECK(got.data == img.data);
}

TEST_CASE("PNG fast path: other layouts go to libpng, with libpng's result") {
  struct Case {
    const char* name;
    PngLayout layout;
  };
  std::vector<Case> cases;
  auto add = [&](const char* name, auto&& set) {
    PngLayout l;
    set(l);
    cases.push_back({name, l});
  };
  add("rgba", [](PngLayout& l) { l.color = PNG_COLOR_TYPE_RGB_ALPHA; });
  add("gray+alpha", [](PngLayout& l) { l.color = PNG_COLOR_TYPE_GRAY_ALPHA; });
  add("palette", [](PngLayout& l) { l.color = PNG_COLOR_TYPE_PALETTE; });
  add("16-bit", [](PngLayout& l) { l.depth = 16; });
  add("interlaced", [](PngLayout& l) { l.interlaced = true; });
  add("gamma", [](PngLayout& l) { l.gamma = true; });
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const auto png = write_with_libpng(45, 17, c.layout, 3);
    dlivo::Image got;
    CHECK_FALSE(fast(png, got));
    check_same(dlivo::io::decode_png(png.data(), png.size(), "any"),
               dlivo::io::decode_png_with_libpng(png.data(), png.size(), "ref"));
  }
}

TEST_CASE("PNG fast path: a fault sends the file to libpng, whose error names the file") {
  PngLayout layout;
  layout.idat_bytes = 200;
  const auto good = write_with_libpng(60, 30, layout, 5);
  dlivo::Image got;
  REQUIRE(fast(good, got));
  const std::size_t idat = chunk_at(good, "IDAT");

  auto refused = [&](std::vector<std::uint8_t> png, std::initializer_list<const char*> words) {
    dlivo::Image img;
    CHECK_FALSE(fast(png, img));
    dlivo_test::expect_error([&] { dlivo::io::decode_png(png.data(), png.size(), "bad.png"); },
                             words);
  };
  auto flipped = good;
  flipped[idat + 20] ^= 0x40;  // payload changed, CRC stale
  refused(flipped, {"bad.png", "PNG"});
  refused({good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2)},
          {"bad.png", "PNG"});
  auto no_end = good;
  no_end.resize(chunk_at(good, "IEND"));
  CHECK_FALSE(fast(no_end, got));
  // A file whose zlib stream is damaged but whose CRCs were recomputed.
  auto damaged = good;
  const std::uint32_t len = dlivo::io::detail::read_be32(damaged.data() + idat);
  for (std::size_t i = 0; i < 40; ++i) damaged[idat + 8 + 2 + i] = 0xFF;
  const std::uint32_t crc = libdeflate_crc32(0, damaged.data() + idat + 4, len + 4);
  for (int b = 0; b < 4; ++b)
    damaged[idat + 8 + len + static_cast<std::size_t>(b)] =
        static_cast<std::uint8_t>(crc >> (24 - 8 * b));
  refused(damaged, {"bad.png", "PNG"});
  // Made by hand: an unknown filter byte, and IDATs split by another chunk.
  const std::vector<std::uint8_t> rows = {0, 1, 2, 3, 4, 5, 9, 9, 9, 9};  // filters 0 and 5
  refused(handmade_png(4, 2, rows, 1), {"bad.png", "PNG"});
  auto ok_rows = rows;
  ok_rows[5] = 1;
  const auto ok = handmade_png(4, 2, ok_rows, 1);
  REQUIRE(fast(ok, got));
  check_same(got, dlivo::io::decode_png_with_libpng(ok.data(), ok.size(), "ref"));
  CHECK_FALSE(fast(handmade_png(4, 2, ok_rows, 2), got));
  // A complete stream in the first IDAT, then another chunk and an empty IDAT: only the
  // rule that IDATs are consecutive sends this one to libpng.
  std::vector<std::uint8_t> late_idat(
      ok.begin(), ok.begin() + static_cast<std::ptrdiff_t>(chunk_at(ok, "IEND")));
  append_chunk(late_idat, "tEXt", {'a', 0, 'b'});
  append_chunk(late_idat, "IDAT", {});
  append_chunk(late_idat, "IEND", {});
  CHECK_FALSE(fast(late_idat, got));
}

#endif  // DLIVO_WITH_LIBDEFLATE
