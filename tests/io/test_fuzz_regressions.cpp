// Regressions of the reader bugs found with the fuzz targets (tests/fuzz, docs/robustness.md):
// header counts that allocated far beyond the file size, and values a reader accepted but the
// matching writer could not write back. Each case also checks the legitimate extreme still reads.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <zlib.h>

#include <dlivo/io.hpp>
#include <dlivo/io/calib_yaml.hpp>
#include <dlivo/io/image.hpp>

#include "io_test_util.hpp"

// A named namespace: the io tests are compiled as one unity translation unit.
namespace fuzz_regression {

using dlivo_test::expect_error;
using dlivo_test::TempDir;
using dlivo_test::write_bytes;
using dlivo_test::write_text;

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k) s[static_cast<std::size_t>(k)] = static_cast<char>(v >> (8 * k));
  return s;
}

std::string be32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k)
    s[static_cast<std::size_t>(k)] = static_cast<char>(v >> (8 * (3 - k)));
  return s;
}

/// A JPEG of `img` from libjpeg's encoder (baseline or progressive).
std::vector<std::uint8_t> jpeg_of(const dlivo::Image& img, bool progressive) {
  jpeg_compress_struct cinfo;
  jpeg_error_mgr jerr;
  cinfo.err = jpeg_std_error(&jerr);
  jpeg_create_compress(&cinfo);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&cinfo, &buffer, &size);
  cinfo.image_width = static_cast<JDIMENSION>(img.width);
  cinfo.image_height = static_cast<JDIMENSION>(img.height);
  cinfo.input_components = img.channels;
  cinfo.in_color_space = img.channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, 75, TRUE);
  if (progressive) jpeg_simple_progression(&cinfo);
  jpeg_start_compress(&cinfo, TRUE);
  const std::size_t stride = static_cast<std::size_t>(img.width) * img.channels;
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<std::uint8_t*>(img.data.data()) + cinfo.next_scanline * stride;
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::vector<std::uint8_t> out(buffer, buffer + size);
  std::free(buffer);
  return out;
}

dlivo::Image flat(int w, int h, int channels, std::uint8_t value) {
  dlivo::Image img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  img.data.assign(static_cast<std::size_t>(w) * h * channels, value);
  return img;
}

/// Overwrites the height and width of the first SOF0/SOF2 segment.
void patch_jpeg_size(std::vector<std::uint8_t>& jpg, std::uint16_t w, std::uint16_t h) {
  for (std::size_t i = 2; i + 9 < jpg.size(); ++i) {
    if (jpg[i] == 0xFF && (jpg[i + 1] == 0xC0 || jpg[i + 1] == 0xC2)) {
      jpg[i + 5] = static_cast<std::uint8_t>(h >> 8);
      jpg[i + 6] = static_cast<std::uint8_t>(h & 0xFF);
      jpg[i + 7] = static_cast<std::uint8_t>(w >> 8);
      jpg[i + 8] = static_cast<std::uint8_t>(w & 0xFF);
      return;
    }
  }
  FAIL("no SOF0/SOF2 marker in the test JPEG");
}

}  // namespace fuzz_regression

using namespace fuzz_regression;

TEST_CASE("PCD: a header count the data cannot hold fails before allocating (ascii)") {
  // Before the fix: 100 million points of 3 doubles allocated 2.4 GB for a 6-byte data section.
  TempDir dir("fz_pcd_ascii");
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH ";
  write_text(dir / "big.pcd", head + "100000000\nDATA ascii\n1 2 3\n");
  expect_error([&] { dlivo::io::read_pcd_xyz(dir / "big.pcd"); },
               {"big.pcd", "line 6", "cannot hold the 100000000 points"});
  // The bound is one byte per value: the tightest legal file ("1 2 3" per line) still reads.
  std::string body;
  for (int i = 0; i < 50; ++i) body += "1 2 3\n";
  write_text(dir / "ok.pcd", head + "50\nDATA ascii\n" + body);
  CHECK(dlivo::io::read_pcd_xyz(dir / "ok.pcd").size() == 50);
}

TEST_CASE("PCD: a declared uncompressed size beyond LZF's expansion fails before allocating") {
  // Before the fix: a 95-byte file declaring 4 GB of records allocated 4 GB.
  TempDir dir("fz_pcd_lzf");
  const std::size_t points = 178956970;  // * 24 bytes = 4294967280, fits the uint32 prefix
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH " +
                           std::to_string(points) + "\nDATA binary_compressed\n";
  write_bytes(dir / "big.pcd",
              head + le32(1) + le32(static_cast<std::uint32_t>(points * 24)) + std::string(1, 0));
  expect_error(
      [&] { dlivo::io::read_pcd_xyz(dir / "big.pcd"); },
      {"big.pcd", "1 compressed bytes cannot decode to the 4294967280 bytes", "at most 88 times"});
  // Our own encoder on constant data reaches nearly the bound (264 bytes per 3) and must pass.
  std::vector<Eigen::Vector3f> zeros(20000, Eigen::Vector3f::Zero());
  dlivo::io::write_pcd_xyz(dir / "zeros.pcd", zeros, dlivo::io::PcdEncoding::kBinaryCompressed);
  const auto file_size = std::filesystem::file_size(dir / "zeros.pcd");
  CHECK(file_size * 50 < zeros.size() * 12);  // really compressed more than 50 times
  CHECK(dlivo::io::read_pcd_xyz(dir / "zeros.pcd") == zeros);
}

TEST_CASE("PLY: element counts beyond the file fail with dlivo::Error, not std::bad_alloc") {
  TempDir dir("fz_ply");
  const std::string props = "property float x\nproperty float y\nproperty float z\nend_header\n";
  // Before the fix: 2^32 ascii vertices threw std::bad_alloc (48 GB), 2e8 binary ones
  // reserved 2.4 GB. Now only what the file can hold is reserved and the read fails where
  // the data ends.
  write_text(dir / "a.ply",
             "ply\nformat ascii 1.0\nelement vertex 4294967296\n" + props + "1 2 3\n");
  expect_error([&] { dlivo::io::read_ply(dir / "a.ply"); },
               {"a.ply", "line 9", "truncated ascii data in element 'vertex'"});
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 200000000\n" + props;
  write_text(dir / "b.ply", head + "12345678");
  expect_error([&] { dlivo::io::read_ply(dir / "b.ply"); },
               {"b.ply", ("byte " + std::to_string(head.size() + 8)).c_str(),
                "truncated binary data in element 'vertex' (item 0 of 200000000)"});
  // An element without properties occupies no binary bytes: any count is legal and skipped.
  std::string ok =
      "ply\nformat binary_little_endian 1.0\nelement empty 4294967296\n"
      "element vertex 2\n" +
      props;
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f}) {
    char b[4];
    std::memcpy(b, &v, 4);
    ok.append(b, 4);
  }
  write_bytes(dir / "c.ply", ok);
  const auto cloud = dlivo::io::read_ply(dir / "c.ply");
  REQUIRE(cloud.points.size() == 2);
  CHECK(cloud.points[1] == Eigen::Vector3f(4, 5, 6));
}

TEST_CASE("file index: a control byte inside a file name is an error, as the writer says") {
  // The fuzzer found "13,b.png\rb" read back as the name "b.png\rb", which FileIndexWriter
  // then refused to write.
  TempDir dir("fz_index");
  write_bytes(dir / "data.csv", "#timestamp [ns],filename\n12,a.png\r\n13,b.png\rb\n");
  expect_error([&] { dlivo::io::read_file_index(dir / "data.csv"); },
               {"data.csv", "line 3", "control character"});
  write_bytes(dir / "tab.csv", "14,c\td.png\n");
  expect_error([&] { dlivo::io::read_file_index(dir / "tab.csv"); }, {"line 1", "control"});
  // CRLF line ends and names with blanks or non-ASCII letters still read and round-trip.
  write_bytes(dir / "ok.csv", "12,a b.png\r\n13,caf\xc3\xa9.png\r\n");
  const auto rows = dlivo::io::read_file_index(dir / "ok.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].filename == "a b.png");
  dlivo::io::write_file_index(dir / "back.csv", rows);
  CHECK(dlivo::io::read_file_index(dir / "back.csv")[1].filename == "caf\xc3\xa9.png");
}

TEST_CASE("calib.yaml: text that is not UTF-8 is an error (it would not survive a rewrite)") {
  TempDir dir("fz_yaml");
  const std::string rest =
      "  T_imu_lidar: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\nimu: {rate_hz: 200}\n";
  for (const char* bad : {"os\xcc", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "a\x80"}) {
    write_text(dir / "c.yaml", std::string("lidar:\n  model: \"") + bad + "\"\n" + rest);
    expect_error([&] { dlivo::io::read_calibration(dir / "c.yaml"); },
                 {"c.yaml", "line 2", "lidar.model is not valid UTF-8"});
  }
  // Valid multi-byte names (2, 3 and 4 bytes) read and round-trip unchanged.
  const std::string name = "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x93\xb7";
  write_text(dir / "ok.yaml", "lidar:\n  model: \"" + name + "\"\n" + rest);
  const auto c = dlivo::io::read_calibration(dir / "ok.yaml");
  CHECK(c.lidar.model == name);
  dlivo::io::write_calibration(dir / "back.yaml", c);
  CHECK(dlivo::io::read_calibration(dir / "back.yaml").lidar.model == name);
}

TEST_CASE("PNG: dimensions the file cannot encode fail before the image is allocated") {
  // Before the fix: a 69-byte PNG (IHDR, one small IDAT, IEND) declaring 18000x18000 allocated 324
  // MB before failing.
  TempDir dir("fz_png");
  const std::string ihdr_data = be32(18000) + be32(18000) + std::string("\x08\x00\x00\x00\x00", 5);
  const std::string ihdr = "IHDR" + ihdr_data;
  // One IDAT of 100 deflated zero bytes: far from the 324 MB the header declares.
  std::vector<Bytef> idat(128);
  uLongf idat_size = idat.size();
  const std::vector<Bytef> zeros(100, 0);
  REQUIRE(compress(idat.data(), &idat_size, zeros.data(), zeros.size()) == Z_OK);
  const std::string idat_chunk =
      "IDAT" + std::string(reinterpret_cast<const char*>(idat.data()), idat_size);
  const auto crc_of = [](const std::string& chunk) {
    return static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(chunk.data()), static_cast<uInt>(chunk.size())));
  };
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + ihdr +
                          be32(crc_of(ihdr)) + be32(static_cast<std::uint32_t>(idat_size)) +
                          idat_chunk + be32(crc_of(idat_chunk)) + be32(0) + "IEND" +
                          be32(0xAE426082u);
  write_bytes(dir / "huge.png", png);
  expect_error([&] { dlivo::io::read_image(dir / "huge.png"); },
               {"huge.png", "18000x18000 cannot be encoded in", "corrupt header"});
  // A flat 2000x2000 image deflates about 1000 times and is well inside the bound.
  const auto black = flat(2000, 2000, 1, 0);
  dlivo::io::write_png(dir / "black.png", black);
  const auto back = dlivo::io::read_image(dir / "black.png");
  CHECK(back.width == 2000);
  CHECK(back.data == black.data);
}

TEST_CASE("PNG: a chunk longer than the file fails before libpng allocates it") {
  // Found by the fuzzer: 115 bytes whose iTXt chunk declares 1.2 GB, which libpng allocated
  // before reading it.
  TempDir dir("fz_png_chunk");
  const std::string png(
      "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x10\x00\x00\x00"
      "\x0c"
      "\x08\x00\x00\x00\x00\x4e\x8c\x62\x5d\x49\x00\x00\x46\x69\x54\x58\x74\x49\x44\x41\xff\xd8\xff"
      "\xe0"
      "\x00\xb0\xc2\x31\x8b\x00\x00\x00\x00\x00\x00\x43\x0a\x0d\x09\x20\x0b\x20\x20\x20\x0a\x20\x20"
      "\x20"
      "\x20\x00\x00\x00\x00\x00\x00\x00\x10\x00\x00\x00\x00\x0c\x20\x0b\x15\x13\x12\x12\x13\x00\x00"
      "\x01"
      "\x02\x12\xff\xda\x91\x08\x00\x00\x00\x00\x4e\x8c\x62\x5d\x00\x00\x00\x0c\x11",
      115);
  write_bytes(dir / "long_chunk.png", png);
  expect_error([&] { dlivo::io::read_image(dir / "long_chunk.png"); },
               {"long_chunk.png", "byte 33", "PNG chunk 'iTXt' declares 1224736838 bytes",
                "truncated or corrupt"});
}

TEST_CASE("JPEG: dimensions the file cannot encode fail before libjpeg allocates") {
  // Before the fix: a 553-byte progressive JPEG patched to 60000x60000 took 173 s and 10 GB
  // inside jpeg_start_decompress before our size check; a baseline one 5 s and 250 MB.
  TempDir dir("fz_jpeg");
  for (bool progressive : {false, true}) {
    auto jpg = jpeg_of(flat(16, 16, 3, 128), progressive);
    patch_jpeg_size(jpg, 60000, 60000);
    write_bytes(dir / "huge.jpg", std::string(jpg.begin(), jpg.end()));
    expect_error([&] { dlivo::io::read_image(dir / "huge.jpg"); },
                 {"huge.jpg", "60000x60000 cannot be encoded in", "corrupt header"});
  }
  // Flat images compress about 80 times, well inside the bound, in both modes.
  for (bool progressive : {false, true}) {
    const auto gray = flat(1024, 768, 1, 0);
    const auto jpg = jpeg_of(gray, progressive);
    CHECK(jpg.size() * 50 < gray.data.size());
    const auto img = dlivo::io::decode_image(jpg.data(), jpg.size(), "flat.jpg");
    CHECK(img.width == 1024);
    CHECK(img.height == 768);
  }
}
