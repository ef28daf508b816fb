// The ROS bag 2.0 container: records, connections, chunk index and chunk decompression (none,
// bz2, lz4), with every length and offset checked, so a corrupt or truncated bag is an error
// naming the byte offset instead of a read out of bounds.
//
// Why not rosbag_storage's Bag: it trusts the lengths inside chunks (a damaged chunk crashes
// it, see tests/rosbag/test_bag_errors.cpp), and it drags pluginlib and Boost into every user.
#pragma once

extern "C" {
#include <bzlib.h>
}
#include <roslz4/lz4s.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/io/detail/pcd_data.hpp>

namespace dlivo::io::detail {

/// One connection (a topic with its message type) of a bag.
struct BagConnection {
  std::uint32_t id = 0;
  std::string topic;
  std::string type;
  std::string md5;
};

/// Where one message lives: its chunk and its offset in the uncompressed chunk data.
struct BagEntry {
  TimeNs time_ns = 0;  ///< record (receive) time
  std::uint32_t chunk = 0;
  std::uint32_t offset = 0;
  std::uint32_t conn = 0;
};

/// The fields of a record header ("name=value" strings with uint32 lengths).
class RecordHeader {
 public:
  /// Parses `n` bytes at `p`; false when the field framing is broken.
  bool parse(const std::uint8_t* p, std::size_t n) {
    fields_.clear();
    std::size_t pos = 0;
    while (pos < n) {
      if (n - pos < 4) return false;
      const std::size_t len = load_le<std::uint32_t>(reinterpret_cast<const char*>(p + pos));
      pos += 4;
      if (len > n - pos) return false;
      const std::string_view field(reinterpret_cast<const char*>(p + pos), len);
      pos += len;
      const std::size_t eq = field.find('=');
      if (eq == std::string_view::npos) return false;
      fields_.emplace_back(field.substr(0, eq), field.substr(eq + 1));
    }
    return true;
  }
  const std::string_view* find(std::string_view name) const {
    for (const auto& f : fields_)
      if (f.first == name) return &f.second;
    return nullptr;
  }

 private:
  std::vector<std::pair<std::string_view, std::string_view>> fields_;
};

class BagFile {
 public:
  /// Larger records or chunks are taken as corruption (a ROS chunk is 768 KiB by default and
  /// grows only to hold one larger message) [B].
  static constexpr std::size_t kMaxRecordBytes = std::size_t{1} << 30;

  /// Opens `path` and reads its index: connections, chunk infos and the per-chunk index data.
  explicit BagFile(const std::filesystem::path& path) : path_(path), name_(path.string()) {
    std::error_code ec;
    DLIVO_ENSURE(std::filesystem::is_regular_file(path, ec), name_ + ": no such bag file");
    file_.reset(std::fopen(name_.c_str(), "rb"));
    DLIVO_ENSURE(file_ != nullptr, name_ + ": cannot open for reading");
    size_ = std::filesystem::file_size(path, ec);
    DLIVO_ENSURE(!ec, name_ + ": cannot read the file size");
    read_index();
  }

  const std::string& name() const { return name_; }
  const std::vector<BagConnection>& connections() const { return connections_; }
  /// Every message in record-time order (ties: file order).
  const std::vector<BagEntry>& entries() const { return entries_; }

  /// The serialized message of `e`: a view into the decompressed chunk, valid until the next
  /// call. Chunk buffers are kept, so reading allocates nothing once they have grown.
  std::pair<const std::uint8_t*, std::size_t> message(const BagEntry& e) {
    load_chunk(e.chunk);
    const std::vector<std::uint8_t>& data = chunk_data_;
    std::size_t header_len = 0, data_len = 0, data_at = 0;
    if (!frame(data.data(), data.size(), e.offset, header_len, data_at, data_len)) {
      fail_in_chunk(e, "message record runs past the chunk (corrupt bag)");
    }
    std::uint8_t op = 0;
    std::uint32_t conn = 0;
    if (!header_.parse(data.data() + e.offset + 4, header_len) || !field(header_, "op", op) ||
        op != 0x02 || !field(header_, "conn", conn) || conn != e.conn) {
      fail_in_chunk(e, "the index points at no message of connection " + std::to_string(e.conn) +
                           " (corrupt bag)");
    }
    return {data.data() + data_at, data_len};
  }

 private:
  struct Chunk {
    std::uint64_t pos = 0;       ///< file offset of the chunk record
    std::uint64_t data_pos = 0;  ///< file offset of its (compressed) data
    std::size_t data_len = 0;    ///< compressed bytes
    std::size_t size = 0;        ///< uncompressed bytes
    int compression = 0;         ///< 0 none, 1 bz2, 2 lz4
  };
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  [[noreturn]] void fail_in_chunk(const BagEntry& e, const std::string& problem) const {
    fail_at(chunks_[e.chunk].pos,
            "chunk record, offset " + std::to_string(e.offset) + " in its data: " + problem);
  }
  [[noreturn]] void fail_at(std::uint64_t pos, const std::string& problem) const {
    ::dlivo::detail::fail(__FILE__, __LINE__,
                          name_ + ": byte " + std::to_string(pos) + ": " + problem);
  }

  /// Record framing at `at` in a buffer of `n` bytes: header length, data start and length.
  static bool frame(const std::uint8_t* p, std::size_t n, std::size_t at, std::size_t& header_len,
                    std::size_t& data_at, std::size_t& data_len) {
    if (at > n || n - at < 4) return false;
    header_len = load_le<std::uint32_t>(reinterpret_cast<const char*>(p + at));
    if (header_len > n - at - 4 || n - at - 4 - header_len < 4) return false;
    const std::size_t len_at = at + 4 + header_len;
    data_len = load_le<std::uint32_t>(reinterpret_cast<const char*>(p + len_at));
    data_at = len_at + 4;
    return data_len <= n - data_at;
  }

  template <typename T>
  static bool field(const RecordHeader& h, std::string_view name, T& out) {
    const std::string_view* v = h.find(name);
    if (v == nullptr || v->size() != sizeof(T)) return false;
    out = load_le<T>(v->data());
    return true;
  }
  static bool time_field(const RecordHeader& h, std::string_view name, TimeNs& out) {
    const std::string_view* v = h.find(name);
    if (v == nullptr || v->size() != 8) return false;
    out = static_cast<TimeNs>(load_le<std::uint32_t>(v->data())) * 1000000000 +
          load_le<std::uint32_t>(v->data() + 4);
    return true;
  }

  void read_at(std::uint64_t pos, void* dst, std::size_t n, const char* what) {
    if (pos > size_ || n > size_ - pos) {
      fail_at(pos, std::string(what) + " runs past the end of the file (" + std::to_string(size_) +
                       " bytes): truncated bag");
    }
    if (::fseeko(file_.get(), static_cast<off_t>(pos), SEEK_SET) != 0 ||
        std::fread(dst, 1, n, file_.get()) != n) {
      fail_at(pos, std::string("cannot read ") + what);
    }
  }

  /// Reads the record at `pos` from the file: its header into `head_`, its data into `out`
  /// unless `skip_data` (then only its position). Returns the position after the record.
  std::uint64_t read_record(std::uint64_t pos, std::uint8_t expected_op, const char* what,
                            std::vector<std::uint8_t>* out, std::uint64_t* data_pos = nullptr,
                            std::size_t* data_len = nullptr) {
    std::uint8_t len4[4];
    read_at(pos, len4, 4, what);
    const std::size_t header_len = load_le<std::uint32_t>(reinterpret_cast<char*>(len4));
    if (header_len > size_ - pos - 4) {
      fail_at(pos, std::string(what) + ": header of " + std::to_string(header_len) +
                       " bytes runs past the end of the file (corrupt or truncated bag)");
    }
    head_bytes_.resize(header_len);
    read_at(pos + 4, head_bytes_.data(), header_len, what);
    if (!head_.parse(head_bytes_.data(), header_len)) {
      fail_at(pos, std::string(what) + ": corrupt record header");
    }
    std::uint8_t op = 0;
    if (!field(head_, "op", op) || op != expected_op) {
      fail_at(pos, std::string("expected ") + what + ", found another record (corrupt bag)");
    }
    read_at(pos + 4 + header_len, len4, 4, what);
    const std::size_t len = load_le<std::uint32_t>(reinterpret_cast<char*>(len4));
    const std::uint64_t dpos = pos + 8 + header_len;
    if (dpos > size_ || len > size_ - dpos) {
      fail_at(pos, std::string(what) + " of " + std::to_string(len) +
                       " bytes runs past the end of the file: truncated bag");
    }
    if (out != nullptr) {
      out->resize(len);
      read_at(dpos, out->data(), len, what);
    }
    if (data_pos != nullptr) *data_pos = dpos;
    if (data_len != nullptr) *data_len = len;
    return dpos + len;
  }

  void read_index() {
    char magic[13];
    DLIVO_ENSURE(size_ >= 13 && std::fread(magic, 1, 13, file_.get()) == 13 &&
                     std::memcmp(magic, "#ROSBAG V", 9) == 0,
                 name_ + ": not a ROS bag (no '#ROSBAG V' magic at byte 0)");
    DLIVO_ENSURE(std::memcmp(magic, "#ROSBAG V2.0\n", 13) == 0,
                 name_ + ": bag format " + std::string(magic + 9, 3) +
                     " is not supported (only 2.0; convert with `rosbag fix`)");
    read_record(13, 0x03, "bag header record", nullptr);
    std::uint64_t index_pos = 0;
    std::uint32_t conn_count = 0, chunk_count = 0;
    if (!field(head_, "index_pos", index_pos) || !field(head_, "conn_count", conn_count) ||
        !field(head_, "chunk_count", chunk_count)) {
      fail_at(13, "bag header record without index_pos, conn_count and chunk_count");
    }
    if (index_pos == 0) {
      fail_at(13, "the bag has no index (the recording did not finish): run `rosbag reindex`");
    }
    // Every record takes at least 12 bytes: counts beyond that are corruption, caught before
    // they size a vector.
    if (index_pos >= size_ || conn_count > (size_ - index_pos) / 12 ||
        chunk_count > (size_ - index_pos) / 12) {
      fail_at(13, "index_pos " + std::to_string(index_pos) + ", " + std::to_string(conn_count) +
                      " connections and " + std::to_string(chunk_count) +
                      " chunks do not fit in the file (truncated or corrupt bag)");
    }
    std::uint64_t pos = index_pos;
    std::vector<std::uint8_t> data;
    for (std::uint32_t k = 0; k < conn_count; ++k) pos = read_connection(pos, data);
    std::vector<std::uint64_t> chunk_pos(chunk_count);
    std::vector<std::uint32_t> chunk_conns(chunk_count);
    for (std::uint32_t k = 0; k < chunk_count; ++k) {
      const std::uint64_t at = pos;
      pos = read_record(pos, 0x06, "chunk info record", nullptr);
      std::uint32_t ver = 0;
      if (!field(head_, "ver", ver) || ver != 1 || !field(head_, "chunk_pos", chunk_pos[k]) ||
          !field(head_, "count", chunk_conns[k])) {
        fail_at(at, "corrupt chunk info record");
      }
    }
    for (std::uint32_t k = 0; k < chunk_count; ++k) read_chunk_index(chunk_pos[k], chunk_conns[k]);
    std::stable_sort(entries_.begin(), entries_.end(),
                     [](const BagEntry& a, const BagEntry& b) { return a.time_ns < b.time_ns; });
  }

  std::uint64_t read_connection(std::uint64_t pos, std::vector<std::uint8_t>& data) {
    const std::uint64_t next = read_record(pos, 0x07, "connection record", &data);
    BagConnection c;
    if (!field(head_, "conn", c.id)) fail_at(pos, "connection record without conn");
    RecordHeader fields;
    if (!fields.parse(data.data(), data.size())) fail_at(pos, "corrupt connection header");
    const std::string_view* topic = head_.find("topic");
    const std::string_view* type = fields.find("type");
    const std::string_view* md5 = fields.find("md5sum");
    if (topic == nullptr || type == nullptr || md5 == nullptr) {
      fail_at(pos, "connection record without topic, type or md5sum");
    }
    c.topic.assign(topic->data(), topic->size());
    c.type.assign(type->data(), type->size());
    c.md5.assign(md5->data(), md5->size());
    connections_.push_back(std::move(c));
    return next;
  }

  /// The chunk record at `pos` and the `conns` index data records right after it.
  void read_chunk_index(std::uint64_t pos, std::uint32_t conns) {
    Chunk ch;
    ch.pos = pos;
    std::uint64_t next =
        read_record(pos, 0x05, "chunk record", nullptr, &ch.data_pos, &ch.data_len);
    const std::string_view* compression = head_.find("compression");
    std::uint32_t size = 0;
    if (compression == nullptr || !field(head_, "size", size)) {
      fail_at(pos, "chunk record without compression or size");
    }
    ch.size = size;
    if (*compression == "none") {
      ch.compression = 0;
      if (ch.size != ch.data_len) fail_at(pos, "uncompressed chunk whose size is not its length");
    } else if (*compression == "bz2") {
      ch.compression = 1;
    } else if (*compression == "lz4") {
      ch.compression = 2;
    } else {
      fail_at(pos, "chunk compression '" + std::string(*compression) + "' is not supported");
    }
    const auto chunk = static_cast<std::uint32_t>(chunks_.size());
    chunks_.push_back(ch);
    std::vector<std::uint8_t> data;
    for (std::uint32_t k = 0; k < conns; ++k) {
      const std::uint64_t at = next;
      next = read_record(next, 0x04, "index data record", &data);
      std::uint32_t ver = 0, conn = 0, count = 0;
      if (!field(head_, "ver", ver) || ver != 1 || !field(head_, "conn", conn) ||
          !field(head_, "count", count) || data.size() / 12 < count) {
        fail_at(at, "corrupt index data record");
      }
      const bool known = std::any_of(connections_.begin(), connections_.end(),
                                     [&](const BagConnection& c) { return c.id == conn; });
      if (!known) fail_at(at, "index data of unknown connection " + std::to_string(conn));
      for (std::uint32_t m = 0; m < count; ++m) {
        const char* p = reinterpret_cast<const char*>(data.data()) + 12 * m;
        BagEntry e;
        e.time_ns = static_cast<TimeNs>(load_le<std::uint32_t>(p)) * 1000000000 +
                    load_le<std::uint32_t>(p + 4);
        e.offset = load_le<std::uint32_t>(p + 8);
        e.chunk = chunk;
        e.conn = conn;
        if (e.offset >= ch.size) fail_at(at, "index entry outside its chunk (corrupt bag)");
        entries_.push_back(e);
      }
    }
  }

  void load_chunk(std::uint32_t k) {
    if (loaded_ == static_cast<std::int64_t>(k)) return;
    loaded_ = -1;
    const Chunk& ch = chunks_[k];
    if (ch.size > kMaxRecordBytes) fail_at(ch.pos, "chunk size " + std::to_string(ch.size));
    if (ch.compression == 0) {
      chunk_data_.resize(ch.data_len);
      read_at(ch.data_pos, chunk_data_.data(), ch.data_len, "chunk data");
    } else {
      compressed_.resize(ch.data_len);
      read_at(ch.data_pos, compressed_.data(), ch.data_len, "chunk data");
      // The chunk header's size is only a claim: a corrupt one must not make the reader
      // allocate and clear up to a gigabyte. lz4 expands a byte into at most 255, so a larger
      // claim is refused; bz2 has no such bound and is decompressed into a buffer that grows
      // with the output it really produces.
      if (ch.compression == 2 && ch.size > 255 * static_cast<std::uint64_t>(ch.data_len) + 4096) {
        fail_at(ch.pos, "lz4 chunk claims " + std::to_string(ch.size) + " bytes from " +
                            std::to_string(ch.data_len) +
                            " compressed, more than lz4 can expand to (corrupt bag)");
      }
      char* src = reinterpret_cast<char*>(compressed_.data());
      const auto in_len = static_cast<unsigned int>(ch.data_len);
      std::uint64_t out_len = ch.size;
      bool ok = false;
      if (ch.compression == 1) {
        ok = bz2_decompress(src, in_len, ch.size, out_len);
      } else {
        chunk_data_.resize(ch.size);
        unsigned int len = static_cast<unsigned int>(ch.size);
        char* dst = reinterpret_cast<char*>(chunk_data_.data());
        ok = roslz4_buffToBuffDecompress(src, in_len, dst, &len) == ROSLZ4_OK;
        out_len = len;
      }
      if (!ok || out_len != ch.size) {
        fail_at(ch.pos, std::string(ch.compression == 1 ? "bz2" : "lz4") +
                            " chunk does not decompress to its " + std::to_string(ch.size) +
                            " bytes (corrupt bag)");
      }
    }
    loaded_ = k;
  }

  /// Decompress a bz2 stream of at most `expected` bytes into chunk_data_, growing it with
  /// the output; false on a corrupt or truncated stream, or one longer than `expected`.
  bool bz2_decompress(char* src, unsigned int in_len, std::uint64_t expected,
                      std::uint64_t& produced) {
    bz_stream strm{};
    if (BZ2_bzDecompressInit(&strm, 0, 0) != BZ_OK) return false;
    struct End {
      bz_stream* s;
      ~End() { BZ2_bzDecompressEnd(s); }
    } end{&strm};
    strm.next_in = src;
    strm.avail_in = in_len;
    std::uint64_t capacity = std::min<std::uint64_t>(
        expected, std::max<std::uint64_t>(1 << 16, 8 * static_cast<std::uint64_t>(in_len)));
    produced = 0;
    for (;;) {
      chunk_data_.resize(capacity);
      strm.next_out = reinterpret_cast<char*>(chunk_data_.data()) + produced;
      strm.avail_out = static_cast<unsigned int>(capacity - produced);
      const int ret = BZ2_bzDecompress(&strm);
      produced = capacity - strm.avail_out;
      if (ret == BZ_STREAM_END) return true;
      if (ret != BZ_OK) return false;
      if (strm.avail_out > 0) return false;    // input used up before the stream's end
      if (capacity == expected) return false;  // more output than the chunk claims
      capacity = std::min<std::uint64_t>(expected, 2 * capacity);
    }
  }

  std::filesystem::path path_;
  std::string name_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::uint64_t size_ = 0;
  std::vector<BagConnection> connections_;
  std::vector<Chunk> chunks_;
  std::vector<BagEntry> entries_;
  std::vector<std::uint8_t> head_bytes_;
  RecordHeader head_;
  RecordHeader header_;
  std::vector<std::uint8_t> compressed_;
  std::vector<std::uint8_t> chunk_data_;
  std::int64_t loaded_ = -1;
};

}  // namespace dlivo::io::detail
