#include "pbls/io/ply.h"

#include "pbls/base/atomic_file.h"
#include "pbls/base/error.h"
#include "pbls/base/format.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace pbls {

namespace {

enum class Fmt { Ascii, BinaryLE, BinaryBE };

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_type(const std::string& s, Type& t) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::I8},    {"int8", Type::I8},     {"uchar", Type::U8},   {"uint8", Type::U8},
      {"short", Type::I16},  {"int16", Type::I16},   {"ushort", Type::U16}, {"uint16", Type::U16},
      {"int", Type::I32},    {"int32", Type::I32},   {"uint", Type::U32},   {"uint32", Type::U32},
      {"float", Type::F32},  {"float32", Type::F32}, {"double", Type::F64}, {"float64", Type::F64}};
  for (const auto& [n, ty] : names)
    if (s == n) {
      t = ty;
      return true;
    }
  return false;
}

size_t type_size(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::F32;
  bool is_list = false;
  Type count_type = Type::U8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
};

class Reader {
 public:
  Reader(std::istream& in, Fmt fmt, const std::string& path) : in_(in), fmt_(fmt), path_(path) {}

  double read(Type t) {
    if (fmt_ == Fmt::Ascii) {
      std::string tok;
      if (!(in_ >> tok)) throw Error(path_ + ": file ends inside the vertex data");
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (*end != '\0') throw Error(path_ + ": '" + tok + "' is not a number");
      return v;
    }
    unsigned char b[8];
    const size_t n = type_size(t);
    if (!in_.read(reinterpret_cast<char*>(b), std::streamsize(n)))
      throw Error(path_ + ": file ends inside the vertex data (truncated)");
    const bool swap = (fmt_ == Fmt::BinaryBE) == (std::endian::native == std::endian::little);
    if (swap)
      for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
      case Type::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
      case Type::U8: return b[0];
      case Type::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }

  /// A list's length as read (an ascii file's token may be anything a
  /// double holds): a whole number from 0 to 10^9, else a located error.
  size_t list_length(double n, const std::string& element) const {
    if (!(n >= 0 && n <= 1e9) || n != std::floor(n))
      throw Error(path_ + ": bad list length " + format_number(n) + " in element '" + element + "'");
    return size_t(n);
  }

  void skip_element(const Element& e) {
    // An element without properties takes no bytes, whatever its count:
    // counting through it (up to 2^63 in a valid header) was a hang found
    // by fuzz_ply (regressions/ply/element-count-overflow, empty-element-count-2e63-exact).
    if (e.props.empty()) return;
    for (size_t i = 0; i < e.count; ++i)
      for (const auto& p : e.props) {
        if (p.is_list) {
          const size_t n = list_length(read(p.count_type), e.name);
          for (size_t k = 0; k < n; ++k) read(p.type);
        } else {
          read(p.type);
        }
      }
  }

 private:
  std::istream& in_;
  Fmt fmt_;
  std::string path_;
};

}  // namespace

template <int D>
void write_ply(const std::string& path, const PointCloud<D>& cloud, const PlyInfo& info) {
  static_assert(D == 2 || D == 3);
  // Checked before the file is opened: nothing is written for a bad one.
  static const char* const kOwn[] = {"x", "y", "z", "value", "radius", "vx", "vy", "vz"};
  for (const auto& [k, vals] : info.extra) {
    if (k.empty() || k.find_first_of(" \n") != std::string::npos)
      throw Error(path + ": PLY property name must be one word: '" + k + "'");
    for (const char* own : kOwn)
      if (k == own) throw Error(path + ": extra PLY property '" + k + "' is one of the cloud's own");
    if (vals.size() != cloud.size())
      throw Error(path + ": extra PLY property '" + k + "' has " + std::to_string(vals.size()) +
                  " values for " + std::to_string(cloud.size()) + " points");
  }
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path + ": cannot open for writing");
    out << "ply\nformat binary_little_endian 1.0\ncomment written by pbls\n";
    out << "comment dimension " << D << "\n";
    for (const auto& [k, v] : info.comments) {
      if (k.find_first_of(" \n") != std::string::npos || v.find('\n') != std::string::npos)
        throw Error(path + ": PLY comment key must be one word and value one line: '" + k + "'");
      out << "comment " << k << " " << v << "\n";
    }
    out << "element vertex " << cloud.size() << "\n";
    out << "property float x\nproperty float y\nproperty float z\nproperty float value\n";
    if (cloud.has_radius()) out << "property float radius\n";
    if (cloud.has_velocity()) out << "property float vx\nproperty float vy\nproperty float vz\n";
    for (const auto& kv : info.extra) out << "property float " << kv.first << "\n";
    out << "end_header\n";
    const size_t nf = 4 + (cloud.has_radius() ? 1 : 0) + (cloud.has_velocity() ? 3 : 0) + info.extra.size();
    std::vector<float> buf;
    buf.reserve(nf * 65536);
    static_assert(std::endian::native == std::endian::little, "writer assumes a little-endian host");
    for (size_t i = 0; i < cloud.size(); ++i) {
      for (int k = 0; k < 3; ++k) buf.push_back(k < D ? cloud.pos[k][i] : 0.0f);
      buf.push_back(cloud.value[i]);
      if (cloud.has_radius()) buf.push_back(cloud.radius[i]);
      if (cloud.has_velocity())
        for (int k = 0; k < 3; ++k) buf.push_back(k < D ? cloud.velocity[k][i] : 0.0f);
      for (const auto& kv : info.extra) buf.push_back(kv.second[i]);
      if (buf.size() >= nf * 65536 || i + 1 == cloud.size()) {
        out.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size() * sizeof(float)));
        buf.clear();
      }
    }
    out.close();
    if (!out) throw Error(path + ": write failed (disk full?)");
  });
}

template <int D>
PointCloud<D> read_ply(const std::string& path, PlyInfo* info, bool require_value) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  return read_ply<D>(in, path, info, require_value);
}

template <int D>
PointCloud<D> read_ply(std::istream& in, const std::string& path, PlyInfo* info, bool require_value) {
  static_assert(D == 2 || D == 3);
  std::string line;
  int lineno = 0;
  auto fail = [&](const std::string& msg) -> Error {
    return Error(path + ":" + std::to_string(lineno) + ": " + msg);
  };
  auto next_line = [&]() {
    if (!std::getline(in, line)) throw fail("file ends inside the PLY header (no end_header)");
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
  };
  next_line();
  if (line != "ply") throw fail("not a PLY file (first line is not 'ply')");
  Fmt fmt = Fmt::Ascii;
  bool have_format = false;
  std::vector<Element> elems;
  PlyInfo local;
  for (;;) {
    next_line();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw.empty()) continue;
    if (kw == "end_header") break;
    if (kw == "format") {
      std::string f, ver;
      ls >> f >> ver;
      if (f == "ascii") fmt = Fmt::Ascii;
      else if (f == "binary_little_endian") fmt = Fmt::BinaryLE;
      else if (f == "binary_big_endian") fmt = Fmt::BinaryBE;
      else throw fail("unknown PLY format '" + f + "'");
      have_format = true;
    } else if (kw == "comment" || kw == "obj_info") {
      std::string key, rest;
      ls >> key;
      std::getline(ls, rest);
      if (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
      if (!key.empty()) local.comments[key] = rest;
    } else if (kw == "element") {
      Element e;
      long long n = -1;
      ls >> e.name >> n;
      // !ls: no count, or one past 2^63 - 1 (operator>> then stores the
      // maximum and fails), which must not pass as a count of 2^63 - 1.
      if (e.name.empty() || !ls || n < 0) throw fail("malformed element line '" + line + "'");
      e.count = size_t(n);
      elems.push_back(e);
    } else if (kw == "property") {
      if (elems.empty()) throw fail("property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        if (!parse_type(ct, p.count_type) || !parse_type(it, p.type)) throw fail("unknown list property types in '" + line + "'");
        // The format's list lengths are integers; a float length was a
        // float-to-integer conversion out of range (UBSan, found by fuzz_ply:
        // regressions/ply/list-count-float-4e30).
        if (p.count_type == Type::F32 || p.count_type == Type::F64)
          throw fail("a list's length type must be an integer type, not '" + ct + "', in '" + line + "'");
      } else {
        ls >> p.name;
        if (!parse_type(t, p.type)) throw fail("unknown property type '" + t + "'");
      }
      if (p.name.empty()) throw fail("property without a name");
      elems.back().props.push_back(p);
    } else {
      throw fail("unknown header keyword '" + kw + "'");
    }
  }
  if (!have_format) throw fail("no format line in the header");

  size_t vi = elems.size();
  for (size_t i = 0; i < elems.size(); ++i)
    if (elems[i].name == "vertex") vi = i;
  if (vi == elems.size()) throw Error(path + ": no 'vertex' element");
  const Element& ve = elems[vi];
  auto find = [&](std::initializer_list<const char*> names) -> int {
    for (const char* n : names)
      for (size_t k = 0; k < ve.props.size(); ++k)
        if (ve.props[k].name == n && !ve.props[k].is_list) return int(k);
    return -1;
  };
  const int ix = find({"x"}), iy = find({"y"}), iz = find({"z"});
  const int iv = find({"value", "phi", "sdf", "distance", "scalar_value"});
  const int ir = find({"radius"});
  const int ivx = find({"vx"}), ivy = find({"vy"}), ivz = find({"vz"});
  if (ix < 0 || iy < 0 || (D == 3 && iz < 0))
    throw Error(path + ": vertex element lacks x, y" + std::string(D == 3 ? ", z" : "") + " properties");
  if (iv < 0 && require_value)
    throw Error(path + ": vertex element has no signed distance property (value, phi, sdf, distance or scalar_value)");

  Reader rd(in, fmt, path);
  for (size_t i = 0; i < vi; ++i) rd.skip_element(elems[i]);
  uint64_t reserve = ve.count;
  // The header's count must not size an allocation beyond what is left of
  // the file: each vertex takes at least the sum of its property sizes
  // (binary; a list at least its count) or two characters a property
  // (ascii: a digit and a separator). Found by fuzz_ply: a count of 2^61
  // made reserve() throw std::length_error out of the reader (uncaught).
  {
    const auto here = in.tellg();
    in.seekg(0, std::ios::end);
    const auto end = in.tellg();
    in.seekg(here);
    const uint64_t left = here >= 0 && end >= here ? uint64_t(end - here) : 0;
    uint64_t least = 0;
    for (const Property& pr : ve.props)
      least += fmt == Fmt::Ascii ? 2 : type_size(pr.is_list ? pr.count_type : pr.type);
    // Reserve only what the file can hold; a short file is then reported by
    // the reading loop at the vertex where it ends.
    if (least > 0) reserve = std::min<uint64_t>(ve.count, left / least);
  }
  PointCloud<D> cloud;
  cloud.reserve(size_t(reserve));
  // Optional arrays are filled beside the cloud and moved in at the end: on
  // an empty cloud enable_radius() and enable_velocity() make empty arrays,
  // which mean "absent", and push_back() would then drop the values.
  const bool vel = ivx >= 0 && ivy >= 0 && (D == 2 || ivz >= 0);
  std::vector<float> radius;
  std::array<std::vector<float>, D> velocity;
  // The scalar properties the cloud does not take, for PlyInfo::extra.
  std::vector<std::pair<size_t, std::vector<float>>> extra;
  if (info)
    for (size_t k = 0; k < ve.props.size(); ++k) {
      const int ik = int(k);
      if (ve.props[k].is_list || ik == ix || ik == iy || ik == iz || ik == iv || ik == ir ||
          (vel && (ik == ivx || ik == ivy || ik == ivz)))
        continue;
      extra.emplace_back(k, std::vector<float>());
      extra.back().second.reserve(size_t(reserve));
    }
  std::vector<double> row(ve.props.size());
  for (size_t n = 0; n < ve.count; ++n) {
    for (size_t k = 0; k < ve.props.size(); ++k) {
      const Property& p = ve.props[k];
      if (p.is_list) {
        const size_t cnt = rd.list_length(rd.read(p.count_type), ve.name);
        for (size_t m = 0; m < cnt; ++m) rd.read(p.type);
        row[k] = 0.0;
      } else {
        try {
          row[k] = rd.read(p.type);
        } catch (const Error& e) {
          throw Error(std::string(e.what()) + " at vertex " + std::to_string(n) + " of " + std::to_string(ve.count));
        }
      }
    }
    Vec<D> pos;
    pos[0] = float(row[size_t(ix)]);
    pos[1] = float(row[size_t(iy)]);
    if constexpr (D == 3) pos[2] = float(row[size_t(iz)]);
    if (vel) {
      velocity[0].push_back(float(row[size_t(ivx)]));
      velocity[1].push_back(float(row[size_t(ivy)]));
      if constexpr (D == 3) velocity[2].push_back(float(row[size_t(ivz)]));
    }
    if (ir >= 0) radius.push_back(float(row[size_t(ir)]));
    for (auto& [k, vals] : extra) vals.push_back(float(row[k]));
    cloud.push_back(pos, iv >= 0 ? float(row[size_t(iv)]) : 0.0f);
  }
  if (ir >= 0) cloud.radius = std::move(radius);
  if (vel) cloud.velocity = std::move(velocity);
  cloud.validate(path);
  for (auto& [k, vals] : extra) local.extra[ve.props[k].name] = std::move(vals);
  if (info) *info = std::move(local);
  return cloud;
}

template void write_ply(const std::string&, const PointCloud<2>&, const PlyInfo&);
template void write_ply(const std::string&, const PointCloud<3>&, const PlyInfo&);
template PointCloud<2> read_ply(const std::string&, PlyInfo*, bool);
template PointCloud<3> read_ply(const std::string&, PlyInfo*, bool);
template PointCloud<2> read_ply(std::istream&, const std::string&, PlyInfo*, bool);
template PointCloud<3> read_ply(std::istream&, const std::string&, PlyInfo*, bool);

}  // namespace pbls
