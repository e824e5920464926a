#include "base/json_text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace vkpick {
namespace {

TEST(JsonText, ShortestTextReadsBackToTheSameValue) {
  EXPECT_EQ(shortest_text(0.1), "0.1");
  EXPECT_EQ(shortest_text(0.1f), "0.1");  // not 0.100000001
  EXPECT_EQ(shortest_text(1e300), "1e+300");
  EXPECT_EQ(shortest_text(-2.5f), "-2.5");
  EXPECT_EQ(shortest_text(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(shortest_text(double(0.1f)), "0.10000000149011612");
}

TEST(JsonText, ShortestFloatIsTheDoubleOfItsShortestDecimal) {
  EXPECT_EQ(shortest(0.1f), 0.1);  // not 0.10000000149011612
  EXPECT_EQ(nlohmann::json(shortest(0.1f)).dump(), "0.1");
  for (const float f : {1.0f / 3.0f, 16777217.0f, 1e-45f, 3.4028235e38f, -0.0f}) {
    EXPECT_EQ(static_cast<float>(shortest(f)), f) << f;
    EXPECT_EQ(std::signbit(shortest(f)), std::signbit(f)) << f;
  }
  EXPECT_TRUE(std::isinf(shortest(std::numeric_limits<float>::infinity())));
  EXPECT_TRUE(std::isnan(shortest(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_EQ(vec_json({0.1f, 2.0f, -0.3f}).dump(), "[0.1,2.0,-0.3]");
}

}  // namespace
}  // namespace vkpick
