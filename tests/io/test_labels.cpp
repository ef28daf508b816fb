// Label files: round trip, atomic rewrite, revision in place, real ground truth, bad values.
#include <doctest/doctest.h>

#include <dlivo/io/labels.hpp>

#include "io_test_util.hpp"

using dlivo_test::expect_error;
using dlivo_test::TempDir;

TEST_CASE("labels round-trip and rewrites leave no temporary file") {
  TempDir dir("labels");
  std::vector<std::uint8_t> labels(1000);
  for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = static_cast<std::uint8_t>(i % 3);
  dlivo::io::write_labels(dir / "1.bin", labels);
  CHECK(dlivo::io::read_labels(dir / "1.bin") == labels);
  labels.assign(10, 1);
  dlivo::io::write_labels(dir / "1.bin", labels);  // a rewrite replaces the whole file
  CHECK(dlivo::io::read_labels(dir / "1.bin") == labels);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  CHECK(files == 1);
  dlivo::io::write_labels(dir / "empty.bin", {});
  CHECK(dlivo::io::read_labels(dir / "empty.bin").empty());
}

TEST_CASE("a revisable label file is whole after creation and after each revision") {
  TempDir dir("labels_revise");
  const auto path = dir / "7.bin";
  std::vector<std::uint8_t> labels(5000, 2);
  dlivo::io::RevisableLabelFile file(path, labels);
  CHECK(dlivo::io::read_labels(path) == labels);  // readable at once, before any revision
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = static_cast<std::size_t>(round); i < labels.size(); i += 3)
      labels[i] = static_cast<std::uint8_t>(round % 2);
    file.revise(labels);
    CHECK(dlivo::io::read_labels(path) == labels);  // seen while the file is still open
  }
  expect_error([&] { file.revise(std::vector<std::uint8_t>(4999, 0)); },
               {"7.bin", "4999 labels", "5000"});
  expect_error([&] { file.revise(std::vector<std::uint8_t>(5000, 9)); }, {"7.bin", "value 9"});
  CHECK(dlivo::io::read_labels(path) == labels);  // a rejected revision writes nothing
  file.close();
  CHECK(dlivo::io::read_labels(path) == labels);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  CHECK(files == 1);
}

TEST_CASE("the simulator's ground-truth labels read, one per scan point") {
  const auto root = dlivo_test::shared_data();
  if (root.empty()) return;
  const auto labels =
      dlivo::io::read_labels(root / "sim_office_walk/gt/labels/1700000000000000000.bin");
  CHECK(labels.size() == 32768);
  std::size_t dynamic = 0;
  for (auto l : labels) dynamic += l == 1;
  CHECK(dynamic > 0);
  CHECK(dynamic < labels.size());
}

TEST_CASE("bad label values are reported with their byte offset") {
  TempDir dir("labels_bad");
  dlivo_test::write_bytes(dir / "b.bin", std::string("\0\1\2\1\7\0", 6));
  expect_error([&] { dlivo::io::read_labels(dir / "b.bin"); },
               {"b.bin", "byte 4", "label value 7"});
  expect_error([&] { dlivo::io::write_labels(dir / "c.bin", {0, 3}); }, {"c.bin", "label 1"});
  CHECK_FALSE(std::filesystem::exists(dir / "c.bin"));
  expect_error([&] { dlivo::io::read_labels(dir / "none.bin"); }, {"none.bin", "no such file"});
}
