// Bad input to the bag reader: missing, corrupt and truncated bags, unknown and ambiguous
// topics, and malformed message bytes all give a dlivo::Error naming the bag, topic and
// problem (never a crash, another exception type or a silent misread).
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <dlivo/io/rosbag.hpp>

#include "rosbag/bag_test_support.hpp"

namespace {

using dlivo::io::BagReader;
using dlivo::io::BagReaderOptions;
using namespace dlivo_bag_test;

/// ROS1 serialization of test messages (little-endian, uint32 lengths).
struct RosWriter {
  std::vector<std::uint8_t> bytes;
  template <typename T>
  void put(T v) {
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes.insert(bytes.end(), b, b + sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  void header(std::uint32_t sec, std::uint32_t nsec) {
    put<std::uint32_t>(7);
    put(sec);
    put(nsec);
    str("lidar");
  }
};

struct CloudSpec {
  std::uint32_t height = 1, width = 3, point_step = 16, row_step = 48;
  std::uint32_t x_offset = 0;
  std::uint8_t x_datatype = 7;
  std::uint8_t big_endian = 0;
  std::uint32_t data_bytes = 48;
};

/// A PointCloud2 with fields x y z t (float32 x y z, uint32 t ns) and `spec`'s layout.
std::vector<std::uint8_t> cloud_bytes(const CloudSpec& spec) {
  RosWriter w;
  w.header(100, 5);
  w.put(spec.height);
  w.put(spec.width);
  w.put<std::uint32_t>(4);
  const char* names[4] = {"x", "y", "z", "t"};
  const std::uint32_t offsets[4] = {spec.x_offset, 4, 8, 12};
  const std::uint8_t types[4] = {spec.x_datatype, 7, 7, 6};
  for (int k = 0; k < 4; ++k) {
    w.str(names[k]);
    w.put(offsets[k]);
    w.put(types[k]);
    w.put<std::uint32_t>(1);
  }
  w.put(spec.big_endian);
  w.put(spec.point_step);
  w.put(spec.row_step);
  w.put(spec.data_bytes);
  for (std::uint32_t k = 0; k < spec.data_bytes; ++k) w.put<std::uint8_t>(0);
  w.put<std::uint8_t>(1);
  return w.bytes;
}

void decode_cloud(const std::vector<std::uint8_t>& b, std::size_t size) {
  const std::string where = "test.bag:/points#0";
  dlivo::io::detail::RosCursor c(b.data(), size, where);
  dlivo::io::detail::RosPointCloud2 m;
  dlivo::io::detail::decode_point_cloud2(c, m);
}

BagReaderOptions seq_options(const fs::path& seq) {
  BagReaderOptions o;
  o.config = seq / "calib.yaml";
  return o;
}

/// Opens `bag` and reads everything; returns "" or the dlivo::Error message. Any other
/// exception fails the test.
std::string read_everything(const fs::path& bag, const BagReaderOptions& o) {
  try {
    BagReader r(bag, o);
    dlivo::LidarScan scan;
    for (std::size_t i = 0; i < r.num_scans(); ++i) r.load_scan(i, scan);
    for (std::size_t i = 0; i < r.num_images(); ++i) r.load_image(i);
    return "";
  } catch (const dlivo::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("not a dlivo::Error: " << e.what());
  }
  return "";
}

}  // namespace

TEST_CASE("PointCloud2 bytes: every truncation and every bad layout is a located error") {
  const std::vector<std::uint8_t> good = cloud_bytes(CloudSpec{});
  decode_cloud(good, good.size());
  for (std::size_t n = 0; n < good.size(); ++n) {
    INFO("prefix of " << n << " bytes");
    check_error([&] { decode_cloud(good, n); }, {"test.bag:/points#0: byte"});
  }
  CloudSpec s;
  s.x_offset = 14;  // 14 + 4 > point_step 16
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); },
              {"field 'x'", "does not fit in point_step 16"});
  s = CloudSpec{};
  s.x_datatype = 9;
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); },
              {"field 'x' has unknown datatype 9"});
  s = CloudSpec{};
  s.big_endian = 1;
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); }, {"big-endian"});
  s = CloudSpec{};
  s.width = 4;  // 4 points of 16 bytes in 48 bytes of data
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); },
              {"data holds 48 bytes"});
  s = CloudSpec{};
  s.height = 2;
  s.width = 2;
  s.row_step = 24;  // two rows of 24 bytes need 40 bytes: fits; but row_step < 2 * 16
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); },
              {"row_step 24 is smaller than width * point_step 32"});
  s = CloudSpec{};
  s.height = 0xFFFFFFFFu;  // overflow bait: rows that cannot exist
  s.width = 0xFFFFFFFFu;
  check_error([&] { decode_cloud(cloud_bytes(s), cloud_bytes(s).size()); }, {"data holds"});
}

TEST_CASE("Livox, IMU and image bytes: truncations, huge counts and unknown encodings") {
  const std::string where = "test.bag:/livox#0";
  RosWriter w;
  w.header(1, 2);
  w.put<std::uint64_t>(1000000002);
  w.put<std::uint32_t>(2);
  w.put<std::uint8_t>(0);
  for (int k = 0; k < 3; ++k) w.put<std::uint8_t>(0);
  w.put<std::uint32_t>(2);
  for (int p = 0; p < 2; ++p) {
    w.put<std::uint32_t>(500u * static_cast<std::uint32_t>(p));
    w.put<float>(1.0f + static_cast<float>(p));
    w.put<float>(2.0f);
    w.put<float>(3.0f);
    for (int k = 0; k < 3; ++k) w.put<std::uint8_t>(static_cast<std::uint8_t>(40 + k));
  }
  {
    dlivo::io::detail::RosCursor c(w.bytes.data(), w.bytes.size(), where);
    const auto m = dlivo::io::detail::decode_livox(c);
    REQUIRE(m.num_points == 2u);
    CHECK(m.timebase == 1000000002u);
    CHECK(m.offset_time(1) == 500u);
    CHECK(m.x(1) == 2.0f);
    CHECK(m.reflectivity(0) == 40);
    CHECK(c.pos() == w.bytes.size());
  }
  for (std::size_t n = 0; n < w.bytes.size(); ++n) {
    INFO("prefix of " << n << " bytes");
    check_error(
        [&] {
          dlivo::io::detail::RosCursor c(w.bytes.data(), n, where);
          dlivo::io::detail::decode_livox(c);
        },
        {where, "byte"});
  }
  // A point count of 2^32 - 1 must not allocate or read: the bytes left bound it.
  std::vector<std::uint8_t> huge = w.bytes;
  const std::size_t count_at = 4 + 8 + 4 + 5 + 8 + 4 + 1 + 3;
  for (int k = 0; k < 4; ++k) huge[count_at + static_cast<std::size_t>(k)] = 0xFF;
  check_error(
      [&] {
        dlivo::io::detail::RosCursor c(huge.data(), huge.size(), where);
        dlivo::io::detail::decode_livox(c);
      },
      {"4294967295 elements do not fit"});

  RosWriter img;
  img.header(3, 4);
  img.put<std::uint32_t>(2);  // height
  img.put<std::uint32_t>(2);  // width
  img.str("16UC1");
  img.put<std::uint8_t>(0);
  img.put<std::uint32_t>(4);
  img.put<std::uint32_t>(8);
  for (int k = 0; k < 8; ++k) img.put<std::uint8_t>(0);
  dlivo::io::detail::RosCursor c(img.bytes.data(), img.bytes.size(), "test.bag:/cam#0");
  const auto m = dlivo::io::detail::decode_image_msg(c);
  check_error([&] { dlivo::io::detail::raw_image(m, "test.bag:/cam#0"); },
              {"test.bag:/cam#0", "encoding '16UC1' not supported"});
  auto rgb = m;
  rgb.encoding = "rgb8";  // 2 x 3 bytes per row do not fit a step of 4
  check_error([&] { dlivo::io::detail::raw_image(rgb, "test.bag:/cam#0"); },
              {"image 2x2 rgb8 with step 4 does not fit"});
}

TEST_CASE("missing, foreign and truncated bag files give errors naming the bag") {
  TempDir dir("bad_files");
  BagReaderOptions o;
  dlivo::Calibration calib;
  o.calibration = calib;
  check_error([&] { BagReader(dir / "nope.bag", o); }, {"nope.bag", "no such bag file"});
  check_error([&] { BagReader::list_topics(dir / "nope.bag"); }, {"no such bag file"});
  write_bytes(dir / "text.bag", "this is not a bag\n");
  check_error([&] { BagReader(dir / "text.bag", o); },
              {"text.bag", "not a ROS bag (no '#ROSBAG V' magic at byte 0)"});
  write_bytes(dir / "empty.bag", "");
  check_error([&] { BagReader(dir / "empty.bag", o); }, {"empty.bag", "not a ROS bag"});
  write_bytes(dir / "old.bag", "#ROSBAG V1.2\n and the rest");
  check_error([&] { BagReader(dir / "old.bag", o); }, {"old.bag", "format 1.2 is not supported"});
  check_error([&] { BagReader(dir / "text.bag", BagReaderOptions{}); },
              {"text.bag", "no calibration"});

  if (!python_rosbag_available()) return;
  const fs::path& seq = small_sequence();
  const fs::path bag = dir / "good.bag";
  write_bag(seq, bag, "--lidar velodyne --image rgb8");
  CHECK(read_everything(bag, seq_options(seq)).empty());
  const std::string bytes = read_bytes(bag);
  // Cut anywhere: the index at the end is gone (or partial), and the reader must say so.
  for (double share : {0.0001, 0.01, 0.3, 0.5, 0.9, 0.99, 0.9999}) {
    const auto n = static_cast<std::size_t>(share * static_cast<double>(bytes.size()));
    const fs::path cut = dir / "cut.bag";
    write_bytes(cut, bytes.substr(0, n));
    INFO("truncated to " << n << " of " << bytes.size() << " bytes");
    const std::string err = read_everything(cut, seq_options(seq));
    CHECK_FALSE(err.empty());
    CHECK(err.find("cut.bag") != std::string::npos);
  }
}

TEST_CASE("corrupted bytes inside a bag never crash the reader") {
  if (!python_rosbag_available()) return;
  TempDir dir("corrupt");
  const fs::path& seq = small_sequence();
  for (const char* compression : {"none", "bz2", "lz4"}) {
    SUBCASE(compression) {
      const fs::path bag = dir / "good.bag";
      write_bag(
          seq, bag,
          std::string("--lidar ouster --image bgr8 --max-scans 2 --compression ") + compression);
      const std::string bytes = read_bytes(bag);
      std::mt19937_64 rng(20240611);
      // Bursts of random bytes: anywhere, in the first 8 KiB (bag header, first chunk and
      // message headers) and in the last 2 KiB (index data, connections, chunk infos), where
      // structure, not payload, is hit.
      struct Region {
        const char* name;
        std::size_t from, to;
      };
      const Region regions[] = {{"anywhere", 0, bytes.size() - 64},
                                {"head", 0, 8192},
                                {"tail", bytes.size() - 2048, bytes.size() - 64}};
      for (const Region& r : regions) {
        std::size_t errors = 0;
        const int trials = 25;
        for (int trial = 0; trial < trials; ++trial) {
          std::string bad = bytes;
          const std::size_t at = std::uniform_int_distribution<std::size_t>(r.from, r.to)(rng);
          const std::size_t len = std::uniform_int_distribution<std::size_t>(1, 64)(rng);
          for (std::size_t k = 0; k < len; ++k) bad[at + k] = static_cast<char>(rng() & 0xFF);
          const fs::path p = dir / "bad.bag";
          write_bytes(p, bad);
          INFO(std::string(r.name)
               << " trial " << trial << ": " << len << " random bytes at " << at);
          const std::string err = read_everything(p, seq_options(seq));
          if (!err.empty()) {
            ++errors;
            CHECK(err.find("bad.bag") != std::string::npos);
          }
        }
        MESSAGE(std::string(compression)
                << " chunks, damage " << std::string(r.name) << ": " << errors << " of " << trials
                << " bags rejected with an error; the others read (the damage hit bytes no "
                << "format check sees: point or pixel values, padding, definition text)");
        if (std::string(r.name) == "tail") CHECK(errors > 0u);
      }
    }
  }
}

TEST_CASE("a chunk header claiming a gigabyte is refused or decompressed as far as it goes") {
  if (!python_rosbag_available()) return;
  TempDir dir("claim");
  const fs::path& seq = small_sequence();
  for (const char* compression : {"bz2", "lz4"}) {
    SUBCASE(compression) {
      const fs::path bag = dir / "good.bag";
      write_bag(
          seq, bag,
          std::string("--lidar ouster --image none --max-scans 2 --compression ") + compression);
      std::string bytes = read_bytes(bag);
      // The first chunk record's header: a compression=... field, then size=<uint32>.
      const std::size_t comp = bytes.find(std::string("compression=") + compression);
      REQUIRE(comp != std::string::npos);
      const std::string field("size=");
      const std::size_t at = bytes.find(field, comp);
      REQUIRE(at != std::string::npos);
      const std::uint32_t claim = (1u << 30) - 1;  // just under the reader's record limit
      std::memcpy(&bytes[at + field.size()], &claim, 4);
      const fs::path p = dir / "claim.bag";
      write_bytes(p, bytes);
      const std::string err = read_everything(p, seq_options(seq));
      CHECK(err.find("claim.bag") != std::string::npos);
      if (std::string(compression) == "lz4") {
        CHECK(err.find("more than lz4 can expand to") != std::string::npos);
      } else {
        CHECK(err.find("does not decompress to its 1073741823 bytes") != std::string::npos);
      }
    }
  }
}

TEST_CASE("bad topic choices: missing, wrong type, ambiguous") {
  if (!python_rosbag_available()) return;
  TempDir dir("topics");
  const fs::path& seq = small_sequence();
  const fs::path bag = dir / "two.bag";
  write_bag(seq, bag, "--lidar livox --image none --second-lidar --extra-topic --max-scans 1");
  BagReaderOptions o = seq_options(seq);
  check_error([&] { BagReader(bag, o); },
              {"two.bag", "several lidar topics (/livox/lidar, /livox/lidar_copy)",
               "topics: {lidar: ...}"});
  o.topics.lidar = "/livox/lidar_copy";
  BagReader ok(bag, o);
  CHECK(ok.num_scans() == 1u);
  CHECK(ok.imu_topic() == "/livox/imu");

  o.topics.lidar = "/velodyne_points";
  check_error([&] { BagReader(bag, o); },
              {"two.bag", "topic /velodyne_points (lidar) is not in the bag",
               "/livox/imu (sensor_msgs/Imu)", "/notes (std_msgs/String)"});
  o.topics.lidar = "/notes";
  check_error([&] { BagReader(bag, o); },
              {"topic /notes has message type std_msgs/String", "cannot read as lidar"});
  o.topics.lidar = "/livox/imu";
  check_error([&] { BagReader(bag, o); }, {"sensor_msgs/Imu", "cannot read as lidar"});
  o.topics.lidar = "none";
  check_error([&] { BagReader(bag, o); }, {"topics.lidar cannot be 'none'"});
  o.topics.lidar = "/livox/lidar";
  o.topics.camera = "/livox/lidar";
  check_error([&] { BagReader(bag, o); }, {"cannot read as camera"});

  // A type dlivo knows, but with another definition: refused, not misread.
  const fs::path foreign = dir / "foreign.bag";
  write_bag(seq, foreign, "--lidar velodyne --image none --max-scans 1 --foreign-imu-definition");
  const auto topics = BagReader::list_topics(foreign);
  REQUIRE(topics.size() == 2u);
  CHECK(topics[0].name == "/imu");
  CHECK(topics[0].role == dlivo::io::BagTopicRole::kImu);
  CHECK_FALSE(topics[0].layout_ok);
  check_error([&] { BagReader(foreign, seq_options(seq)); },
              {"foreign.bag", "topic /imu", "sensor_msgs/Imu has definition md5",
               "not the 6a62c6daae103f4ff57a132d6f95cec2 dlivo decodes"});
}
