// Coloured point clouds as PLY files: binary little-endian writing (x y z float, red green blue
// uchar, optionally a double `color_time`: the stamp of the image a colour came from), a
// streaming writer whose file is valid after every flush, and a reader for ascii and binary
// vertex data with any property types.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/io/detail/output_file.hpp>
#include <dlivo/io/detail/pcd_data.hpp>
#include <dlivo/io/detail/text.hpp>

namespace dlivo::io {

/// Points with optional per-point colours (`colors` empty, or one per point) and colour
/// sources (`color_times` empty, or one per point: the stamp of the camera image the colour
/// was taken from [s], 0 where it is not a camera colour).
struct PlyCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::vector<double> color_times;
};

namespace detail {

/// Digits of the vertex count in files we write: fixed width so it can be patched in place.
inline constexpr int kPlyCountDigits = 10;

inline std::string ply_header(std::size_t count, bool color_times = false) {
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%0*zu", kPlyCountDigits, count);
  return std::string(
             "ply\nformat binary_little_endian 1.0\ncomment written by dlivo\nelement vertex ") +
         digits +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\n" +
         (color_times ? "property double color_time\n" : "") + "end_header\n";
}

/// Bytes of one vertex record we write.
inline constexpr std::size_t ply_vertex_bytes(bool color_times) {
  return color_times ? 23 : 15;
}

inline void append_ply_vertex(std::vector<char>& out, const Eigen::Vector3f& p,
                              const std::array<std::uint8_t, 3>& c) {
  char rec[15];
  store_le<float>(rec, p.x());
  store_le<float>(rec + 4, p.y());
  store_le<float>(rec + 8, p.z());
  std::memcpy(rec + 12, c.data(), 3);
  out.insert(out.end(), rec, rec + 15);
}

inline void append_ply_color_time(std::vector<char>& out, double t) {
  char rec[8];
  store_le<double>(rec, t);
  out.insert(out.end(), rec, rec + 8);
}

inline constexpr std::array<std::uint8_t, 3> kPlyDefaultColor{255, 255, 255};

}  // namespace detail

/// Writes a cloud (white where `colors` is empty; with a color_time property when
/// `color_times` is not) atomically.
inline void write_ply(const std::filesystem::path& path, const PlyCloud& cloud) {
  DLIVO_ENSURE(cloud.colors.empty() || cloud.colors.size() == cloud.points.size(),
               path.string() + ": " + std::to_string(cloud.colors.size()) + " colours for " +
                   std::to_string(cloud.points.size()) + " points");
  DLIVO_ENSURE(cloud.color_times.empty() || cloud.color_times.size() == cloud.points.size(),
               path.string() + ": " + std::to_string(cloud.color_times.size()) +
                   " colour times for " + std::to_string(cloud.points.size()) + " points");
  const bool times = !cloud.color_times.empty();
  std::vector<char> body;
  body.reserve(cloud.points.size() * detail::ply_vertex_bytes(times));
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    detail::append_ply_vertex(body, cloud.points[i],
                              cloud.colors.empty() ? detail::kPlyDefaultColor : cloud.colors[i]);
    if (times) detail::append_ply_color_time(body, cloud.color_times[i]);
  }
  detail::AtomicFile file(path);
  file.write(detail::ply_header(cloud.points.size(), times));
  file.write(body.data(), body.size());
  file.commit();
}

/// Appends points to a PLY file. `flush()` first writes the buffered vertices, then patches
/// the fixed-width vertex count in the header, so the file on disk is always a valid PLY
/// holding every point flushed so far (at worst a few trailing vertices not yet counted).
class PlyStreamWriter {
 public:
  PlyStreamWriter() = default;
  explicit PlyStreamWriter(const std::filesystem::path& path, bool color_times = false) {
    open(path, color_times);
  }
  PlyStreamWriter(const PlyStreamWriter&) = delete;
  PlyStreamWriter& operator=(const PlyStreamWriter&) = delete;
  ~PlyStreamWriter() {
    // A destructor must not throw; call close() to see write errors.
    dlivo::detail::swallow_errors([this] { close(); });
  }

  /// With `color_times`, every vertex carries the color_time property (append's third
  /// argument).
  void open(const std::filesystem::path& path, bool color_times = false) {
    out_.open(path, "wb");
    color_times_ = color_times;
    record_ = detail::ply_vertex_bytes(color_times);
    const std::string header = detail::ply_header(0, color_times);
    count_offset_ = static_cast<long>(header.find("element vertex ") + 15);
    out_.write(header);
    out_.flush();
    written_ = 0;
    buffer_.clear();
  }
  bool is_open() const { return out_.is_open(); }

  /// Append a point; `color_time` [s] is written only by a writer opened with colour times.
  void append(const Eigen::Vector3f& p,
              const std::array<std::uint8_t, 3>& color = detail::kPlyDefaultColor,
              double color_time = 0.0) {
    DLIVO_ENSURE(out_.is_open(), "PlyStreamWriter::append on a closed writer");
    detail::append_ply_vertex(buffer_, p, color);
    if (color_times_) detail::append_ply_color_time(buffer_, color_time);
  }
  /// Points appended so far (flushed or not).
  std::size_t size() const { return written_ + buffer_.size() / record_; }

  void flush() {
    DLIVO_ENSURE(out_.is_open(), "PlyStreamWriter::flush on a closed writer");
    if (!buffer_.empty()) {
      out_.seek(-1);
      out_.write(buffer_.data(), buffer_.size());
      out_.flush();
      written_ += buffer_.size() / record_;
      buffer_.clear();
    }
    char digits[32];
    std::snprintf(digits, sizeof(digits), "%0*zu", detail::kPlyCountDigits, written_);
    out_.seek(count_offset_);
    out_.write(digits, detail::kPlyCountDigits);
    out_.flush();
  }
  void close() {
    if (!out_.is_open()) return;
    flush();
    out_.close();
  }

 private:
  detail::OutputFile out_;
  std::vector<char> buffer_;
  std::size_t written_ = 0;
  long count_offset_ = 0;
  bool color_times_ = false;
  std::size_t record_ = detail::ply_vertex_bytes(false);
};

namespace detail {

struct PlyProperty {
  std::string name;
  char type = 'F';  // PCD-style class: I, U, F
  std::size_t size = 4;
  bool is_list = false;
  char count_type = 'U';
  std::size_t count_size = 1;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

inline bool ply_scalar_type(std::string_view t, char& type, std::size_t& size) {
  struct Entry {
    const char* a;
    const char* b;
    char type;
    std::size_t size;
  };
  static const Entry table[] = {{"char", "int8", 'I', 1},     {"uchar", "uint8", 'U', 1},
                                {"short", "int16", 'I', 2},   {"ushort", "uint16", 'U', 2},
                                {"int", "int32", 'I', 4},     {"uint", "uint32", 'U', 4},
                                {"float", "float32", 'F', 4}, {"double", "float64", 'F', 8}};
  for (const auto& e : table) {
    if (t == e.a || t == e.b) {
      type = e.type;
      size = e.size;
      return true;
    }
  }
  return false;
}

template <typename T>
T load_ordered(const char* p, bool big_endian) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  const bool swap = !big_endian;
#else
  const bool swap = big_endian;
#endif
  char b[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = swap ? p[sizeof(T) - 1 - i] : p[i];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

inline double ply_binary_value(const char* p, char type, std::size_t size, bool big) {
  switch (type) {
    case 'F':
      return size == 4 ? static_cast<double>(load_ordered<float>(p, big))
                       : load_ordered<double>(p, big);
    case 'I':
      switch (size) {
        case 1:
          return static_cast<std::int8_t>(*p);
        case 2:
          return load_ordered<std::int16_t>(p, big);
        default:
          return load_ordered<std::int32_t>(p, big);
      }
    default:
      switch (size) {
        case 1:
          return static_cast<std::uint8_t>(*p);
        case 2:
          return load_ordered<std::uint16_t>(p, big);
        default:
          return load_ordered<std::uint32_t>(p, big);
      }
  }
}

inline std::uint8_t ply_color_channel(double v, char type) {
  // Float colours are in [0, 1] by convention, integer ones in [0, 255].
  const double scaled = type == 'F' ? v * 255.0 : v;
  if (!(scaled > 0.0)) return 0;
  return static_cast<std::uint8_t>(std::min(255.0, std::round(scaled)));
}

}  // namespace detail

/// Reads the vertex element of a PLY file (ascii, binary little or big endian): x y z of any
/// numeric type, red green blue and color_time when present. Other elements are skipped.
inline PlyCloud read_ply(const std::filesystem::path& path) {
  std::vector<char> file;
  detail::read_file_bytes(path, file);
  const std::string_view bytes(file.data(), file.size());
  detail::LineCursor cursor(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  DLIVO_ENSURE(cursor.next(line) && detail::trim(line) == "ply",
               detail::at_line(path, 1, "not a PLY file (first line is not 'ply')"));
  enum class Format { kAscii, kLittle, kBig } format = Format::kAscii;
  bool have_format = false, have_end = false;
  std::vector<detail::PlyElement> elements;
  while (!have_end && cursor.next(line)) {
    const std::size_t n = cursor.line_number();
    detail::split(detail::trim(line), ' ', tok);
    if (tok.empty() || tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      DLIVO_ENSURE(tok.size() == 3, detail::at_line(path, n, "format line needs 2 values"));
      if (tok[1] == "ascii") {
        format = Format::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        format = Format::kLittle;
      } else if (tok[1] == "binary_big_endian") {
        format = Format::kBig;
      } else {
        DLIVO_ENSURE(false,
                     detail::at_line(path, n, "unknown format '" + std::string(tok[1]) + "'"));
      }
      have_format = true;
    } else if (tok[0] == "element") {
      DLIVO_ENSURE(tok.size() == 3,
                   detail::at_line(path, n, "element line needs a name and a count"));
      std::uint64_t count = 0;
      DLIVO_ENSURE(detail::parse_uint64(tok[2], count) && count <= (std::uint64_t{1} << 32),
                   detail::at_line(path, n, "bad element count '" + std::string(tok[2]) + "'"));
      elements.push_back({std::string(tok[1]), static_cast<std::size_t>(count), {}});
    } else if (tok[0] == "property") {
      DLIVO_ENSURE(!elements.empty(), detail::at_line(path, n, "property before any element"));
      detail::PlyProperty prop;
      bool ok = false;
      if (tok.size() == 5 && tok[1] == "list") {
        prop.is_list = true;
        ok = detail::ply_scalar_type(tok[2], prop.count_type, prop.count_size) &&
             prop.count_type != 'F' && detail::ply_scalar_type(tok[3], prop.type, prop.size);
        prop.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        ok = detail::ply_scalar_type(tok[1], prop.type, prop.size);
        prop.name = std::string(tok[2]);
      }
      DLIVO_ENSURE(ok, detail::at_line(path, n, "bad property line '" + std::string(line) + "'"));
      elements.back().properties.push_back(prop);
    } else if (tok[0] == "end_header") {
      have_end = true;
    } else {
      DLIVO_ENSURE(
          false, detail::at_line(path, n, "unknown header keyword '" + std::string(tok[0]) + "'"));
    }
  }
  DLIVO_ENSURE(have_format, path.string() + ": PLY header has no format line");
  DLIVO_ENSURE(have_end, path.string() + ": PLY header has no end_header line");

  PlyCloud cloud;
  std::size_t pos = cursor.offset();  // binary read position
  std::size_t data_line = cursor.line_number();
  for (const auto& el : elements) {
    const bool is_vertex = el.name == "vertex";
    int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1, it = -1;
    for (std::size_t k = 0; k < el.properties.size(); ++k) {
      const auto& nm = el.properties[k].name;
      const int kk = static_cast<int>(k);
      if (el.properties[k].is_list) continue;
      if (nm == "x") ix = kk;
      if (nm == "y") iy = kk;
      if (nm == "z") iz = kk;
      if (nm == "red") ir = kk;
      if (nm == "green") ig = kk;
      if (nm == "blue") ib = kk;
      if (nm == "color_time") it = kk;
    }
    if (is_vertex) {
      DLIVO_ENSURE(ix >= 0 && iy >= 0 && iz >= 0,
                   path.string() + ": vertex element lacks an x, y or z property");
    }
    if (format != Format::kAscii && el.properties.empty()) continue;  // occupies no bytes
    if (is_vertex) {
      // Reserve only what the rest of the file can hold (an ascii item takes at least one
      // byte, a binary one its fixed part): a corrupt count then fails where the data ends
      // instead of allocating for it.
      std::size_t min_item = 1;
      if (format != Format::kAscii) {
        min_item = 0;
        for (const auto& prop : el.properties)
          min_item += prop.is_list ? prop.count_size : prop.size;
      }
      const std::size_t remaining =
          format == Format::kAscii ? bytes.size() - cursor.offset() : file.size() - pos;
      const std::size_t fits = std::min(el.count, remaining / min_item);
      cloud.points.reserve(fits);
      if (ir >= 0 && ig >= 0 && ib >= 0) cloud.colors.reserve(fits);
      if (it >= 0) cloud.color_times.reserve(fits);
    }
    std::vector<double> vals(el.properties.size(), 0.0);
    for (std::size_t i = 0; i < el.count; ++i) {
      if (format == Format::kAscii) {
        DLIVO_ENSURE(cursor.next(line),
                     detail::at_line(path, data_line + 1,
                                     "truncated ascii data in element '" + el.name + "'"));
        data_line = cursor.line_number();
        detail::split(detail::trim(line), ' ', tok);
        std::size_t t = 0;
        for (std::size_t k = 0; k < el.properties.size(); ++k) {
          const auto& prop = el.properties[k];
          if (prop.is_list) {
            std::uint64_t c = 0;
            DLIVO_ENSURE(t < tok.size() && detail::parse_uint64(tok[t], c),
                         detail::at_line(path, data_line, "bad list count"));
            ++t;
            DLIVO_ENSURE(c <= tok.size() - t,
                         detail::at_line(path, data_line, "list runs past the line"));
            t += static_cast<std::size_t>(c);
            continue;
          }
          DLIVO_ENSURE(t < tok.size() && detail::parse_double(tok[t], vals[k]),
                       detail::at_line(path, data_line,
                                       "missing or bad value for property '" + prop.name + "'"));
          ++t;
        }
      } else {
        const bool big = format == Format::kBig;
        for (std::size_t k = 0; k < el.properties.size(); ++k) {
          const auto& prop = el.properties[k];
          if (prop.is_list) {
            DLIVO_ENSURE(file.size() - pos >= prop.count_size,
                         detail::at_byte(path, pos, "truncated list count"));
            const double c =
                detail::ply_binary_value(file.data() + pos, prop.count_type, prop.count_size, big);
            DLIVO_ENSURE(c >= 0, detail::at_byte(path, pos, "negative list count"));
            pos += prop.count_size;
            const auto items = static_cast<std::size_t>(c);
            DLIVO_ENSURE(items <= (file.size() - pos) / prop.size,
                         detail::at_byte(path, pos, "truncated list data"));
            pos += items * prop.size;
            continue;
          }
          DLIVO_ENSURE(
              file.size() - pos >= prop.size,
              detail::at_byte(path, pos,
                              "truncated binary data in element '" + el.name + "' (item " +
                                  std::to_string(i) + " of " + std::to_string(el.count) + ")"));
          vals[k] = detail::ply_binary_value(file.data() + pos, prop.type, prop.size, big);
          pos += prop.size;
        }
      }
      if (is_vertex) {
        cloud.points.emplace_back(detail::to_float(vals[ix]), detail::to_float(vals[iy]),
                                  detail::to_float(vals[iz]));
        if (ir >= 0 && ig >= 0 && ib >= 0) {
          cloud.colors.push_back({detail::ply_color_channel(vals[ir], el.properties[ir].type),
                                  detail::ply_color_channel(vals[ig], el.properties[ig].type),
                                  detail::ply_color_channel(vals[ib], el.properties[ib].type)});
        }
        if (it >= 0) cloud.color_times.push_back(vals[it]);
      }
    }
    if (is_vertex) break;  // nothing after the vertices is needed
  }
  return cloud;
}

}  // namespace dlivo::io
