#include "presight/predict/baselines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "presight/image/quality.h"

namespace presight::predict {
namespace {

CameraModel Camera(int width, int height, double f) {
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = f;
  camera.cx = (width - 1) / 2.0;
  camera.cy = (height - 1) / 2.0;
  return camera;
}

Image Pattern(int width, int height) {
  Image image(width, height, PixelFormat::kRgb8);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.mat().at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uint8_t>((x * 7) % 256), static_cast<uint8_t>((y * 5) % 256),
                    static_cast<uint8_t>((x + y) % 256));
    }
  }
  return image;
}

TEST(BaselinesTest, DelayedVideoInTheSourceCameraIsTheSourceImage) {
  const CameraModel camera = Camera(80, 60, 70.0);
  const Image source = Pattern(80, 60);
  auto d0 = DelayedVideo(source, camera, camera);
  ASSERT_TRUE(d0.ok()) << d0.error().message();
  EXPECT_EQ(d0->valid.CountValid(), 80 * 60);
  auto psnr = Psnr(d0->image, source);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GT(*psnr, 60.0);
}

TEST(BaselinesTest, DelayedVideoAtTwiceTheFocalLengthShowsTheCentre) {
  const CameraModel source_camera = Camera(80, 60, 70.0);
  const CameraModel display = Camera(80, 60, 140.0);
  auto d0 = DelayedVideo(Pattern(80, 60), source_camera, display);
  ASSERT_TRUE(d0.ok());
  EXPECT_EQ(d0->valid.CountValid(), 80 * 60);
  // The display's centre pixel looks where the source's centre does.
  const cv::Vec3b centre = Pattern(80, 60).mat().at<cv::Vec3b>(30, 40);
  const cv::Vec3b shown = d0->image.mat().at<cv::Vec3b>(30, 40);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(shown[c], centre[c], 40);
}

TEST(BaselinesTest, RotationReprojectionLooksUpTheTurnedRay) {
  CameraModel source_camera = Camera(120, 90, 100.0);
  source_camera.distortion.k1 = -0.1;
  const Image source = Pattern(120, 90);
  const Rigid3 world_from_source;
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()));
  const Rigid3 world_from_display(yaw, Eigen::Vector3d(0.3, 0.0, 0.0));  // the translation is ignored
  const CameraModel display = Camera(100, 80, 100.0);
  auto d1 = RotationReprojection(source, source_camera, world_from_source, display, world_from_display);
  ASSERT_TRUE(d1.ok()) << d1.error().message();
  // Part of the display turns out of the source's view.
  EXPECT_LT(d1->valid.CountValid(), 100 * 80);
  EXPECT_GT(d1->valid.CountValid(), 100 * 80 / 2);
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{20, 20}, {30, 60}, {10, 40}}) {
    const Eigen::Vector3d ray((u - display.cx) / display.fx, (v - display.cy) / display.fy, 1.0);
    const auto pixel = source_camera.Project(yaw * ray);
    ASSERT_TRUE(pixel.has_value());
    const int su = static_cast<int>(std::lround(pixel->x()));
    const int sv = static_cast<int>(std::lround(pixel->y()));
    ASSERT_TRUE(d1->valid.mat().at<uint8_t>(v, u) != 0) << u << "," << v;
    // Bilinear lookup next to the nearest pixel: within one pixel step of the pattern.
    const cv::Vec3b expected = source.mat().at<cv::Vec3b>(sv, su);
    const cv::Vec3b shown = d1->image.mat().at<cv::Vec3b>(v, u);
    EXPECT_NEAR(shown[2], expected[2], 3) << u << "," << v;
  }
}

TEST(BaselinesTest, RefusesASourceOfTheWrongSize) {
  auto d0 = DelayedVideo(Pattern(40, 30), Camera(80, 60, 70.0), Camera(80, 60, 70.0));
  ASSERT_FALSE(d0.ok());
  EXPECT_NE(d0.error().message().find("rgb8 80x60"), std::string::npos);
}

}  // namespace
}  // namespace presight::predict
