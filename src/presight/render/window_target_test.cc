#include "presight/render/window_target.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "presight/render/scene_renderer.h"

namespace presight::render {
namespace {

TEST(WindowTarget, RejectsAnEmptySize) {
  WindowOptions options;
  options.width = 0;
  auto window = WindowTarget::Create(options);
  ASSERT_FALSE(window.ok());
  EXPECT_EQ(window.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(window.error().message().find("0x720"), std::string::npos) << window.error().message();
}

TEST(WindowTarget, PresentsWhatTheRendererDrew) {
  WindowOptions options;
  options.title = "presight window_target_test";
  options.width = 160;
  options.height = 120;
  options.vsync = false;
  auto window = WindowTarget::Create(options);
  if (!window.ok()) {
    ASSERT_EQ(window.error().code(), ErrorCode::kUnavailable) << window.error().message();
    GTEST_SKIP() << "no window can be opened here (" << window.error().message()
                 << "); the headless tests cover the same rendering code";
  }
  // The same code path as headless: renderer and target on the window's context.
  auto renderer = SceneRenderer::Create();
  ASSERT_TRUE(renderer.ok()) << renderer.error().message();
  auto target = RenderTarget::Create(160, 120);
  ASSERT_TRUE(target.ok()) << target.error().message();
  Image image(160, 120, PixelFormat::kRgb8);
  image.mat().setTo(cv::Scalar(255, 128, 0));
  ASSERT_TRUE((*renderer)->SetImage(image).ok());
  ASSERT_TRUE((*renderer)->DrawImage(**target).ok());
  for (int frame = 0; frame < 3; ++frame) {
    const Status presented = (*window)->Present(**target);
    ASSERT_TRUE(presented.ok()) << presented.error().message();
    EXPECT_FALSE((*window)->ShouldClose());
  }
  EXPECT_GT((*window)->framebuffer_width(), 0);
  auto colour = (*target)->ReadColour();
  ASSERT_TRUE(colour.ok());
  EXPECT_EQ(colour->At<cv::Vec3b>(10, 10), cv::Vec3b(255, 128, 0));
  target->reset();
  renderer->reset();
}

}  // namespace
}  // namespace presight::render
