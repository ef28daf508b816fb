// The fast path of PNG decoding: the files cameras and recorders write (8-bit gray or RGB,
// not interlaced, no colour-space chunk that asks for a conversion) are inflated by
// libdeflate and unfiltered here, in about 40 % of libpng's time (bench/bench_io.cpp; most of
// libpng's is zlib's inflate). Anything else, and any file this path finds a fault in, goes
// to libpng, which decides it and words its errors: this path only ever returns the pixels
// libpng returns (tests/io/test_png_fast.cpp compares the two on every filter type and
// layout, tests/fuzz/fuzz_image.cpp on fuzzed files).
#pragma once

#include <libdeflate.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <utility>
#include <vector>

#include <dlivo/core/types.hpp>
#include <dlivo/io/detail/big_endian.hpp>

namespace dlivo::io::detail {

/// Largest width and height libpng accepts by default (its user limits).
inline constexpr std::uint32_t kPngFastMaxSide = 1000000;

/// Chunks the fast path may skip: they do not change the decoded pixels. sRGB is the colour
/// space libpng's output is in anyway; gAMA, cHRM, iCCP (a conversion), tRNS (alpha), PLTE
/// and unknown chunks send the file to libpng.
inline bool png_chunk_is_harmless(const std::uint8_t* type) {
  static const char* const kHarmless[] = {"sRGB", "pHYs", "tIME", "tEXt", "zTXt", "iTXt"};
  for (const char* name : kHarmless)
    if (std::memcmp(type, name, 4) == 0) return true;
  return false;
}

/// The Paeth predictor, without branches: the pick among a (left), b (up) and c (up-left).
inline int png_paeth(int a, int b, int c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
  const int ab = pb < pa ? b : a;
  const int pab = pb < pa ? pb : pa;
  return pc < pab ? c : ab;
}

/// Undo one row's filter in place; prev is the unfiltered row above (zeros for the first).
template <int Bpp>
bool png_unfilter_row(std::uint8_t filter, std::uint8_t* cur, const std::uint8_t* prev,
                      std::size_t n) {
  switch (filter) {
    case 0:
      return true;
    case 1:
      for (std::size_t i = Bpp; i < n; ++i)
        cur[i] = static_cast<std::uint8_t>(cur[i] + cur[i - Bpp]);
      return true;
    case 2:
      for (std::size_t i = 0; i < n; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + prev[i]);
      return true;
    case 3:
      for (std::size_t i = 0; i < Bpp; ++i)
        cur[i] = static_cast<std::uint8_t>(cur[i] + (prev[i] >> 1));
      for (std::size_t i = Bpp; i < n; ++i)
        cur[i] = static_cast<std::uint8_t>(cur[i] + ((cur[i - Bpp] + prev[i]) >> 1));
      return true;
    case 4:
      for (std::size_t i = 0; i < Bpp; ++i) cur[i] = static_cast<std::uint8_t>(cur[i] + prev[i]);
      for (std::size_t i = Bpp; i < n; ++i)
        cur[i] =
            static_cast<std::uint8_t>(cur[i] + png_paeth(cur[i - Bpp], prev[i], prev[i - Bpp]));
      return true;
    default:
      return false;
  }
}

/// Unfilter h rows of n bytes that follow their filter bytes (the inflated stream) into
/// h * n packed bytes at the front of the same buffer: row y moves y bytes towards the
/// front, over its own filter byte and those of the rows above, which are read first.
template <int Bpp>
bool png_unfilter_in_place(std::uint8_t* buf, std::size_t n, std::size_t h) {
  const std::vector<std::uint8_t> zeros(n, 0);  // the row above the first
  const std::uint8_t* prev = zeros.data();
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t filter = buf[y * (n + 1)];
    std::uint8_t* cur = buf + y * n;
    std::memmove(cur, buf + y * (n + 1) + 1, n);
    if (!png_unfilter_row<Bpp>(filter, cur, prev, n)) return false;
    prev = cur;
  }
  return true;
}

struct DeflateDecompressorFree {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// Decode a PNG the fast path takes: true with the image; false for any file outside it or
/// with any fault (the caller then asks libpng). `max_bytes` and `max_expansion` are the
/// caller's limits on the decoded size.
inline bool decode_png_fast(const std::uint8_t* data, std::size_t size, std::size_t max_bytes,
                            std::size_t max_expansion, Image& out) {
  static const std::uint8_t kMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size < 8 + 25 || std::memcmp(data, kMagic, 8) != 0) return false;
  const std::uint8_t* ihdr = data + 8;
  if (read_be32(ihdr) != 13 || std::memcmp(ihdr + 4, "IHDR", 4) != 0) return false;
  if (libdeflate_crc32(0, ihdr + 4, 17) != read_be32(ihdr + 21)) return false;
  const std::uint32_t width = read_be32(ihdr + 8), height = read_be32(ihdr + 12);
  const std::uint8_t depth = ihdr[16], color = ihdr[17];
  const bool layout_ok = ihdr[18] == 0 && ihdr[19] == 0 && ihdr[20] == 0;  // deflate, adaptive,
                                                                           // not interlaced
  if (depth != 8 || (color != 0 && color != 2) || !layout_ok) return false;
  if (width == 0 || height == 0 || width > kPngFastMaxSide || height > kPngFastMaxSide)
    return false;
  const std::size_t channels = color == 2 ? 3 : 1;
  const std::size_t row = static_cast<std::size_t>(width) * channels;
  const std::size_t bytes = row * height;
  if (bytes > max_bytes || bytes / max_expansion > size) return false;

  // The chunks: IDATs must be consecutive; their payloads are inflated as one stream, from
  // the file itself when there is one IDAT.
  const std::uint8_t* first_idat = nullptr;
  std::size_t idat_bytes = 0, idat_chunks = 0;
  bool idat_done = false, seen_end = false;
  std::size_t p = 8 + 25;
  while (p + 12 <= size) {
    const std::uint32_t len = read_be32(data + p);
    const std::uint8_t* type = data + p + 4;
    if (len > size - p - 12) return false;
    if (libdeflate_crc32(0, type, len + 4) != read_be32(type + 4 + len)) return false;
    if (std::memcmp(type, "IDAT", 4) == 0) {
      if (idat_done) return false;
      if (idat_chunks++ == 0) first_idat = type + 4;
      idat_bytes += len;
    } else {
      idat_done = idat_chunks > 0;
      if (std::memcmp(type, "IEND", 4) == 0) {
        seen_end = true;
        break;
      }
      if (!png_chunk_is_harmless(type)) return false;
    }
    p += 12 + static_cast<std::size_t>(len);
  }
  if (!seen_end || idat_chunks == 0) return false;

  std::unique_ptr<std::uint8_t[]> joined;
  const std::uint8_t* stream = first_idat;
  if (idat_chunks > 1) {
    joined.reset(new std::uint8_t[idat_bytes]);
    std::size_t at = 0;
    for (std::size_t q = static_cast<std::size_t>(first_idat - 8 - data);;) {
      const std::uint32_t len = read_be32(data + q);
      if (std::memcmp(data + q + 4, "IDAT", 4) != 0) break;
      std::memcpy(joined.get() + at, data + q + 8, len);
      at += len;
      q += 12 + static_cast<std::size_t>(len);
    }
    stream = joined.get();
  }

  thread_local std::unique_ptr<libdeflate_decompressor, DeflateDecompressorFree> inflater(
      libdeflate_alloc_decompressor());
  if (!inflater) return false;
  const std::size_t inflated = (row + 1) * height;
  Image img;
  img.width = static_cast<int>(width);
  img.height = static_cast<int>(height);
  img.channels = static_cast<int>(channels);
  img.data.resize(inflated);
  std::size_t in_used = 0, out_got = 0;
  if (libdeflate_zlib_decompress_ex(inflater.get(), stream, idat_bytes, img.data.data(), inflated,
                                    &in_used, &out_got) != LIBDEFLATE_SUCCESS ||
      out_got != inflated || in_used != idat_bytes)
    return false;
  const bool unfiltered = channels == 3 ? png_unfilter_in_place<3>(img.data.data(), row, height)
                                        : png_unfilter_in_place<1>(img.data.data(), row, height);
  if (!unfiltered) return false;
  img.data.resize(bytes);
  out = std::move(img);
  return true;
}

}  // namespace dlivo::io::detail
