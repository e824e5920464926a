// printable() (base/errors.h): file content in messages, escaped; and the readers and the
// JSON input quoting file content through it.
#include "base/errors.h"

#include <gtest/gtest.h>

#include <string>

#include "io/json_input.h"
#include "load/mesh_io.h"
#include "load/mesh_readers.h"
#include "scene/camera.h"
#include "test_support.h"

namespace vkpick {
namespace {

using test::error_of;
using namespace std::string_literals;

TEST(Printable, KeepsAsciiAndValidUtf8) {
  EXPECT_EQ(printable("f 1 2 3"), "f 1 2 3");
  EXPECT_EQ(printable("W\xC3\xBCrfel \xE2\x82\xAC \xF0\x9F\x98\x80"),
            "W\xC3\xBCrfel \xE2\x82\xAC \xF0\x9F\x98\x80");
  EXPECT_EQ(printable(""), "");
}

TEST(Printable, EscapesInvalidUtf8ByteByByte) {
  EXPECT_EQ(printable("\xAD"), "\\xAD");
  EXPECT_EQ(printable("a\xFF"
                      "b"),
            "a\\xFFb");
  EXPECT_EQ(printable("\xC3"), "\\xC3");                             // truncated
  EXPECT_EQ(printable("\xC0\xAF"), "\\xC0\\xAF");                    // overlong '/'
  EXPECT_EQ(printable("\xE0\x80\xAF"), "\\xE0\\x80\\xAF");           // overlong
  EXPECT_EQ(printable("\xED\xA0\x80"), "\\xED\\xA0\\x80");           // a surrogate
  EXPECT_EQ(printable("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // above U+10FFFF
  EXPECT_EQ(printable("\xE2\x82"), "\\xE2\\x82");                    // truncated at the end
}

TEST(Printable, EscapesControlsAndBackslash) {
  EXPECT_EQ(printable("a\x1b[31mb"), "a\\x1B[31mb");
  EXPECT_EQ(printable("\n\t\r"s + '\0' + "\x7F"), "\\x0A\\x09\\x0D\\x00\\x7F");
  EXPECT_EQ(printable("\xC2\x9B"), "\\xC2\\x9B");           // U+009B, the C1 CSI
  EXPECT_EQ(printable("\xE2\x80\xAE"), "\\xE2\\x80\\xAE");  // U+202E, right-to-left override
  EXPECT_EQ(printable("a\\xAD"), "a\\\\xAD");               // a literal backslash is not an escape
}

TEST(Printable, ObjTokensAreEscaped) {
  const std::string e =
      error_of<InputError>([] { parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \xAD\n", "m.obj"); });
  EXPECT_NE(e.find("m.obj:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("'\\xAD'"), std::string::npos) << e;
  EXPECT_EQ(e.find('\xAD'), std::string::npos) << e;
  const std::string s = error_of<InputError>([] { parse_obj("\x1b[2J 1 2\n", "m.obj"); });
  EXPECT_NE(s.find("'\\x1B[2J'"), std::string::npos) << s;
  EXPECT_EQ(s.find('\x1b'), std::string::npos) << s;
}

TEST(Printable, PlyHeaderTokensAreEscaped) {
  const std::string e = error_of<InputError>(
      [] { parse_ply("ply\nformat ascii 1.0\n\xAD\x1b 1\nend_header\n", "m.ply"); });
  EXPECT_NE(e.find("header line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("'\\xAD\\x1B'"), std::string::npos) << e;
  EXPECT_EQ(e.find('\xAD'), std::string::npos) << e;
  const std::string t = error_of<InputError>([] {
    parse_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty fl\xAD x\nend_header\n", "m.ply");
  });
  EXPECT_NE(t.find("'fl\\xAD'"), std::string::npos) << t;
}

TEST(Printable, JsonParseErrorsAndKeysAreEscaped) {
  try {
    parse_json_input("{\"eye\": \"\xAD\"}");
    FAIL() << "no error";
  } catch (const JsonInputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\xAD'), std::string::npos) << e.what();
    EXPECT_EQ(e.detail.find('\xAD'), std::string::npos) << e.detail;
    EXPECT_NE(e.detail.find("\\xAD"), std::string::npos) << e.detail;
  }
  try {
    parse_json_input("{\"a\\u001b\": 1, \"a\\u001b\": 2}");
    FAIL() << "no error";
  } catch (const JsonInputError& e) {
    EXPECT_EQ(e.detail, "a\\x1B");
  }
  const std::string u = error_of<InputError>(
      [] { parse_camera(nlohmann::json::parse("{\"\\u001b[2J\": 1}"), "c.json"); });
  EXPECT_NE(u.find("\\x1B[2J"), std::string::npos) << u;
  EXPECT_EQ(u.find('\x1b'), std::string::npos) << u;
}

}  // namespace
}  // namespace vkpick
