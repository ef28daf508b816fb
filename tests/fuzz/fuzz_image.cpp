// libFuzzer target of image decoding (PNG through libpng, JPEG through libjpeg), the path of
// camera files and of compressed images in bags: decode from memory, check the buffer shape.
// With libdeflate, PNG's fast path is checked against libpng: whatever it accepts, libpng
// must decode to the same pixels.
#include <dlivo/io/image.hpp>

#include <cstdint>
#include <vector>

#include "fuzz_util.hpp"

#if defined(DLIVO_WITH_LIBDEFLATE)
namespace {
/// Whatever the fast path accepts, libpng must decode to the same pixels.
void check_fast_path(const std::uint8_t* data, std::size_t size) {
  dlivo::Image fast;
  if (!dlivo::io::detail::decode_png_fast(data, size, dlivo::io::kMaxImageBytes,
                                          dlivo::io::kPngMaxExpansion, fast))
    return;
  dlivo::Image reference;
  if (!dlivo_fuzz::accepts(
          [&] { reference = dlivo::io::decode_png_with_libpng(data, size, "fuzz"); }))
    dlivo_fuzz::violated("the PNG fast path decoded a file libpng refuses");
  if (reference.width != fast.width || reference.height != fast.height ||
      reference.channels != fast.channels || reference.data != fast.data)
    dlivo_fuzz::violated("the PNG fast path and libpng decode different pixels");
}

/// The bytes with the CRC of every whole chunk after the signature recomputed.
std::vector<std::uint8_t> with_fixed_crcs(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> out(data, data + size);
  for (std::size_t p = 8; p + 12 <= size;) {
    const std::uint32_t len = dlivo::io::detail::read_be32(data + p);
    if (len > size - p - 12) break;
    const std::uint32_t crc = libdeflate_crc32(0, data + p + 4, len + 4);
    for (int b = 0; b < 4; ++b)
      out[p + 8 + len + static_cast<std::size_t>(b)] =
          static_cast<std::uint8_t>(crc >> (24 - 8 * b));
    p += 12 + static_cast<std::size_t>(len);
  }
  return out;
}
}  // namespace
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#if defined(DLIVO_WITH_LIBDEFLATE)
  // Random mutations break chunk CRCs, which send a file off the fast path at once: the
  // differential check also runs on a copy whose CRCs are made right again.
  check_fast_path(data, size);
  const std::vector<std::uint8_t> fixed = with_fixed_crcs(data, size);
  check_fast_path(fixed.data(), fixed.size());
#endif
  dlivo::Image img;
  if (!dlivo_fuzz::accepts([&] { img = dlivo::io::decode_image(data, size, "fuzz"); })) return 0;
  if (img.width <= 0 || img.height <= 0 || (img.channels != 1 && img.channels != 3) ||
      img.data.size() !=
          std::size_t(img.width) * std::size_t(img.height) * std::size_t(img.channels))
    dlivo_fuzz::violated("decoded image has an inconsistent shape");
  return 0;
}
