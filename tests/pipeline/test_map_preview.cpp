// map_preview.png of dlivo_run: one colour per ground cell (a camera colour over the intensity
// gray, then the higher point), nothing above the ceiling cut or before the first pose, and
// the picture's pixels where the geometry puts them.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "../../examples/dlivo_run/map_preview.hpp"

namespace {
dlivo::map::ColoredPoint point(float x, float y, float z, std::uint8_t r, std::uint8_t g,
                               std::uint8_t b, bool camera) {
  dlivo::map::ColoredPoint p;
  p.p = Eigen::Vector3f(x, y, z);
  p.rgb = {r, g, b};
  p.color_stamp_ns = camera ? 5 : 0;
  return p;
}
/// The preview as written to a PNG file and read back (the file is removed again).
dlivo::Image written(const dlivo_run::MapPreview& preview, const std::string& name) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / (name + "_" + std::to_string(getpid()) + ".png");
  REQUIRE(preview.write(file));
  dlivo::Image img = dlivo::io::read_png(file);
  std::filesystem::remove(file);
  return img;
}
std::array<std::uint8_t, 3> pixel(const dlivo::Image& img, int x, int y) {
  const std::size_t i = (static_cast<std::size_t>(y) * img.width + x) * 3;
  return {img.data[i], img.data[i + 1], img.data[i + 2]};
}
}  // namespace

TEST_CASE("the map preview keeps the best colour per cell and draws it in place") {
  dlivo_run::MapPreview preview(0.5, 0.8);  // 0.5 m cells, ceiling 0.8 m above the first pose
  preview.add_point(point(1.2f, 0.3f, 0.5f, 9, 9, 9, false));  // before any pose: left out
  CHECK(preview.cells() == 0);
  preview.add_pose(Eigen::Vector3d(0.0, 0.0, 1.0));
  preview.add_point(point(1.2f, 0.3f, 0.5f, 100, 100, 100, false));
  preview.add_point(point(1.1f, 0.4f, 0.2f, 200, 0, 0, true));       // camera beats gray
  preview.add_point(point(1.2f, 0.3f, 1.0f, 120, 120, 120, false));  // gray never beats camera
  preview.add_point(point(1.3f, 0.2f, 0.9f, 0, 0, 200, true));       // the higher camera colour
  preview.add_point(point(1.2f, 0.3f, 1.9f, 0, 255, 0, true));       // above the ceiling cut
  preview.add_point(point(-2.8f, 2.3f, 0.0f, 50, 50, 50, false));
  preview.add_point(point(1.0e7f, 0.0f, 0.0f, 1, 2, 3, false));  // beyond any cell key
  CHECK(preview.cells() == 2);

  const dlivo::Image img = written(preview, "dlivo_preview");
  // Cell centres (1.25, 0.25) and (-2.75, 2.25), the pose at the origin: the picture spans
  // x -3.75 .. 2.25 and y -1 .. 3.25 m at 8 px/m (4 x 4 pixels per cell).
  REQUIRE(img.width == 48);
  REQUIRE(img.height == 34);
  CHECK(pixel(img, 40, 24) == std::array<std::uint8_t, 3>{0, 0, 200});
  CHECK(pixel(img, 8, 8) == std::array<std::uint8_t, 3>{50, 50, 50});
  CHECK(pixel(img, 30, 26) == std::array<std::uint8_t, 3>{40, 255, 40});  // the start
  CHECK(pixel(img, 20, 5) == std::array<std::uint8_t, 3>{24, 24, 24});    // background
}

TEST_CASE("a full map preview still updates its cells and takes no new ones") {
  dlivo_run::MapPreview preview(0.5, 0.8, 1);  // room for one cell
  preview.add_pose(Eigen::Vector3d::Zero());
  preview.add_point(point(0.1f, 0.1f, 0.0f, 10, 10, 10, false));
  preview.add_point(point(3.1f, 0.1f, 0.0f, 20, 20, 20, false));  // a second cell: no room
  preview.add_point(point(0.2f, 0.2f, 0.3f, 30, 30, 30, true));   // the first cell, better
  CHECK(preview.cells() == 1);
  const dlivo::Image img = written(preview, "dlivo_preview_full");
  // Cell centre (0.25, 0.25), the pose at the origin: x -1 .. 1.25, y -1 .. 1.25 m, 8 px/m.
  REQUIRE(img.width == 18);
  CHECK(pixel(img, 10, 6) == std::array<std::uint8_t, 3>{30, 30, 30});  // clear of the start
}
