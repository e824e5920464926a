// The HTTP framing rules (service/transport/http_framing.h) against RFC 9112 section 6, case by
// case.
#include <gtest/gtest.h>

#include <string>

#include "service/transport/http_framing.h"

namespace vkpick::service {
namespace {

const FramingLimits kLimits{1000};

FramingVerdict check(const HeaderFields& h, const char* method = "POST",
                     const char* version = "HTTP/1.1") {
  return check_framing(method, version, h, kLimits);
}

void expect_refused(const FramingVerdict& v, int status, const std::string& phrase) {
  EXPECT_EQ(v.status, status) << v.reason;
  EXPECT_NE(v.reason.find(phrase), std::string::npos) << v.reason;
}

TEST(HttpFraming, OneDecimalContentLengthIsFine) {
  EXPECT_TRUE(check({{"Content-Length", "12"}}).ok());
  EXPECT_TRUE(check({{"content-length", " 0 "}}).ok());
  EXPECT_TRUE(check({{"Content-Length", "1000"}}).ok());
  EXPECT_TRUE(check({{"Host", "x"}}).ok());  // no body: an empty one
  EXPECT_TRUE(check({}, "GET").ok());
  EXPECT_TRUE(check({{"Content-Length", "0"}}, "GET").ok());
}

TEST(HttpFraming, ChunkedAloneIsFine) {
  EXPECT_TRUE(check({{"Transfer-Encoding", "chunked"}}).ok());
  EXPECT_TRUE(check({{"Transfer-Encoding", "chunked"}}).close_after);
  EXPECT_FALSE(check({{"Content-Length", "5"}}).close_after);
  EXPECT_TRUE(check({{"Transfer-Encoding", "Chunked"}}).ok());
  EXPECT_TRUE(check({{"transfer-encoding", "chunked"}}, "PUT").ok());
}

TEST(HttpFraming, DuplicateOrConflictingContentLengthIs400) {
  expect_refused(check({{"Content-Length", "5"}, {"Content-Length", "5"}}), 400,
                 "more than one Content-Length");
  expect_refused(check({{"Content-Length", "5"}, {"content-length", "6"}}), 400,
                 "more than one Content-Length");
  for (const char* list : {"5, 5", "5,6"})
    expect_refused(check({{"Content-Length", list}}), 400, "not a decimal number");
}

TEST(HttpFraming, NegativeSignedOrMalformedContentLengthIs400) {
  expect_refused(check({{"Content-Length", "-1"}}), 400, "'-1' is not a decimal number");
  for (const char* malformed : {"+5", "0x10", "5 5", "", "1e3"})
    expect_refused(check({{"Content-Length", malformed}}), 400, "not a decimal number");
}

TEST(HttpFraming, OverflowingContentLengthIs400AndLargeIs413) {
  for (const char* huge : {"18446744073709551616", "99999999999999999999999"})
    expect_refused(check({{"Content-Length", huge}}), 400, "overflows");
  // The largest 64-bit length parses; it is past the limit.
  expect_refused(check({{"Content-Length", "18446744073709551615"}}), 413, "--max-request-bytes");
  expect_refused(check({{"Content-Length", "1001"}}), 413, "past 1000 bytes");
}

TEST(HttpFraming, TransferEncodingWithContentLengthIs400) {
  expect_refused(check({{"Transfer-Encoding", "chunked"}, {"Content-Length", "5"}}), 400,
                 "both Transfer-Encoding and Content-Length");
  expect_refused(check({{"Content-Length", "0"}, {"Transfer-Encoding", "chunked"}}), 400,
                 "both Transfer-Encoding and Content-Length");
}

TEST(HttpFraming, ChunkedNotFinalIs400UnknownCodingIs501) {
  expect_refused(check({{"Transfer-Encoding", "gzip"}}), 400, "final coding is not chunked");
  expect_refused(check({{"Transfer-Encoding", "chunked, gzip"}}), 400,
                 "final coding is not chunked");
  expect_refused(check({{"Transfer-Encoding", "chunked;x=1"}}), 400, "final coding is not chunked");
  expect_refused(check({{"Transfer-Encoding", ""}}), 400, "final coding is not chunked");
  expect_refused(check({{"Transfer-Encoding", "chunked, chunked"}}), 400, "more than once");
  expect_refused(check({{"Transfer-Encoding", "chunked"}, {"Transfer-Encoding", "chunked"}}), 400,
                 "more than once");
  expect_refused(check({{"Transfer-Encoding", "gzip, chunked"}}), 501, "'gzip' is not supported");
  expect_refused(check({{"Transfer-Encoding", "identity"}, {"Transfer-Encoding", "chunked"}}), 501,
                 "'identity' is not supported");
  // The same single coding spelt otherwise than httplib decodes it.
  expect_refused(check({{"Transfer-Encoding", "chunked,"}}), 400, "single value \"chunked\"");
  expect_refused(check({{"Transfer-Encoding", " chunked"}}), 400, "single value \"chunked\"");
}

TEST(HttpFraming, TransferEncodingInHttp10Is400) {
  expect_refused(check({{"Transfer-Encoding", "chunked"}}, "POST", "HTTP/1.0"), 400, "HTTP/1.0");
}

TEST(HttpFraming, ABodyOnAMethodThatTakesNoneIs400) {
  expect_refused(check({{"Content-Length", "5"}}, "GET"), 400, "on a request that takes none");
  expect_refused(check({{"Content-Length", "1"}}, "HEAD"), 400, "on a request that takes none");
  expect_refused(check({{"Transfer-Encoding", "chunked"}}, "GET"), 400, "takes no body");
  expect_refused(check({{"Content-Length", "-1"}}, "GET"), 400, "not a decimal number");
}

TEST(HttpFraming, TooManyOrTooLargeHeaderFieldsAre431) {
  HeaderFields many;
  for (int i = 0; i <= 100; ++i) many.emplace_back("X-" + std::to_string(i), "1");
  expect_refused(check(many), 431, "more than 100 header fields");
  many.pop_back();
  EXPECT_TRUE(check(many).ok());
  HeaderFields large;
  for (int i = 0; i < 5; ++i) large.emplace_back("X-" + std::to_string(i), std::string(8000, 'a'));
  expect_refused(check(large), 431, "past 32768 bytes");
}

TEST(HttpFraming, MethodsWhoseBodyHttplibReads) {
  for (const char* m : {"POST", "PUT", "PATCH", "DELETE"}) EXPECT_TRUE(method_reads_body(m)) << m;
  for (const char* m : {"GET", "HEAD", "OPTIONS", "TRACE", "CONNECT", "post"})
    EXPECT_FALSE(method_reads_body(m)) << m;
}

}  // namespace
}  // namespace vkpick::service
