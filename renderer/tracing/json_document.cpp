#include "json_document.h"

#include "pbls/base/error.h"

#include <climits>
#include <cmath>
#include <fstream>
#include <sstream>

namespace pbls::render {

namespace {

// A minimal JSON scanner over the original text, used only after the
// document parsed successfully (so the text is well-formed). It finds where
// a JSON pointer's value or key starts, and the first duplicate key.
class Scanner {
 public:
  explicit Scanner(const std::string& s) : s_(s) {}

  // Offset of the value (or of its key) at `tokens` below the value at i_.
  bool find(const std::vector<std::string>& tokens, bool at_key, size_t* offset) {
    ws();
    return find_here(tokens, 0, at_key, offset);
  }

  // First duplicate key in the document: its pointer and offset.
  bool duplicate(std::string* pointer, size_t* offset) {
    ws();
    return dup_here("", pointer, offset);
  }

 private:
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  // Reads a string at i_ (which is at '"') and decodes escapes (\uXXXX to
  // UTF-8) so that keys compare like the parser's.
  std::string string() {
    std::string out;
    ++i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c != '\\') {
        out += c;
        continue;
      }
      c = s_[i_++];
      switch (c) {
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          unsigned cp = unsigned(std::stoul(s_.substr(i_, 4), nullptr, 16));
          i_ += 4;
          if (cp >= 0xD800 && cp < 0xDC00 && i_ + 6 <= s_.size() && s_[i_] == '\\' && s_[i_ + 1] == 'u') {
            const unsigned lo = unsigned(std::stoul(s_.substr(i_ + 2, 4), nullptr, 16));
            i_ += 6;
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          if (cp < 0x80) {
            out += char(cp);
          } else if (cp < 0x800) {
            out += char(0xC0 | (cp >> 6));
            out += char(0x80 | (cp & 0x3F));
          } else if (cp < 0x10000) {
            out += char(0xE0 | (cp >> 12));
            out += char(0x80 | ((cp >> 6) & 0x3F));
            out += char(0x80 | (cp & 0x3F));
          } else {
            out += char(0xF0 | (cp >> 18));
            out += char(0x80 | ((cp >> 12) & 0x3F));
            out += char(0x80 | ((cp >> 6) & 0x3F));
            out += char(0x80 | (cp & 0x3F));
          }
          break;
        }
        default: out += c;  // \" \\ \/
      }
    }
    ++i_;  // closing quote
    return out;
  }
  void skip_value() {
    ws();
    if (i_ >= s_.size()) return;
    const char c = s_[i_];
    if (c == '"') {
      string();
    } else if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++i_;
      ws();
      if (i_ < s_.size() && s_[i_] == close) {
        ++i_;
        return;
      }
      for (;;) {
        ws();
        if (c == '{') {
          string();
          ws();
          ++i_;  // ':'
        }
        skip_value();
        ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        ++i_;  // close
        return;
      }
    } else {
      while (i_ < s_.size() && std::string(",}] \t\r\n").find(s_[i_]) == std::string::npos) ++i_;
    }
  }
  bool find_here(const std::vector<std::string>& tokens, size_t depth, bool at_key, size_t* offset) {
    ws();
    if (depth == tokens.size()) {
      *offset = i_;
      return true;
    }
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      for (;;) {
        ws();
        if (s_[i_] == '}') return false;
        const size_t key_at = i_;
        const std::string key = string();
        ws();
        ++i_;  // ':'
        if (key == tokens[depth]) {
          if (at_key && depth + 1 == tokens.size()) {
            *offset = key_at;
            return true;
          }
          return find_here(tokens, depth + 1, at_key, offset);
        }
        skip_value();
        ws();
        if (s_[i_] != ',') return false;
        ++i_;
      }
    }
    if (c == '[') {
      ++i_;
      long index = -1;
      try {
        index = std::stol(tokens[depth]);
      } catch (...) {
        return false;
      }
      for (long k = 0;; ++k) {
        ws();
        if (s_[i_] == ']') return false;
        if (k == index) return find_here(tokens, depth + 1, at_key, offset);
        skip_value();
        ws();
        if (s_[i_] != ',') return false;
        ++i_;
      }
    }
    return false;
  }
  bool dup_here(const std::string& here, std::string* pointer, size_t* offset) {
    ws();
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      std::set<std::string> seen;
      for (;;) {
        ws();
        if (s_[i_] == '}') {
          ++i_;
          return false;
        }
        const size_t key_at = i_;
        const std::string key = string();
        const std::string child = here + "/" + JsonDocument::escape(key);
        if (!seen.insert(key).second) {
          *pointer = child;
          *offset = key_at;
          return true;
        }
        ws();
        ++i_;  // ':'
        if (dup_here(child, pointer, offset)) return true;
        ws();
        if (s_[i_] == ',') ++i_;
      }
    }
    if (c == '[') {
      ++i_;
      for (long k = 0;; ++k) {
        ws();
        if (s_[i_] == ']') {
          ++i_;
          return false;
        }
        if (dup_here(here + "/" + std::to_string(k), pointer, offset)) return true;
        ws();
        if (s_[i_] == ',') ++i_;
      }
    }
    skip_value();
    return false;
  }

  const std::string& s_;
  size_t i_ = 0;
};

std::vector<std::string> split_pointer(const std::string& pointer) {
  std::vector<std::string> tokens;
  if (pointer.empty()) return tokens;
  size_t pos = 1;
  for (;;) {
    const size_t next = pointer.find('/', pos);
    std::string t = pointer.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
    std::string u;
    for (size_t k = 0; k < t.size(); ++k) {
      if (t[k] == '~' && k + 1 < t.size()) {
        u += t[k + 1] == '1' ? '/' : '~';
        ++k;
      } else {
        u += t[k];
      }
    }
    tokens.push_back(u);
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  return tokens;
}

const char* kind_name(const nlohmann::ordered_json& j) {
  if (j.is_object()) return "an object";
  if (j.is_array()) return "an array";
  if (j.is_string()) return "a string";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  return "null";
}

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

std::string JsonDocument::escape(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

JsonDocument::JsonDocument(const std::string& path) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the scene file");
  std::ostringstream os;
  os << in.rdbuf();
  text_ = os.str();
  try {
    json_ = nlohmann::ordered_json::parse(text_);
  } catch (const nlohmann::ordered_json::parse_error& e) {
    // e.byte counts from 1 and points just past the offending character.
    const size_t at = e.byte > 0 ? std::min(size_t(e.byte - 1), text_.size()) : 0;
    std::string why = e.what();
    if (const size_t colon = why.find(": "); colon != std::string::npos) {
      // Drop nlohmann's "[json.exception...] parse error at line x, column
      // y" prefix: the location is ours.
      const size_t second = why.find(": ", colon + 2);
      why = second != std::string::npos ? why.substr(second + 2) : why.substr(colon + 2);
    }
    throw Error(format(at, "invalid JSON: " + why));
  } catch (const nlohmann::ordered_json::out_of_range& e) {
    // Error 406, a number beyond a double's range ("1e400"): nlohmann throws
    // out_of_range, not parse_error, and gives no offset, but quotes the
    // token, so the first occurrence of it is the place. Found by
    // fuzz_scene: it escaped the reader ("pbls: internal error").
    std::string why = e.what();
    if (const size_t bracket = why.find("] "); why.rfind("[json.exception", 0) == 0 && bracket != std::string::npos)
      why = why.substr(bracket + 2);
    size_t at = 0;
    const size_t q1 = why.find('\''), q2 = why.rfind('\'');
    if (q1 != std::string::npos && q2 > q1 + 1)
      at = std::min(text_.find(why.substr(q1 + 1, q2 - q1 - 1)), text_.size());
    throw Error(format(at, "invalid JSON: " + why));
  }
  std::string dup;
  size_t offset = 0;
  Scanner sc(text_);
  if (sc.duplicate(&dup, &offset)) {
    throw Error(format(offset, dup + ": duplicate key (a JSON parser would keep one of them silently)"));
  }
}

std::string JsonDocument::format(size_t offset, const std::string& message) const {
  size_t line = 1, line_start = 0;
  for (size_t i = 0; i < offset && i < text_.size(); ++i) {
    if (text_[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  const size_t col = offset - line_start + 1;
  size_t line_end = text_.find('\n', line_start);
  if (line_end == std::string::npos) line_end = text_.size();
  std::string src = text_.substr(line_start, line_end - line_start);
  if (!src.empty() && src.back() == '\r') src.pop_back();
  // Tabs stay tabs under the caret, so it lines up in any tab width.
  std::string pad;
  for (size_t k = 0; k + 1 < col && k < src.size(); ++k) pad += src[k] == '\t' ? '\t' : ' ';
  return path_ + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + message + "\n    " + src +
         "\n    " + pad + "^";
}

void JsonDocument::fail(const std::string& pointer, const std::string& message, bool at_key) const {
  size_t offset = 0;
  Scanner sc(text_);
  const std::string where = pointer.empty() ? "(top level)" : pointer;
  if (!sc.find(split_pointer(pointer), at_key, &offset)) throw Error(path_ + ": " + where + ": " + message);
  throw Error(format(offset, where + ": " + message));
}

void JsonDocument::note_key(const std::string& object_pointer, const std::string& key) const {
  known_[object_pointer].insert(key);
}

void JsonDocument::check_all_known() const {
  // Depth-first in file order, so the first unknown key reported is the
  // first one in the file.
  struct Walk {
    const JsonDocument& doc;
    void operator()(const nlohmann::ordered_json& j, const std::string& ptr) const {
      if (j.is_object()) {
        const auto it = doc.known_.find(ptr);
        for (auto m = j.begin(); m != j.end(); ++m) {
          const std::string child = ptr + "/" + escape(m.key());
          if (it == doc.known_.end() || !it->second.count(m.key())) {
            std::string valid;
            if (it != doc.known_.end())
              for (const auto& k : it->second) valid += (valid.empty() ? "" : ", ") + k;
            doc.fail(child, "unknown key '" + m.key() + "'" +
                                (valid.empty() ? std::string(" (this object takes no keys here)")
                                               : "; valid keys here: " + valid),
                     true);
          }
          (*this)(m.value(), child);
        }
      } else if (j.is_array()) {
        for (size_t k = 0; k < j.size(); ++k) (*this)(j[k], ptr + "/" + std::to_string(k));
      }
    }
  };
  Walk{*this}(json_, "");
}

// --- JsonValue -------------------------------------------------------------

void JsonValue::require_object() const {
  if (!j_->is_object()) fail(std::string("expected an object, got ") + kind_name(*j_));
}

bool JsonValue::has(const std::string& key) const {
  require_object();
  doc_->note_key(pointer_, key);
  return j_->contains(key);
}

JsonValue JsonValue::at(const std::string& key) const {
  if (!has(key)) fail("missing key '" + key + "'");
  return JsonValue(doc_, &(*j_)[key], pointer_ + "/" + JsonDocument::escape(key));
}

std::optional<JsonValue> JsonValue::find(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return JsonValue(doc_, &(*j_)[key], pointer_ + "/" + JsonDocument::escape(key));
}

std::vector<std::pair<std::string, JsonValue>> JsonValue::members() const {
  require_object();
  std::vector<std::pair<std::string, JsonValue>> out;
  for (auto it = j_->begin(); it != j_->end(); ++it) {
    doc_->note_key(pointer_, it.key());
    out.emplace_back(it.key(), JsonValue(doc_, &it.value(), pointer_ + "/" + JsonDocument::escape(it.key())));
  }
  return out;
}

std::vector<JsonValue> JsonValue::elements() const {
  if (!j_->is_array()) fail(std::string("expected an array, got ") + kind_name(*j_));
  std::vector<JsonValue> out;
  for (size_t k = 0; k < j_->size(); ++k) out.emplace_back(doc_, &(*j_)[k], pointer_ + "/" + std::to_string(k));
  return out;
}

double JsonValue::number(double lo, double hi) const {
  if (!j_->is_number()) fail(std::string("expected a number, got ") + kind_name(*j_));
  const double v = j_->get<double>();
  if (!std::isfinite(v) || v < lo || v > hi)
    fail(format_number(v) + " is out of range [" + format_number(lo) + ", " + format_number(hi) + "]");
  return v;
}

long long JsonValue::integer(long long lo, long long hi) const {
  if (!j_->is_number_integer()) fail(std::string("expected an integer, got ") + kind_name(*j_));
  const long long v = j_->is_number_unsigned() ? (long long)(std::min<uint64_t>(j_->get<uint64_t>(), uint64_t(LLONG_MAX)))
                                               : j_->get<long long>();
  if (v < lo || v > hi)
    fail(std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

bool JsonValue::boolean() const {
  if (!j_->is_boolean()) fail(std::string("expected true or false, got ") + kind_name(*j_));
  return j_->get<bool>();
}

std::string JsonValue::string() const {
  if (!j_->is_string()) fail(std::string("expected a string, got ") + kind_name(*j_));
  return j_->get<std::string>();
}

Vec3f JsonValue::vec3() const {
  if (!j_->is_array() || j_->size() != 3) fail("expected an array of three numbers");
  Vec3f v;
  const auto e = elements();
  for (int k = 0; k < 3; ++k) v[k] = e[size_t(k)].real();
  return v;
}

Spectrum JsonValue::color() const {
  if (j_->is_number()) return Spectrum::Constant(real(0.0, 1e30));
  if (!j_->is_array() || j_->size() != 3) fail("expected a colour: three numbers [r, g, b], or one number for grey");
  Spectrum c;
  const auto e = elements();
  for (int k = 0; k < 3; ++k) c[k] = e[size_t(k)].real(0.0, 1e30);
  return c;
}

float JsonValue::real_or(const std::string& key, float def, double lo, double hi) const {
  const auto v = find(key);
  return v ? v->real(lo, hi) : def;
}
long long JsonValue::integer_or(const std::string& key, long long def, long long lo, long long hi) const {
  const auto v = find(key);
  return v ? v->integer(lo, hi) : def;
}
bool JsonValue::boolean_or(const std::string& key, bool def) const {
  const auto v = find(key);
  return v ? v->boolean() : def;
}
std::string JsonValue::string_or(const std::string& key, const std::string& def) const {
  const auto v = find(key);
  return v ? v->string() : def;
}
Vec3f JsonValue::vec3_or(const std::string& key, const Vec3f& def) const {
  const auto v = find(key);
  return v ? v->vec3() : def;
}
Spectrum JsonValue::color_or(const std::string& key, const Spectrum& def) const {
  const auto v = find(key);
  return v ? v->color() : def;
}

std::string JsonValue::type(const std::vector<std::string>& valid, const char* what) const {
  const JsonValue t = at("type");
  const std::string name = t.string();
  for (const auto& v : valid)
    if (v == name) return name;
  std::string list;
  for (const auto& v : valid) list += (list.empty() ? "" : ", ") + v;
  t.fail(std::string("unknown ") + what + " type '" + name + "'; valid types: " + list);
}

void JsonValue::fail(const std::string& message) const { doc_->fail(pointer_, message); }

void JsonValue::fail_member(const std::string& key, const std::string& message) const {
  doc_->fail(pointer_ + "/" + JsonDocument::escape(key), message);
}

}  // namespace pbls::render
