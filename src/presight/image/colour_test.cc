#include "presight/image/colour.h"

#include <gtest/gtest.h>

namespace presight {
namespace {

TEST(ColourTest, SrgbTransferFunctionAndItsInverse) {
  EXPECT_NEAR(SrgbToLinear(0.0f), 0.0f, 1e-7f);
  EXPECT_NEAR(SrgbToLinear(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(SrgbToLinear(0.5f), 0.21404f, 1e-4f);
  EXPECT_NEAR(SrgbToLinear(0.04f), 0.04f / 12.92f, 1e-7f);  // the linear segment
  EXPECT_NEAR(LinearToSrgb(SrgbToLinear(0.73f)), 0.73f, 1e-5f);
  EXPECT_EQ(SrgbToLinear(1.5f), SrgbToLinear(1.0f));  // clamped
  EXPECT_EQ(LinearToSrgb(-0.2f), 0.0f);
}

}  // namespace
}  // namespace presight
