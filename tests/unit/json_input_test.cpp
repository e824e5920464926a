#include "io/json_input.h"

#include <gtest/gtest.h>

#include <string>

namespace vkpick {
namespace {

using Kind = JsonInputError::Kind;

// The refusal of text, or a test failure when it parses.
JsonInputError refusal(const std::string& text) {
  try {
    (void)parse_json_input(text);
  } catch (const JsonInputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return JsonInputError(Kind::not_json, "", "");
}

std::string nested(std::size_t depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

TEST(JsonNesting, CountsArraysAndObjectsNotStrings) {
  EXPECT_EQ(json_nesting("1"), 0u);
  EXPECT_EQ(json_nesting(R"({"a": [1, {"b": []}], "c": {}})"), 4u);
  EXPECT_EQ(json_nesting(R"(["[[[", "\"[[", {}])"), 2u);  // brackets in strings, escaped quotes
  EXPECT_EQ(json_nesting("]]]][["), 2u);                  // stray closers do not go below 0
}

TEST(JsonInput, NestingLimitIsInclusive) {
  EXPECT_NO_THROW(parse_json_input(nested(kMaxJsonNesting)));
  const JsonInputError e = refusal(nested(kMaxJsonNesting + 1));
  EXPECT_EQ(e.kind, Kind::too_deep);
  EXPECT_EQ(e.detail, "JSON nested deeper than 32 levels");
}

TEST(JsonInput, RefusesWhatIsNotStrictJson) {
  for (const std::string text :
       {"{nope", "[1, NaN]", "[Infinity]", "[1] // c", "\"\xff\"", "{\"a\": 1,}"}) {
    const JsonInputError e = refusal(text);
    EXPECT_EQ(e.kind, Kind::not_json) << text;
    EXPECT_EQ(e.detail.rfind("parse error", 0), 0u)
        << e.detail;  // the "[json.exception...] " tag is gone
    EXPECT_NE(std::string(e.what()).find("[json.exception.parse_error"), std::string::npos)
        << e.what();
  }
  const JsonInputError e = refusal("[1e400]");
  EXPECT_EQ(e.kind, Kind::number_range);
  EXPECT_EQ(e.detail.rfind("number overflow", 0), 0u) << e.detail;
}

TEST(JsonInput, RefusesAKeyGivenTwiceInOneObject) {
  JsonInputError e = refusal(R"({"a": 1, "b": 2, "a": 3})");
  EXPECT_EQ(e.kind, Kind::duplicate_key);
  EXPECT_EQ(e.detail, "a");
  EXPECT_STREQ(e.what(), "duplicate key \"a\"");
  e = refusal(R"({"x": [{"k": 1, "k": 2}]})");  // in a nested object too
  EXPECT_EQ(e.detail, "k");
  // The same key in different objects is fine, and the value is the parsed document.
  const nlohmann::json j = parse_json_input(R"({"k": {"k": 1}, "l": [{"k": 2}, {"k": 3}]})");
  EXPECT_EQ(j["l"][1]["k"], 3);
}

}  // namespace
}  // namespace vkpick
