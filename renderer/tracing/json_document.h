// JSON scene documents with the error reporting of production renderers:
// every value knows its JSON pointer (RFC 6901) and can be located in the
// file as line:column by re-scanning the text (as Tungsten does); every key
// a reader asks for is remembered, so that keys nobody asked for (misspelt
// or unsupported) are reported instead of silently ignored (as pbrt-v4 and
// Mitsuba do); duplicate keys, which JSON parsers resolve silently, are
// errors. Private to pbls_render: the only place nlohmann-json is included.
#pragma once

#include "render/shading/math.h"

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace pbls::render {

class JsonDocument;

/// A value inside a document. Cheap to copy; valid while the document is.
class JsonValue {
 public:
  JsonValue(const JsonDocument* doc, const nlohmann::ordered_json* j, std::string pointer)
      : doc_(doc), j_(j), pointer_(std::move(pointer)) {}

  const std::string& pointer() const { return pointer_; }
  const nlohmann::ordered_json& raw() const { return *j_; }
  bool is_object() const { return j_->is_object(); }
  bool is_array() const { return j_->is_array(); }
  bool is_string() const { return j_->is_string(); }
  bool is_number() const { return j_->is_number(); }

  /// Object members. Each of these records `key` as one this object may
  /// hold, whether or not it is present.
  bool has(const std::string& key) const;
  JsonValue at(const std::string& key) const;  ///< required: an error names the missing key
  std::optional<JsonValue> find(const std::string& key) const;
  /// Every member (all count as known), in file order.
  std::vector<std::pair<std::string, JsonValue>> members() const;
  /// Array elements.
  std::vector<JsonValue> elements() const;

  /// Typed reads of this value; errors say what was expected.
  double number(double lo = -1e300, double hi = 1e300) const;
  float real(double lo = -1e30, double hi = 1e30) const { return float(number(lo, hi)); }
  long long integer(long long lo, long long hi) const;
  bool boolean() const;
  std::string string() const;
  Vec3f vec3() const;
  /// A colour: three non-negative numbers, or one for grey.
  Spectrum color() const;

  /// Shorthands for optional members with defaults.
  float real_or(const std::string& key, float def, double lo = -1e30, double hi = 1e30) const;
  long long integer_or(const std::string& key, long long def, long long lo, long long hi) const;
  bool boolean_or(const std::string& key, bool def) const;
  std::string string_or(const std::string& key, const std::string& def) const;
  Vec3f vec3_or(const std::string& key, const Vec3f& def) const;
  Spectrum color_or(const std::string& key, const Spectrum& def) const;

  /// The object's "type" member, which must be one of `valid`; an unknown
  /// name lists them.
  std::string type(const std::vector<std::string>& valid, const char* what) const;

  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void fail_member(const std::string& key, const std::string& message) const;

 private:
  void require_object() const;
  const JsonDocument* doc_;
  const nlohmann::ordered_json* j_;
  std::string pointer_;
};

class JsonDocument {
 public:
  /// Reads and parses the file. Syntax errors and duplicate keys throw
  /// pbls::Error with file:line:column and the offending line.
  explicit JsonDocument(const std::string& path);
  JsonDocument(const JsonDocument&) = delete;
  JsonDocument& operator=(const JsonDocument&) = delete;

  JsonValue root() const { return JsonValue(this, &json_, ""); }
  const std::string& path() const { return path_; }

  /// Throws for the first member (in file order) of any object that no
  /// reader asked for, listing the members that object may have.
  void check_all_known() const;

  /// Throws pbls::Error "file:line:col: pointer: message" with the line and
  /// a caret under the value (or under the key when at_key).
  [[noreturn]] void fail(const std::string& pointer, const std::string& message, bool at_key = false) const;

  /// Escapes a key as a JSON pointer token ("~" -> "~0", "/" -> "~1").
  static std::string escape(const std::string& key);

 private:
  friend class JsonValue;
  void note_key(const std::string& object_pointer, const std::string& key) const;
  /// "file:line:col: message", then the source line and a caret under the
  /// column, indented.
  std::string format(size_t offset, const std::string& message) const;

  std::string path_, text_;
  nlohmann::ordered_json json_;
  mutable std::map<std::string, std::set<std::string>> known_;
};

}  // namespace pbls::render
