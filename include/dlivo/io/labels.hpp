// Per-point label files `labels/<stamp>.bin`: one uint8 per point of the scan, in scan order
// (0 static, 1 dynamic, 2 unknown). Labels of a scan are revised after the delayed
// re-evaluation while other tools may be reading the folder: a file is created atomically, and
// revised either atomically (write_labels again) or in place at the same size
// (RevisableLabelFile), so a reader never sees a missing, short or malformed file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/io/detail/output_file.hpp>
#include <dlivo/io/detail/text.hpp>

namespace dlivo::io {

/// Reads a label file; every byte must be 0, 1 or 2 (an error names the first bad offset).
inline std::vector<std::uint8_t> read_labels(const std::filesystem::path& path) {
  std::vector<char> bytes;
  detail::read_file_bytes(path, bytes);
  std::vector<std::uint8_t> out(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const auto v = static_cast<std::uint8_t>(bytes[i]);
    DLIVO_ENSURE(v <= 2, detail::at_byte(path, i,
                                         "label value " + std::to_string(v) +
                                             " is not 0 (static), 1 (dynamic) or 2 (unknown)"));
    out[i] = v;
  }
  return out;
}

namespace detail {
inline void check_label_values(const std::filesystem::path& path,
                               const std::vector<std::uint8_t>& labels) {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    DLIVO_ENSURE(labels[i] <= 2, path.string() + ": label " + std::to_string(i) + " has value " +
                                     std::to_string(labels[i]) + ", expected 0, 1 or 2");
  }
}
}  // namespace detail

/// Writes a label file atomically (temporary sibling + rename): a reader never sees half a file.
inline void write_labels(const std::filesystem::path& path,
                         const std::vector<std::uint8_t>& labels) {
  detail::check_label_values(path, labels);
  detail::AtomicFile file(path);
  file.write(labels.data(), labels.size());
  file.commit();
}

/// The label file of a scan whose labels are still being revised: created atomically, then
/// kept open and overwritten in place. A scan's label count never changes, so a reader sees
/// each label before or after a revision and the file always whole; a revision costs one
/// write, where an atomic rewrite creates, fills and renames a new file.
class RevisableLabelFile {
 public:
  RevisableLabelFile(const std::filesystem::path& path, const std::vector<std::uint8_t>& labels)
      : size_(labels.size()) {
    write_labels(path, labels);
    file_.open(path, "r+b");
  }

  /// Overwrites the file with `labels`, which must hold as many labels as it was created with.
  void revise(const std::vector<std::uint8_t>& labels) {
    const std::filesystem::path& path = file_.path();
    DLIVO_ENSURE(labels.size() == size_, path.string() + ": a revision holds " +
                                             std::to_string(labels.size()) + " labels, the scan " +
                                             std::to_string(size_));
    detail::check_label_values(path, labels);
    file_.seek(0);
    file_.write(labels.data(), labels.size());
    file_.flush();
  }

  /// Closes the file (reporting a failure); it stays as last revised.
  void close() { file_.close(); }

 private:
  std::size_t size_;
  detail::OutputFile file_;
};

}  // namespace dlivo::io
