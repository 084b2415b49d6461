/// @file type_table.h
/// @brief The registry of one family of kinds (the lights of a scene file,
/// the velocity fields of a simulation, ...): each kind is one entry, its
/// name, one line of documentation and its reader, so that adding a kind is
/// adding an entry. Everything that lists a family's kinds reads the table:
/// the valid names in error messages (in table order, which is the order of
/// the documentation), `pbls render --list-types`, and the test that
/// scenes/README.md documents every kind.
#pragma once

#include "pbls/base/error.h"

#include <string>
#include <string_view>
#include <vector>

namespace pbls {

/// A kind as listings show it: its name and documentation line.
struct TypeInfo {
  std::string name;
  std::string summary;
};

/// `Reader` is what the family's users call for a kind: a function pointer,
/// or a struct of them when a kind has more than one job (reading its keys
/// and building its object, or one reader per dimension).
template <class Reader>
class TypeTable {
 public:
  struct Entry {
    std::string name;
    std::string summary;  ///< one line, no full stop
    Reader read;
  };

  /// `family` names the kinds in messages ("light": "unknown light type 'x'").
  /// Throws pbls::Error for an empty table, an empty name or summary, or a
  /// name given twice: a table is written once, and a test constructs each.
  TypeTable(std::string family, std::vector<Entry> entries) : family_(std::move(family)), entries_(std::move(entries)) {
    if (entries_.empty()) throw Error("type table '" + family_ + "' has no entries");
    for (size_t i = 0; i < entries_.size(); ++i) {
      const Entry& e = entries_[i];
      if (e.name.empty() || e.summary.empty())
        throw Error("type table '" + family_ + "': entry " + std::to_string(i) + " needs a name and a summary");
      for (size_t j = 0; j < i; ++j)
        if (entries_[j].name == e.name)
          throw Error("type table '" + family_ + "': '" + e.name + "' is registered twice");
    }
  }

  const std::string& family() const { return family_; }
  const std::vector<Entry>& entries() const { return entries_; }

  /// The entry called `name`, or null.
  const Entry* find(std::string_view name) const {
    for (const Entry& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }

  /// The names, in table order.
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const Entry& e : entries_) n.push_back(e.name);
    return n;
  }

  /// The names, comma separated, in table order: "quad, sphere, sun".
  std::string list() const {
    std::string s;
    for (const Entry& e : entries_) s += (s.empty() ? "" : ", ") + e.name;
    return s;
  }

  std::vector<TypeInfo> info() const {
    std::vector<TypeInfo> v;
    for (const Entry& e : entries_) v.push_back({e.name, e.summary});
    return v;
  }

 private:
  std::string family_;
  std::vector<Entry> entries_;
};

}  // namespace pbls
