// PNG images through libpng's simplified API: decode to 8-bit gray or RGB, encode gray/RGB.
// Built with DLIVO_WITH_LIBDEFLATE (CMake defines it when libdeflate is found), decoding takes
// a fast path for the common files first (detail/png_fast.hpp), with the same result.
#pragma once

#include <png.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/io/detail/big_endian.hpp>
#include <dlivo/io/detail/output_file.hpp>
#include <dlivo/io/detail/text.hpp>
#if defined(DLIVO_WITH_LIBDEFLATE)
#include <dlivo/io/detail/png_fast.hpp>
#endif

namespace dlivo::io {

/// Largest decoded image accepted [bytes]: a corrupt header must not trigger a huge allocation.
inline constexpr std::size_t kMaxImageBytes = std::size_t{1} << 30;

/// Most decoded bytes one PNG file byte can give: deflate expands at most 1032 times, and one
/// byte of the inflated stream (1-bit samples) becomes at most 8 pixels of 3 output bytes.
/// A header whose size exceeds this times the file size is corrupt, refused before the
/// image is allocated.
inline constexpr std::size_t kPngMaxExpansion = 1032 * 8 * 3;

namespace detail {
/// Frees the simplified-API state on every exit path.
struct PngImageGuard {
  png_image image{};
  PngImageGuard() {
    image.version = PNG_IMAGE_VERSION;
    image.opaque = nullptr;
  }
  ~PngImageGuard() { png_image_free(&image); }
  PngImageGuard(const PngImageGuard&) = delete;
  PngImageGuard& operator=(const PngImageGuard&) = delete;
};

/// Refuses a chunk that declares more bytes than the file holds, before libpng sees it:
/// libpng allocates an ancillary chunk's declared length before reading it (1.2 GB for a
/// damaged length, found by tests/fuzz), while the simplified API gives no way to cap it.
inline void check_png_chunk_lengths(const std::uint8_t* data, std::size_t size,
                                    const std::string& source) {
  for (std::size_t p = 8; p + 8 <= size;) {
    const std::size_t len = detail::read_be32(data + p);
    std::string type(reinterpret_cast<const char*>(data + p + 4), 4);
    for (char& c : type)
      if (c < 0x20 || c > 0x7e) c = '?';
    DLIVO_ENSURE(len + 12 <= size - p, source + ": byte " + std::to_string(p) + ": PNG chunk '" +
                                           type + "' declares " + std::to_string(len) +
                                           " bytes, the file holds " + std::to_string(size - p) +
                                           " from there (truncated or corrupt)");
    if (type == "IEND") return;
    p += 12 + len;
  }
}
}  // namespace detail

/// decode_png through libpng alone (the reference of the fast path).
inline Image decode_png_with_libpng(const std::uint8_t* data, std::size_t size,
                                    const std::string& source) {
  detail::check_png_chunk_lengths(data, size, source);
  detail::PngImageGuard g;
  DLIVO_ENSURE(png_image_begin_read_from_memory(&g.image, data, size) != 0,
               source + ": byte 0: not a readable PNG: " + g.image.message);
  const bool color = (g.image.format & PNG_FORMAT_FLAG_COLOR) != 0;
  g.image.format = color ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  const std::size_t bytes = PNG_IMAGE_SIZE(g.image);
  DLIVO_ENSURE(g.image.width > 0 && g.image.height > 0 && bytes <= kMaxImageBytes,
               source + ": PNG size " + std::to_string(g.image.width) + "x" +
                   std::to_string(g.image.height) + " is empty or too large");
  DLIVO_ENSURE(bytes / kPngMaxExpansion <= size,
               source + ": PNG size " + std::to_string(g.image.width) + "x" +
                   std::to_string(g.image.height) + " cannot be encoded in " +
                   std::to_string(size) + " bytes (corrupt header)");
  Image img;
  img.width = static_cast<int>(g.image.width);
  img.height = static_cast<int>(g.image.height);
  img.channels = color ? 3 : 1;
  img.data.resize(bytes);
  DLIVO_ENSURE(png_image_finish_read(&g.image, nullptr, img.data.data(), 0, nullptr) != 0,
               source + ": corrupt PNG data: " + g.image.message);
  return img;
}

/// Decodes PNG bytes. Colour images (palette, RGB, RGBA) become 3-channel RGB, gray ones
/// 1-channel; 16-bit samples are reduced to 8 bits and alpha is composited on black.
/// `source` names the data in error messages (usually the file path).
inline Image decode_png(const std::uint8_t* data, std::size_t size, const std::string& source) {
#if defined(DLIVO_WITH_LIBDEFLATE)
  Image fast;
  if (detail::decode_png_fast(data, size, kMaxImageBytes, kPngMaxExpansion, fast)) return fast;
#endif
  return decode_png_with_libpng(data, size, source);
}

inline Image read_png(const std::filesystem::path& path) {
  std::vector<char> bytes;
  detail::read_file_bytes(path, bytes);
  return decode_png(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                    path.string());
}

/// Encodes an 8-bit gray (1), gray+alpha (2), RGB (3) or RGBA (4) image.
inline std::vector<std::uint8_t> encode_png(const Image& image,
                                            const std::string& source = "encode_png") {
  DLIVO_ENSURE(image.width > 0 && image.height > 0, source + ": empty image");
  DLIVO_ENSURE(image.channels >= 1 && image.channels <= 4, source + ": channels must be 1 to 4");
  const std::size_t expected = static_cast<std::size_t>(image.width) *
                               static_cast<std::size_t>(image.height) *
                               static_cast<std::size_t>(image.channels);
  DLIVO_ENSURE(image.data.size() == expected, source + ": image data holds " +
                                                  std::to_string(image.data.size()) +
                                                  " bytes, expected " + std::to_string(expected));
  detail::PngImageGuard g;
  g.image.width = static_cast<png_uint_32>(image.width);
  g.image.height = static_cast<png_uint_32>(image.height);
  static const png_uint_32 formats[] = {PNG_FORMAT_GRAY, PNG_FORMAT_GA, PNG_FORMAT_RGB,
                                        PNG_FORMAT_RGBA};
  g.image.format = formats[image.channels - 1];
  // One pass into a buffer of the largest size the encoding can take: asking libpng for the
  // size first (a null buffer) compresses the whole image twice.
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(g.image);
  std::vector<std::uint8_t> out(size);
  DLIVO_ENSURE(
      png_image_write_to_memory(&g.image, out.data(), &size, 0, image.data.data(), 0, nullptr) != 0,
      source + ": " + g.image.message);
  out.resize(size);
  return out;
}

/// Writes a PNG file atomically.
inline void write_png(const std::filesystem::path& path, const Image& image) {
  const std::vector<std::uint8_t> bytes = encode_png(image, path.string());
  detail::AtomicFile file(path);
  file.write(bytes.data(), bytes.size());
  file.commit();
}

}  // namespace dlivo::io
