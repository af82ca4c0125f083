#include "presight/render/render_target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "presight/render/egl_context.h"

namespace presight::render {
namespace {

TEST(FaceId, EncodesAndDecodes) {
  for (const FaceId face : {FaceId{1, 0}, FaceId{7, 12345}, FaceId{kMaxFacePartId, kMaxFaceTriangles - 1}}) {
    const int32_t code = EncodeFaceId(face);
    EXPECT_GT(code, 0);
    const auto decoded = DecodeFaceId(code);
    ASSERT_TRUE(decoded.has_value());
    EXPECT_EQ(*decoded, face);
  }
  EXPECT_FALSE(DecodeFaceId(0).has_value());
  EXPECT_FALSE(DecodeFaceId(-5).has_value());
  EXPECT_NE(EncodeFaceId({2, 0}), EncodeFaceId({1, 1}));
}

class RenderTargetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto context = EglContext::CreateHeadless();
    ASSERT_TRUE(context.ok()) << context.error().message();
    context_ = std::move(*context).release();
  }
  static void TearDownTestSuite() {
    delete context_;
    context_ = nullptr;
  }
  static EglContext* context_;
};
EglContext* RenderTargetTest::context_ = nullptr;

TEST_F(RenderTargetTest, RejectsBadSizes) {
  for (const auto& [w, h] : {std::pair{0, 10}, std::pair{10, -1}, std::pair{1 << 20, 4}}) {
    auto target = RenderTarget::Create(w, h);
    ASSERT_FALSE(target.ok());
    EXPECT_EQ(target.error().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(target.error().message().find(SizeText(w, h)), std::string::npos) << target.error().message();
  }
}

TEST_F(RenderTargetTest, ClearedTargetReadsBackEmpty) {
  // An odd width checks row strides of the read-back.
  auto created = RenderTarget::Create(13, 7);
  ASSERT_TRUE(created.ok()) << created.error().message();
  RenderTarget& target = **created;
  target.BindAndClear(Eigen::Vector3f(1.0f, 0.5f, 0.0f), true, true);

  FinishGpu();
  auto colour = target.ReadColour();
  ASSERT_TRUE(colour.ok()) << colour.error().message();
  ASSERT_EQ(colour->format(), PixelFormat::kRgb8);
  ASSERT_EQ(colour->width(), 13);
  ASSERT_EQ(colour->height(), 7);
  for (int y = 0; y < 7; ++y) {
    for (int x = 0; x < 13; ++x) {
      const cv::Vec3b& p = colour->At<cv::Vec3b>(x, y);
      EXPECT_EQ(p[0], 255);
      EXPECT_NEAR(p[1], 128, 1);
      EXPECT_EQ(p[2], 0);
    }
  }
  auto depth = target.ReadDepth();
  ASSERT_TRUE(depth.ok());
  ASSERT_EQ(depth->format(), PixelFormat::kFloat32);
  EXPECT_TRUE(std::isinf(depth->At<float>(12, 6)) && depth->At<float>(12, 6) > 0.0f);
  auto weight = target.ReadTextureWeight();
  ASSERT_TRUE(weight.ok());
  EXPECT_EQ(weight->At<float>(3, 4), 0.0f);
  auto mask = target.ReadTexturedMask();
  ASSERT_TRUE(mask.ok());
  EXPECT_EQ(mask->CountValid(), 0);
  auto parts = target.ReadPartIds();
  ASSERT_TRUE(parts.ok());
  ASSERT_EQ(parts->format(), PixelFormat::kLabel32);
  EXPECT_EQ(cv::countNonZero(parts->mat()), 0);
  auto faces = target.ReadFaceIds();
  ASSERT_TRUE(faces.ok());
  EXPECT_EQ(cv::countNonZero(faces->mat()), 0);
}

}  // namespace
}  // namespace presight::render
