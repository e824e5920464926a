#include "io/json_input.h"

#include <algorithm>
#include <functional>
#include <optional>
#include <set>
#include <vector>

#include "base/errors.h"

namespace vkpick {
namespace {

using nlohmann::json;

// Notes a key repeated within one object (the parser alone would keep the last silently).
class DuplicateKeyCheck {
 public:
  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      keys_.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      keys_.pop_back();
    } else if (event == json::parse_event_t::key) {
      const std::string& k = parsed.get_ref<const std::string&>();
      if (!keys_.back().insert(k).second) duplicate_ = k;
    }
    return true;
  }
  const std::optional<std::string>& duplicate() const { return duplicate_; }

 private:
  std::vector<std::set<std::string>> keys_;
  std::optional<std::string> duplicate_;
};

// "[json.exception.parse_error.101] parse error at ..." -> "parse error at ...".
std::string untagged(const std::string& what) {
  const auto p = what.find("] ");
  return p == std::string::npos ? what : what.substr(p + 2);
}

}  // namespace

std::size_t json_nesting(std::string_view text) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

json parse_json_input(std::string_view text) {
  using Kind = JsonInputError::Kind;
  if (json_nesting(text) > kMaxJsonNesting) {
    const std::string msg =
        "JSON nested deeper than " + std::to_string(kMaxJsonNesting) + " levels";
    throw JsonInputError(Kind::too_deep, msg, msg);
  }
  DuplicateKeyCheck dup;
  json j;
  try {
    j = json::parse(text, std::ref(dup));
  } catch (const json::parse_error& e) {
    throw JsonInputError(Kind::not_json, printable(e.what()), printable(untagged(e.what())));
  } catch (const json::out_of_range& e) {
    throw JsonInputError(Kind::number_range, printable(e.what()), printable(untagged(e.what())));
  }
  if (dup.duplicate()) {
    const std::string key = printable(*dup.duplicate());
    throw JsonInputError(Kind::duplicate_key, "duplicate key \"" + key + "\"", key);
  }
  return j;
}

}  // namespace vkpick
