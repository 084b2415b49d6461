// TypeTable (pbls/base/type_table.h), the registry behind every family of
// kinds: lookups, the order of listings, and the tables it refuses.
#include "pbls/base/type_table.h"

#include <doctest/doctest.h>

#include <string>

using namespace pbls;

namespace {

int one() { return 1; }
int two() { return 2; }

std::string error_of(std::vector<TypeTable<int (*)()>::Entry> entries) {
  try {
    TypeTable<int (*)()> t("widget", std::move(entries));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("type table: finds entries by name and lists them in table order") {
  const TypeTable<int (*)()> t("widget", {{"zeta", "the last letter first", one}, {"alpha", "then the first", two}});
  CHECK(t.family() == "widget");
  REQUIRE(t.find("alpha"));
  CHECK(t.find("alpha")->read() == 2);
  CHECK(t.find("zeta")->read() == 1);
  CHECK(t.find("beta") == nullptr);
  CHECK(t.find("") == nullptr);
  CHECK(t.list() == "zeta, alpha");
  CHECK(t.names() == std::vector<std::string>{"zeta", "alpha"});
  const auto info = t.info();
  REQUIRE(info.size() == 2);
  CHECK(info[1].name == "alpha");
  CHECK(info[1].summary == "then the first");
}

TEST_CASE("type table: a name given twice, an empty name or summary and an empty table are refused") {
  CHECK(error_of({{"a", "x", one}, {"b", "y", one}, {"a", "z", two}}) ==
        "type table 'widget': 'a' is registered twice");
  CHECK(error_of({{"a", "x", one}, {"", "y", one}}) == "type table 'widget': entry 1 needs a name and a summary");
  CHECK(error_of({{"a", "", one}}) == "type table 'widget': entry 0 needs a name and a summary");
  CHECK(error_of({}) == "type table 'widget' has no entries");
  CHECK(error_of({{"a", "x", one}}).empty());
}
