#include "vdb_check.h"

#include "pbls/base/error.h"

#include <cstdint>
#include <cstring>
#include <fstream>

namespace pbls::vdb_detail {

namespace {

// OpenVDB's values (openvdb/version.h): the magic number and the format
// versions at which fields were added.
constexpr int64_t kMagic = 0x56444220;
constexpr uint32_t kOldestVersion = 211;        // library version numbers stored from here on
constexpr uint32_t kNewestVersion = 224;        // OpenVDB 10's
constexpr uint32_t kVersionNoGridMap = 212;     // has-offsets flag
constexpr uint32_t kVersionInstancing = 216;    // instance parent name in descriptors
constexpr uint32_t kVersionStringUuid = 218;    // uuid as 36 characters
constexpr uint32_t kVersionSelective = 220;     // compressed flag in the header, 220 and 221 only
constexpr uint32_t kVersionMaskCompress = 222;  // per-grid compression flags

class Walker {
 public:
  Walker(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw Error(path + ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = uint64_t(in_.tellg());
    in_.seekg(0);
  }
  [[noreturn]] void fail(uint64_t at, const std::string& what) const {
    throw Error(path_ + ": cannot read as an OpenVDB file: byte " + std::to_string(at) + ": " + what);
  }
  uint64_t pos() const { return pos_; }
  uint64_t size() const { return size_; }
  void need(uint64_t bytes, const std::string& what) const {
    if (bytes > size_ - pos_)
      fail(pos_, what + " needs " + std::to_string(bytes) + " bytes, but only " + std::to_string(size_ - pos_) +
                     " are left in the file of " + std::to_string(size_));
  }
  template <class T>
  T read(const std::string& what) {
    need(sizeof(T), what);
    T value;
    in_.read(reinterpret_cast<char*>(&value), sizeof value);
    if (!in_) fail(pos_, "a read error");
    pos_ += sizeof value;
    return value;  // little-endian, as OpenVDB writes on the machines it runs on
  }
  void skip(uint64_t bytes, const std::string& what) {
    need(bytes, what);
    pos_ += bytes;
    in_.seekg(std::streamoff(pos_));
  }
  void seek(uint64_t to) {
    pos_ = to;
    in_.seekg(std::streamoff(pos_));
  }
  /// A uint32 length and that many bytes, skipped.
  void string(const std::string& what) {
    const uint64_t at = pos_;
    const uint32_t length = read<uint32_t>(what + "'s length");
    if (length > size_ - pos_)
      fail(at, what + " declares " + std::to_string(length) + " bytes, but only " + std::to_string(size_ - pos_) +
                   " are left in the file");
    skip(length, what);
  }
  void metadata(const std::string& owner) {
    const uint64_t at = pos_;
    const int32_t count = read<int32_t>(owner + "'s metadata count");
    // Each entry takes at least two empty strings and a size: 12 bytes.
    if (count < 0 || uint64_t(count) * 12 > size_ - pos_)
      fail(at, owner + " declares " + std::to_string(count) + " metadata entries, which " +
                   (count < 0 ? "is negative" : "do not fit in the " + std::to_string(size_ - pos_) + " bytes left"));
    for (int32_t i = 0; i < count; ++i) {
      const std::string entry = owner + "'s metadata entry " + std::to_string(i);
      string(entry + " name");
      string(entry + " type name");
      const uint64_t size_at = pos_;
      const int32_t bytes = read<int32_t>(entry + " size");
      if (bytes < 0) fail(size_at, entry + " declares a negative size " + std::to_string(bytes));
      skip(uint64_t(bytes), entry + " (" + std::to_string(bytes) + " bytes)");
    }
  }

 private:
  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0, pos_ = 0;
};

}  // namespace

void check_vdb_layout(const std::string& path) {
  Walker w(path);
  if (w.read<int64_t>("the magic number") != kMagic) w.fail(0, "not a .vdb file (no OpenVDB magic number)");
  const uint32_t version = w.read<uint32_t>("the file format version");
  if (version < kOldestVersion || version > kNewestVersion)
    w.fail(8, "file format version " + std::to_string(version) + "; this build reads " +
                  std::to_string(kOldestVersion) + " to " + std::to_string(kNewestVersion));
  w.skip(8, "the library version");
  bool offsets = true;
  if (version >= kVersionNoGridMap) offsets = w.read<char>("the grid-offsets flag") != 0;
  if (version >= kVersionSelective && version < kVersionMaskCompress) w.skip(1, "the compression flag");
  w.skip(version >= kVersionStringUuid ? 36 : 16, "the file's uuid");
  w.metadata("the file");
  const uint64_t count_at = w.pos();
  const int32_t grids = w.read<int32_t>("the grid count");
  // A descriptor takes at least three empty strings and three offsets.
  if (grids < 0 || uint64_t(grids) * 36 > w.size() - w.pos())
    w.fail(count_at, "the file declares " + std::to_string(grids) + " grids, which " +
                         (grids < 0 ? "is negative" : "do not fit in the bytes left"));
  // A stream (io::Stream's output) has no offsets, so nothing past the first
  // grid's header can be checked before OpenVDB reads the trees; fuzz_vdb
  // found damaged streams of a few hundred bytes on which OpenVDB took over
  // a minute or allocated 4 to 21 GB (regressions/vdb/stream-*). Files
  // written through io::File, as vdb_tool, Houdini and Blender write them,
  // always have offsets.
  if (!offsets)
    w.fail(20, "a .vdb stream without grid offsets (io::Stream's format) is not supported; save it with OpenVDB's "
               "io::File (vdb_tool, Houdini and Blender write that format)");
  for (int32_t g = 0; g < grids; ++g) {
    const std::string grid = "grid " + std::to_string(g);
    w.string(grid + "'s name");
    w.string(grid + "'s type name");
    if (version >= kVersionInstancing) w.string(grid + "'s instance parent name");
    const uint64_t offsets_at = w.pos();
    const int64_t grid_pos = w.read<int64_t>(grid + "'s grid offset");
    const int64_t block_pos = w.read<int64_t>(grid + "'s block offset");
    const int64_t end_pos = w.read<int64_t>(grid + "'s end offset");
    const uint64_t after = w.pos();
    // An instance has no blocks of its own: its block offset stays 0.
    if (grid_pos < int64_t(after) || end_pos < grid_pos || uint64_t(end_pos) > w.size() ||
        (block_pos != 0 && (block_pos < grid_pos || block_pos > end_pos)))
      w.fail(offsets_at, grid + "'s offsets (grid " + std::to_string(grid_pos) + ", blocks " +
                             std::to_string(block_pos) + ", end " + std::to_string(end_pos) +
                             ") are not in order inside the file of " + std::to_string(w.size()) + " bytes");
    w.seek(uint64_t(grid_pos));
    if (version >= kVersionMaskCompress) w.skip(4, grid + "'s compression flags");
    w.metadata(grid);
    if (w.pos() > uint64_t(end_pos)) w.fail(uint64_t(grid_pos), grid + "'s metadata runs past its end offset");
    w.seek(uint64_t(end_pos));
  }
}

std::string short_message(const std::string& text, size_t limit) {
  if (text.size() <= limit) return text;
  return text.substr(0, limit) + "... (" + std::to_string(text.size()) + " characters)";
}

}  // namespace pbls::vdb_detail
