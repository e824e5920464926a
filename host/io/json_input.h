// The rules every JSON text vkpick reads from a user goes through (camera files, service
// requests): nesting at most kMaxJsonNesting deep, checked before the parser sees the
// text; strict JSON (no NaN or Infinity, no comments, valid UTF-8); no key twice in one
// object. Callers turn a refusal into their own message.
#ifndef VKPICK_HOST_JSON_INPUT_H
#define VKPICK_HOST_JSON_INPUT_H

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace vkpick {

inline constexpr std::size_t kMaxJsonNesting = 32;

// Deepest nesting of arrays and objects in a JSON text (strings skipped; closers without
// an opener are ignored), so absurdly nested input is refused before a parser sees it.
std::size_t json_nesting(std::string_view text);

// Why a text was refused. what() is the parser's own message for not_json and
// number_range, and a description for the others.
class JsonInputError : public std::runtime_error {
 public:
  enum class Kind {
    too_deep,       // nested deeper than kMaxJsonNesting
    not_json,       // a syntax error, NaN/Infinity, invalid UTF-8
    number_range,   // a number no double holds (1e400)
    duplicate_key,  // a key given twice in one object
  };
  JsonInputError(Kind kind, const std::string& what, std::string detail)
      : std::runtime_error(what), kind(kind), detail(std::move(detail)) {}

  Kind kind;
  // not_json, number_range: the parser's message without its "[json.exception...] " tag
  // ("parse error at line 1, column 2: ..."); duplicate_key: the key (the last one
  // repeated when several are); too_deep: "JSON nested deeper than 32 levels". what() and
  // detail quote the text only through printable() (base/errors.h): the parser echoes the
  // bytes it stopped at, which may be invalid UTF-8 or control bytes.
  std::string detail;
};

// Parses text by the rules above. Throws JsonInputError.
nlohmann::json parse_json_input(std::string_view text);

}  // namespace vkpick

#endif  // VKPICK_HOST_JSON_INPUT_H
