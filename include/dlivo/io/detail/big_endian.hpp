// Big-endian integers in byte buffers (PNG chunk lengths and CRCs), read byte by byte so the
// host's byte order and the buffer's alignment do not matter.
#pragma once

#include <cstdint>

namespace dlivo::io::detail {

inline std::uint32_t read_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

}  // namespace dlivo::io::detail
