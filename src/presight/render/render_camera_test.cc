#include "presight/render/render_camera.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>

#include "presight/testing/testing.h"

namespace presight::render {
namespace {

CameraModel SampleCamera() {
  CameraModel model;
  model.width = 160;
  model.height = 120;
  model.fx = 150.0;
  model.fy = 148.0;
  model.cx = 81.3;
  model.cy = 58.6;
  return model;
}

// The pixel where OpenGL puts a camera-frame point with the projection: window coordinates from the
// viewport transform, minus the half-pixel offset of pixel centres.
Eigen::Vector2d GlPixel(const Eigen::Matrix4d& clip_from_camera, const Eigen::Vector3d& point, int width, int height) {
  const Eigen::Vector4d clip = clip_from_camera * point.homogeneous();
  const Eigen::Vector2d ndc = clip.head<2>() / clip.w();
  return Eigen::Vector2d((ndc.x() + 1.0) * 0.5 * width - 0.5, (ndc.y() + 1.0) * 0.5 * height - 0.5);
}

TEST(ClipFromCamera, PixelCentresAgreeWithCameraModelProject) {
  const CameraModel model = SampleCamera();
  const Eigen::Matrix4d clip_from_camera = ClipFromCamera(model, 0.1, 50.0);
  std::mt19937 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> lateral(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(0.2, 40.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d point(lateral(rng), lateral(rng), depth(rng));
    const auto expected = model.Project(point);
    ASSERT_TRUE(expected.has_value());
    EXPECT_MATRIX_NEAR(GlPixel(clip_from_camera, point, model.width, model.height), *expected, 1e-9);
  }
}

TEST(ClipFromCamera, DepthIsReversedBetweenThePlanes) {
  const CameraModel model = SampleCamera();
  const Eigen::Matrix4d clip_from_camera = ClipFromCamera(model, 0.1, 50.0);
  auto depth = [&](double z) {
    const Eigen::Vector4d clip = clip_from_camera * Eigen::Vector4d(0.0, 0.0, z, 1.0);
    return clip.z() / clip.w();
  };
  EXPECT_NEAR(depth(0.1), 1.0, 1e-12);
  EXPECT_NEAR(depth(50.0), 0.0, 1e-12);
  EXPECT_GT(depth(1.0), depth(2.0));
}

TEST(UndistortedCamera, KeepsIntrinsicsAndDropsDistortion) {
  CameraModel model = SampleCamera();
  model.distortion.k1 = -0.2;
  model.distortion.p2 = 0.001;
  const CameraModel pinhole = UndistortedCamera(model);
  EXPECT_TRUE(pinhole.distortion.IsZero());
  EXPECT_EQ(pinhole.fx, model.fx);
  EXPECT_EQ(pinhole.cy, model.cy);
  EXPECT_EQ(pinhole.width, model.width);
}

TEST(CoveringPinholeCamera, CoversEveryRayOfABarrelLens) {
  CameraModel model = SampleCamera();
  model.distortion.k1 = -0.25;
  model.distortion.k2 = 0.05;
  model.distortion.p1 = 0.001;
  const CameraModel covering = CoveringPinholeCamera(model, 4);
  EXPECT_TRUE(covering.distortion.IsZero());
  EXPECT_EQ(covering.fx, model.fx);
  EXPECT_GT(covering.width, model.width);  // barrel distortion squeezes a wider field into the image
  // Every image pixel's ray projects into the covering image, at least half a pixel inside.
  for (int v = 0; v < model.height; v += 7) {
    for (int u = 0; u < model.width; u += 7) {
      const auto ray = model.UnprojectToRay(Eigen::Vector2d(u, v));
      ASSERT_TRUE(ray.has_value());
      const auto pixel = covering.Project(*ray);
      ASSERT_TRUE(pixel.has_value());
      EXPECT_TRUE(covering.IsInImage(*pixel)) << pixel->transpose();
    }
  }
  // The same optical axis.
  const auto axis = covering.Project(Eigen::Vector3d(0.0, 0.0, 1.0));
  EXPECT_MATRIX_NEAR(*axis, Eigen::Vector2d(covering.cx, covering.cy), 1e-12);
}

TEST(CoveringPinholeCamera, PinholeGetsAOnePixelMargin) {
  const CameraModel model = SampleCamera();
  const CameraModel covering = CoveringPinholeCamera(model);
  EXPECT_EQ(covering.width, model.width + 3);
  EXPECT_EQ(covering.height, model.height + 3);
  const Eigen::Vector3d point(0.1, -0.2, 2.0);
  EXPECT_MATRIX_NEAR(*covering.Project(point), *model.Project(point) + Eigen::Vector2d(1.5, 1.5), 1e-12);
}

TEST(RenderCamera, ValidateNamesTheBadField) {
  RenderCamera camera;
  camera.model = SampleCamera();
  EXPECT_TRUE(camera.Validate().ok());
  camera.near_plane = 0.0;
  auto status = camera.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("near_plane = 0"), std::string::npos) << status.error().message();
  camera.near_plane = 1.0;
  camera.far_plane = 0.5;
  status = camera.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("far_plane = 0.5"), std::string::npos) << status.error().message();
  camera.far_plane = 10.0;
  camera.model.width = 0;
  status = camera.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("width"), std::string::npos) << status.error().message();
}

}  // namespace
}  // namespace presight::render
