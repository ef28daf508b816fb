// PLY clouds: round trip, the streaming writer's always-valid file, other layouts, bad input.
#include <doctest/doctest.h>

#include <cstring>

#include <dlivo/io/ply.hpp>

#include "io_test_util.hpp"

using dlivo_test::expect_error;
using dlivo_test::TempDir;

namespace {
dlivo::io::PlyCloud make_cloud(std::size_t n) {
  dlivo::io::PlyCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(0.5f * i, -1.0f * i, 1e-3f * i);
    c.colors.push_back({static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(2 * i),
                        static_cast<std::uint8_t>(255 - i)});
  }
  return c;
}
}  // namespace

TEST_CASE("a PLY cloud round-trips and has the documented header") {
  TempDir dir("ply");
  const auto c = make_cloud(100);
  dlivo::io::write_ply(dir / "m.ply", c);
  const std::string text = dlivo_test::read_text(dir / "m.ply");
  CHECK(text.find("format binary_little_endian 1.0\n") != std::string::npos);
  CHECK(text.find("element vertex 0000000100\n") != std::string::npos);
  CHECK(text.find("property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n") !=
        std::string::npos);
  CHECK(text.size() == text.find("end_header\n") + 11 + 100 * 15);
  const auto back = dlivo::io::read_ply(dir / "m.ply");
  CHECK(back.points == c.points);
  CHECK(back.colors == c.colors);

  dlivo::io::PlyCloud gray;
  gray.points = c.points;
  dlivo::io::write_ply(dir / "g.ply", gray);
  CHECK(dlivo::io::read_ply(dir / "g.ply").colors[3] == std::array<std::uint8_t, 3>{255, 255, 255});
}

TEST_CASE("the stream writer keeps a valid file after every flush") {
  TempDir dir("ply_stream");
  const auto c = make_cloud(50);
  dlivo::io::PlyStreamWriter w(dir / "s.ply");
  CHECK(dlivo::io::read_ply(dir / "s.ply").points.empty());
  for (int i = 0; i < 20; ++i) w.append(c.points[i], c.colors[i]);
  CHECK(w.size() == 20);
  w.flush();
  auto mid = dlivo::io::read_ply(dir / "s.ply");
  CHECK(mid.points.size() == 20);
  for (int i = 20; i < 50; ++i) w.append(c.points[i], c.colors[i]);
  // Not flushed yet: the file still reads as the 20 points of the last flush.
  CHECK(dlivo::io::read_ply(dir / "s.ply").points.size() == 20);
  w.close();
  const auto all = dlivo::io::read_ply(dir / "s.ply");
  CHECK(all.points == c.points);
  CHECK(all.colors == c.colors);
}

TEST_CASE("colour times: a double color_time per vertex, written and read back") {
  TempDir dir("ply_times");
  auto c = make_cloud(30);
  for (std::size_t i = 0; i < c.points.size(); ++i)
    c.color_times.push_back(i % 3 == 0 ? 0.0 : 1700000000.1 + 0.1 * static_cast<double>(i));
  dlivo::io::write_ply(dir / "t.ply", c);
  const std::string text = dlivo_test::read_text(dir / "t.ply");
  CHECK(text.find("property uchar blue\nproperty double color_time\nend_header\n") !=
        std::string::npos);
  CHECK(text.size() == text.find("end_header\n") + 11 + 30 * 23);
  const auto back = dlivo::io::read_ply(dir / "t.ply");
  CHECK(back.points == c.points);
  CHECK(back.colors == c.colors);
  CHECK(back.color_times == c.color_times);  // doubles written as doubles: exact

  // The stream writer with times: the same file, valid after every flush.
  dlivo::io::PlyStreamWriter w(dir / "s.ply", /*color_times=*/true);
  for (std::size_t i = 0; i < 10; ++i) w.append(c.points[i], c.colors[i], c.color_times[i]);
  w.flush();
  CHECK(dlivo::io::read_ply(dir / "s.ply").color_times.size() == 10);
  for (std::size_t i = 10; i < 30; ++i) w.append(c.points[i], c.colors[i], c.color_times[i]);
  CHECK(w.size() == 30);
  w.close();
  CHECK(dlivo_test::read_text(dir / "s.ply") == text);

  // Without the property the reader leaves color_times empty; a size mismatch is refused.
  CHECK(dlivo::io::read_ply(dir / "s.ply").color_times.size() == 30);
  c.color_times.clear();
  dlivo::io::write_ply(dir / "n.ply", c);
  CHECK(dlivo::io::read_ply(dir / "n.ply").color_times.empty());
  c.color_times.assign(5, 1.0);
  expect_error([&] { dlivo::io::write_ply(dir / "bad.ply", c); },
               {"bad.ply", "5 colour times for 30 points"});
}

TEST_CASE("PLY files of other writers: ascii, doubles, float colours, faces, big endian") {
  TempDir dir("ply_other");
  dlivo_test::write_text(dir / "a.ply",
                         "ply\nformat ascii 1.0\ncomment x\nelement vertex 2\nproperty double x\n"
                         "property double y\nproperty double z\nproperty float red\n"
                         "property float green\nproperty float blue\nproperty float nx\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "1 2 3 1 0.5 0 9\n-1 -2 -3.5 0 0 0 9\n3 0 1 1\n");
  const auto a = dlivo::io::read_ply(dir / "a.ply");
  REQUIRE(a.points.size() == 2);
  CHECK(a.points[1] == Eigen::Vector3f(-1, -2, -3.5f));
  CHECK(a.colors[0] == std::array<std::uint8_t, 3>{255, 128, 0});

  // Faces first, then big-endian int16 vertices.
  std::string b =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int idx\n"
      "element vertex 1\nproperty short x\nproperty short y\nproperty short z\nend_header\n";
  b += std::string("\x02\x00\x00\x00\x01\x00\x00\x00\x02", 9);
  b += std::string("\x00\x05\xff\xfe\x01\x00", 6);
  dlivo_test::write_bytes(dir / "b.ply", b);
  const auto bb = dlivo::io::read_ply(dir / "b.ply");
  REQUIRE(bb.points.size() == 1);
  CHECK(bb.points[0] == Eigen::Vector3f(5, -2, 256));
  CHECK(bb.colors.empty());
}

TEST_CASE("malformed PLY files name the file and the line or byte") {
  TempDir dir("ply_bad");
  const auto p = dir / "m.ply";
  dlivo_test::write_text(p, "plx\n");
  expect_error([&] { dlivo::io::read_ply(p); }, {"m.ply", "line 1", "not a PLY"});
  dlivo_test::write_text(p,
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n");
  expect_error([&] { dlivo::io::read_ply(p); }, {"m.ply", "line 4", "bad property"});
  dlivo_test::write_text(
      p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  expect_error([&] { dlivo::io::read_ply(p); }, {"m.ply", "lacks an x, y or z"});
  dlivo_test::write_text(p,
                         "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                         "property float y\nproperty float z\nend_header\n1 2 3\n");
  expect_error([&] { dlivo::io::read_ply(p); }, {"m.ply", "line 9", "truncated ascii"});
  dlivo_test::write_text(p,
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                         "property float y\nproperty float z\n");
  expect_error([&] { dlivo::io::read_ply(p); }, {"m.ply", "no end_header"});
  const auto c = make_cloud(3);
  dlivo::io::write_ply(p, c);
  std::string bytes = dlivo_test::read_text(p);
  const std::size_t header = bytes.find("end_header\n") + 11;
  dlivo_test::write_bytes(p, bytes.substr(0, bytes.size() - 2));
  expect_error(
      [&] { dlivo::io::read_ply(p); },
      {"m.ply", ("byte " + std::to_string(header + 2 * 15 + 13)).c_str(), "truncated binary"});
  dlivo::io::PlyCloud mismatch = c;
  mismatch.colors.pop_back();
  expect_error([&] { dlivo::io::write_ply(p, mismatch); }, {"m.ply", "2 colours for 3 points"});
}
