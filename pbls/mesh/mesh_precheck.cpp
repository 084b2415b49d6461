#include "mesh_precheck.h"

#include "pbls/base/error.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <vector>

namespace pbls::mesh_detail {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// The whitespace-separated tokens of one line.
std::vector<std::string_view> tokens_of(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string quoted(std::string_view token) {
  constexpr size_t kShown = 40;
  std::string s(token.substr(0, kShown));
  for (char& c : s)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return "'" + s + (token.size() > kShown ? "...'" : "'");
}

/// A count or an index: decimal digits only, at most 2^32 - 1 (assimp's
/// readers hold both in an unsigned int).
bool parse_count(std::string_view token, uint64_t& value) {
  if (token.empty() || token.size() > 10) return false;
  value = 0;
  for (char c : token) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + uint64_t(c - '0');
  }
  return value <= std::numeric_limits<uint32_t>::max();
}

/// A decimal number as both strtod and assimp's own float parser read it:
/// [sign] digits [. digits] [e [sign] digits], or NaN and infinity spelled
/// out. Hexadecimal floats, which strtod takes and assimp does not, are
/// refused, so the value checked here is the value assimp reads. At most 64
/// characters: assimp copies each line into a fixed buffer.
bool parse_number(std::string_view token, double& value) {
  if (token.empty() || token.size() > 64) return false;
  size_t i = 0;
  if (token[i] == '+' || token[i] == '-') ++i;
  if (i < token.size() && std::isalpha(static_cast<unsigned char>(token[i]))) {
    std::string lower;  // only for a word: a mesh has millions of numeric tokens
    for (size_t k = i; k < token.size(); ++k) lower += char(std::tolower(static_cast<unsigned char>(token[k])));
    if (lower != "nan" && lower != "inf" && lower != "infinity") return false;
    value = lower == "nan" ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
    return true;
  }
  size_t digits = 0;
  while (i < token.size() && std::isdigit(static_cast<unsigned char>(token[i]))) ++i, ++digits;
  if (i < token.size() && token[i] == '.') {
    ++i;
    while (i < token.size() && std::isdigit(static_cast<unsigned char>(token[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < token.size() && (token[i] == 'e' || token[i] == 'E')) {
    ++i;
    if (i < token.size() && (token[i] == '+' || token[i] == '-')) ++i;
    size_t exponent_digits = 0;
    while (i < token.size() && std::isdigit(static_cast<unsigned char>(token[i]))) ++i, ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  if (i != token.size()) return false;
  const std::string text(token);
  value = std::strtod(text.c_str(), nullptr);  // overflow gives infinity: refused as non-finite
  return true;
}

/// The lines of a text with '#' comments removed, keeping only lines with a
/// token, each with its 1-based line number.
struct Line {
  size_t number;
  std::vector<std::string_view> tokens;
};

class OffLines {
 public:
  explicit OffLines(std::string_view text) : text_(text) {}
  /// The next line holding a token, or false at the end of the text.
  bool next(Line& line) {
    while (pos_ < text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == std::string_view::npos) end = text_.size();
      std::string_view raw = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++number_;
      if (const size_t hash = raw.find('#'); hash != std::string_view::npos) raw = raw.substr(0, hash);
      line.tokens = tokens_of(raw);
      if (!line.tokens.empty()) {
        line.number = number_;
        return true;
      }
    }
    return false;
  }
  size_t bytes_left() const { return pos_ < text_.size() ? text_.size() - pos_ : 0; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  size_t number_ = 0;
};

}  // namespace

CanonicalOff canonical_off(std::string_view bytes, const std::string& path) {
  auto fail = [&](size_t line, const std::string& what) {
    return Error(path + ": cannot read mesh: OFF " + (line ? "line " + std::to_string(line) + ": " : "") + what);
  };
  if (bytes.find('\0') != std::string_view::npos)
    throw fail(0, "the file holds a NUL byte; binary OFF is not supported (only the ASCII format)");
  OffLines lines(bytes);
  Line line;
  if (!lines.next(line)) throw fail(0, "the file is empty");

  // The header keyword [ST][C][N][4][n]OFF, optional as the format allows:
  // without it the first line holds the counts.
  bool st = false, normals = false;
  std::vector<std::string_view> counts;
  const std::string_view first = line.tokens[0];
  if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF") {
    std::string_view prefix = first.substr(0, first.size() - 3);
    auto take = [&](std::string_view p) {
      if (prefix.substr(0, p.size()) != p) return false;
      prefix.remove_prefix(p.size());
      return true;
    };
    st = take("ST");
    take("C");
    normals = take("N");
    if (take("4") || take("n"))
      throw fail(line.number, "the header " + quoted(first) +
                                  " declares homogeneous or n-dimensional vertices, which are not supported");
    if (!prefix.empty()) throw fail(line.number, "the header " + quoted(first) + " is not [ST][C][N]OFF");
    counts.assign(line.tokens.begin() + 1, line.tokens.end());
    if (!counts.empty() && counts[0] == "BINARY") throw fail(line.number, "binary OFF is not supported (only ASCII)");
    if (counts.empty()) {
      if (!lines.next(line)) throw fail(0, "the file ends before the vertex and face counts");
      counts = line.tokens;
    }
  } else {
    uint64_t ignored;
    if (!parse_count(first, ignored))
      throw fail(line.number, "not an OFF file: it starts with " + quoted(first) +
                                  " (expected the OFF keyword or the vertex and face counts)");
    counts = line.tokens;
  }
  uint64_t nv = 0, nf = 0, ne = 0;
  if (counts.size() < 2 || counts.size() > 3 || !parse_count(counts[0], nv) || !parse_count(counts[1], nf) ||
      (counts.size() == 3 && !parse_count(counts[2], ne)))
    throw fail(line.number, "expected the counts 'vertices faces [edges]' as integers below 2^32");
  if (nv == 0) throw fail(line.number, "the file declares no vertices");
  if (nf == 0) throw fail(line.number, "the file declares no faces");

  CanonicalOff out;
  // Built line by line as the file is read, so a header's counts never size
  // an allocation.
  std::string vertices, faces;
  const size_t need = 3 + (normals ? 3 : 0) + (st ? 2 : 0);
  for (uint64_t v = 0; v < nv; ++v) {
    if (!lines.next(line))
      throw fail(0, "the file ends after " + std::to_string(v) + " of the " + std::to_string(nv) +
                        " vertices it declares");
    const auto& t = line.tokens;
    if (t.size() < need)
      throw fail(line.number, "vertex " + std::to_string(v) + " has " + std::to_string(t.size()) +
                                  " numbers, needs " + std::to_string(need));
    // Coordinates, then the normal (N), then colours (C, 0 to 4 numbers,
    // dropped), then the texture coordinates (ST), which are therefore the
    // line's last two numbers.
    std::vector<size_t> used = {0, 1, 2};
    if (normals) used.insert(used.end(), {3, 4, 5});
    if (st) used.insert(used.end(), {t.size() - 2, t.size() - 1});
    double xyz[3];
    for (size_t k = 0; k < used.size(); ++k) {
      double value;
      if (!parse_number(t[used[k]], value))
        throw fail(line.number, "vertex " + std::to_string(v) + ": " + quoted(t[used[k]]) + " is not a number");
      if (k < 3) xyz[k] = value;
      vertices += t[used[k]];
      vertices += k + 1 < used.size() ? ' ' : '\n';
    }
    if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
      throw Error(path + ": vertex " + std::to_string(v) + " has a non-finite coordinate (" + std::string(t[0]) +
                  ", " + std::string(t[1]) + ", " + std::string(t[2]) + ") on line " + std::to_string(line.number));
  }
  uint64_t written_faces = 0;
  for (uint64_t f = 0; f < nf; ++f) {
    if (!lines.next(line))
      throw fail(0, "the file ends after " + std::to_string(f) + " of the " + std::to_string(nf) +
                        " faces it declares");
    const auto& t = line.tokens;
    uint64_t n = 0;
    if (!parse_count(t[0], n))
      throw fail(line.number, "face " + std::to_string(f) + ": the corner count " + quoted(t[0]) +
                                  " is not a non-negative integer");
    if (n == 0) throw fail(line.number, "face " + std::to_string(f) + " has no corners");
    if (t.size() - 1 < n)
      throw fail(line.number, "face " + std::to_string(f) + " declares " + std::to_string(n) + " corners but lists " +
                                  std::to_string(t.size() - 1));
    std::vector<std::string_view> corners(t.begin() + 1, t.begin() + 1 + std::ptrdiff_t(n));
    for (std::string_view c : corners) {
      uint64_t index;
      if (!parse_count(c, index))
        throw fail(line.number, "face " + std::to_string(f) + ": the vertex index " + quoted(c) +
                                    " is not a non-negative integer");
      if (index >= nv)
        throw fail(line.number, "face " + std::to_string(f) + " refers to vertex " + std::to_string(index) +
                                    ", but the file has " + std::to_string(nv) + " vertices");
    }
    // assimp's OFF reader drops a polygon of more than 9 corners (with only a
    // log message); a fan from the first corner keeps it, exact for convex
    // polygons, which is what such files hold (docs/method.md sec. 4).
    if (n > 9) {
      ++out.polygons_fanned;
      for (size_t k = 1; k + 1 < n; ++k) {
        faces += "3 ";
        faces += corners[0];
        faces += ' ';
        faces += corners[k];
        faces += ' ';
        faces += corners[k + 1];
        faces += '\n';
        ++out.fan_triangles;
        ++written_faces;
      }
      continue;
    }
    faces += std::to_string(n);
    for (std::string_view c : corners) {
      faces += ' ';
      faces += c;
    }
    faces += '\n';
    ++written_faces;
  }
  out.text = std::string(st ? "ST" : "") + (normals ? "N" : "") + "OFF\n" + std::to_string(nv) + " " +
         std::to_string(written_faces) + " 0\n" + vertices + faces;
  return out;
}

void check_ply_header(std::string_view head, size_t file_size, const std::string& path) {
  size_t number = 0;
  auto fail = [&](const std::string& what) {
    return Error(path + ": cannot read mesh: PLY header" + (number ? " line " + std::to_string(number) : "") + ": " +
                 what);
  };
  // Bytes of a binary value of each PLY scalar type (0: not a type).
  auto scalar_size = [](std::string_view type) -> size_t {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
        type == "float32")
      return 4;
    if (type == "double" || type == "float64") return 8;
    return 0;
  };
  auto integral = [](std::string_view type) { return type != "float" && type != "float32" && type != "double" &&
                                                     type != "float64"; };
  struct Element {
    std::string name;
    uint64_t count = 0;
    size_t line = 0;
    size_t properties = 0;
    size_t min_binary = 0;  ///< bytes of one entry at the least (lists empty)
  };
  std::vector<Element> elements;
  std::string format;
  size_t pos = 0;
  bool ended = false;
  while (!ended) {
    size_t end = head.find('\n', pos);
    if (end == std::string_view::npos) {
      number = 0;
      throw fail("the header has no end_header line" +
                 std::string(head.size() < file_size ? " in its first " + std::to_string(head.size()) + " bytes" : ""));
    }
    std::string_view raw = head.substr(pos, end - pos);
    pos = end + 1;
    ++number;
    if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
    if (raw.find('\0') != std::string_view::npos) throw fail("a NUL byte in the header");
    const auto t = tokens_of(raw);
    if (number == 1) {
      if (t.size() != 1 || t[0] != "ply") throw fail("not a PLY file (the first line is not 'ply')");
      continue;
    }
    if (t.empty()) throw fail("an empty line");
    const std::string_view kw = t[0];
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "format") {
      if (!format.empty()) throw fail("a second format line");
      if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian") ||
          t[2] != "1.0")
        throw fail("expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      format = std::string(t[1]);
    } else if (kw == "element") {
      uint64_t count;
      if (t.size() != 3 || !parse_count(t[2], count))
        throw fail("expected 'element NAME COUNT' with COUNT an integer below 2^32");
      if (format.empty()) throw fail("an element before the format line");
      elements.push_back({std::string(t[1]), count, number, 0, 0});
    } else if (kw == "property") {
      if (elements.empty()) throw fail("a property before any element");
      Element& e = elements.back();
      if (t.size() == 3 && scalar_size(t[1])) {
        e.min_binary += scalar_size(t[1]);
      } else if (t.size() == 5 && t[1] == "list" && scalar_size(t[2]) && integral(t[2]) && scalar_size(t[3])) {
        e.min_binary += scalar_size(t[2]);
      } else {
        throw fail("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME' with PLY types, got " +
                   quoted(raw));
      }
      ++e.properties;
    } else if (kw == "end_header") {
      if (t.size() != 1) throw fail("end_header followed by " + quoted(t[1]));
      ended = true;
    } else {
      throw fail("unknown keyword " + quoted(kw));
    }
  }
  if (format.empty()) throw fail("no format line");
  for (const Element& e : elements)
    if (e.properties == 0) {
      number = e.line;
      throw fail("element '" + e.name + "' has no properties");
    }
  // What the counts need at the least: each binary entry its scalars and list
  // counts, each ASCII value one character and a separator.
  const size_t header_bytes = pos;
  const long double left = file_size > header_bytes ? static_cast<long double>(file_size - header_bytes) : 0.0L;
  long double needed = 0;
  for (const Element& e : elements) {
    const size_t per_entry = format == "ascii" ? 2 * e.properties : e.min_binary;
    needed += static_cast<long double>(e.count) * static_cast<long double>(per_entry);
    if (needed > left) {
      number = e.line;
      throw fail("element '" + e.name + "' declares " + std::to_string(e.count) + " entries of at least " +
                 std::to_string(per_entry) + " bytes, more than the " + std::to_string(file_size - header_bytes) +
                 " bytes after the header can hold (with the elements before it)");
    }
  }
}

}  // namespace pbls::mesh_detail
