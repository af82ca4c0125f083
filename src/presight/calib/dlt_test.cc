#include "presight/calib/dlt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

struct Scene {
  Eigen::Matrix3d k;
  Rigid3 camera_from_world;
  ProjectionMatrix projection;
  std::vector<Eigen::Vector3d> points_in_world;
  std::vector<Eigen::Vector2d> pixels;
};

// A 640x480 camera with a 12 mm lens (about 1200 px) looking at points 2-3 m away, spread over the view.
Scene MakeScene(int count, double noise_px, std::mt19937_64& rng) {
  Scene s;
  s.k << 1210.0, 0.0, 322.5, 0.0, 1195.0, 236.0, 0.0, 0.0, 1.0;
  s.camera_from_world = Rigid3(RotationFromRollPitchYaw(0.2, -0.35, 1.1), Eigen::Vector3d(0.3, -0.2, 2.1));
  s.projection = ProjectionMatrix::FromCamera(s.k, s.camera_from_world);
  const Rigid3 world_from_camera = s.camera_from_world.Inverse();
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  while (static_cast<int>(s.pixels.size()) < count) {
    const double z = 2.5 + 0.5 * unit(rng);
    const Eigen::Vector3d in_camera(0.25 * z * unit(rng), 0.19 * z * unit(rng), z);
    const Eigen::Vector3d in_world = world_from_camera * in_camera;
    const std::optional<Eigen::Vector2d> pixel = s.projection.Project(in_world);
    if (!pixel) continue;
    s.points_in_world.push_back(in_world);
    s.pixels.push_back(*pixel + (noise_px > 0.0 ? Eigen::Vector2d(noise(rng), noise(rng)) : Eigen::Vector2d::Zero()));
  }
  return s;
}

double RelativeDifference(const ProjectionMatrix& a, const ProjectionMatrix& b) {
  const ProjectionMatrix na = *a.Normalized();
  const ProjectionMatrix nb = *b.Normalized();
  return (na.matrix() - nb.matrix()).norm() / nb.matrix().norm();
}

TEST(Dlt, RecoversAnExactMatrix) {
  std::mt19937_64 rng(testing::kTestSeed);
  const Scene s = MakeScene(30, 0.0, rng);
  const Result<DltResult> result = Dlt(s.points_in_world, s.pixels);
  ASSERT_TRUE(result.ok()) << result.error().message();
  EXPECT_LT(RelativeDifference(result->projection, s.projection), 1e-9);
  RecordProperty("relative_error", FormatShortest(RelativeDifference(result->projection, s.projection)));
  EXPECT_MATRIX_NEAR(result->decomposition.intrinsic_matrix, s.k, 1e-6);
  EXPECT_LT(RotationDistance(result->decomposition.camera_from_world, s.camera_from_world), 1e-9);
  EXPECT_LT(TranslationDistance(result->decomposition.camera_from_world, s.camera_from_world), 1e-9);
  EXPECT_LT(result->rms_px, 1e-8);
  ASSERT_EQ(result->residuals_px.size(), s.pixels.size());
}

TEST(Dlt, SixPointsAreEnoughWithoutNoise) {
  std::mt19937_64 rng(testing::kTestSeed + 1);
  const Scene s = MakeScene(6, 0.0, rng);
  const Result<DltResult> result = Dlt(s.points_in_world, s.pixels);
  ASSERT_TRUE(result.ok()) << result.error().message();
  EXPECT_LT(RelativeDifference(result->projection, s.projection), 1e-7);
}

TEST(Dlt, NoisyPixelsGiveIntrinsicsWithinOnePercent) {
  std::mt19937_64 rng(testing::kTestSeed + 2);
  const double noise_px = 0.3;
  const Scene s = MakeScene(100, noise_px, rng);
  const Result<DltResult> result = Dlt(s.points_in_world, s.pixels);
  ASSERT_TRUE(result.ok()) << result.error().message();
  const Eigen::Matrix3d& k = result->decomposition.intrinsic_matrix;
  RecordProperty("fx_error_percent", std::to_string(100.0 * std::abs(k(0, 0) / s.k(0, 0) - 1.0)));
  RecordProperty("fy_error_percent", std::to_string(100.0 * std::abs(k(1, 1) / s.k(1, 1) - 1.0)));
  RecordProperty("rms_px", std::to_string(result->rms_px));
  EXPECT_NEAR(k(0, 0), s.k(0, 0), 0.01 * s.k(0, 0));
  EXPECT_NEAR(k(1, 1), s.k(1, 1), 0.01 * s.k(1, 1));
  EXPECT_NEAR(k(0, 2), s.k(0, 2), 0.01 * s.k(0, 2));
  EXPECT_NEAR(k(1, 2), s.k(1, 2), 0.01 * s.k(1, 2));
  EXPECT_NEAR(k(0, 1), 0.0, 0.01 * s.k(0, 0));
  // The residual of the maximum-likelihood fit is the noise: sqrt(2) sigma, less the 11 fitted degrees.
  EXPECT_GT(result->rms_px, 0.7 * std::sqrt(2.0) * noise_px);
  EXPECT_LT(result->rms_px, 1.2 * std::sqrt(2.0) * noise_px);
  // Refinement never makes the fit worse than the linear solution.
  EXPECT_LE(result->rms_px, result->linear_rms_px + 1e-12);
  EXPECT_GT(result->iterations, 0);
}

TEST(Dlt, RefinementReducesTheReprojectionError) {
  std::mt19937_64 rng(testing::kTestSeed + 3);
  const Scene s = MakeScene(20, 2.0, rng);
  DltOptions linear_only;
  linear_only.refine = false;
  const Result<DltResult> linear = Dlt(s.points_in_world, s.pixels, linear_only);
  const Result<DltResult> refined = Dlt(s.points_in_world, s.pixels);
  ASSERT_TRUE(linear.ok() && refined.ok());
  EXPECT_EQ(linear->iterations, 0);
  EXPECT_NEAR(linear->rms_px, linear->linear_rms_px, 1e-9);
  EXPECT_LT(refined->rms_px, linear->rms_px);
}

TEST(Dlt, RefusesTooFewPoints) {
  std::mt19937_64 rng(testing::kTestSeed);
  const Scene s = MakeScene(5, 0.0, rng);
  const Result<DltResult> result = Dlt(s.points_in_world, s.pixels);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(result.error().message().find("at least 6"), std::string::npos) << result.error().message();
}

TEST(Dlt, RefusesCoplanarPointsAndSaysWhy) {
  const ProjectionMatrix camera =
      ProjectionMatrix::FromCamera(Eigen::Vector3d(1200.0, 1200.0, 1.0).asDiagonal(), Rigid3::Translation({0, 0, 2}));
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      // The plane x + 2y - z = 0.3.
      const Eigen::Vector3d p(0.1 * i, 0.1 * j, 0.1 * i + 0.2 * j - 0.3);
      points.push_back(p);
      pixels.push_back(*camera.Project(p));
    }
  }
  const Result<DltResult> result = Dlt(points, pixels);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code(), ErrorCode::kNoSolution);
  EXPECT_NE(result.error().message().find("coplanar"), std::string::npos) << result.error().message();
  EXPECT_NE(result.error().message().find("degenerate"), std::string::npos) << result.error().message();
}

TEST(Dlt, RefusesNonFiniteAndMismatchedInput) {
  std::mt19937_64 rng(testing::kTestSeed);
  Scene s = MakeScene(10, 0.0, rng);
  s.pixels[4].y() = std::nan("");
  const Result<DltResult> nan_result = Dlt(s.points_in_world, s.pixels);
  ASSERT_FALSE(nan_result.ok());
  EXPECT_NE(nan_result.error().message().find("correspondence 4"), std::string::npos);
  s.pixels.pop_back();
  const Result<DltResult> size_result = Dlt(s.points_in_world, s.pixels);
  ASSERT_FALSE(size_result.ok());
  EXPECT_NE(size_result.error().message().find("10 world points but 9 pixels"), std::string::npos);
  DltOptions bad;
  bad.max_iterations = 0;
  const Result<DltResult> option_result = Dlt(s.points_in_world, s.pixels, bad);
  ASSERT_FALSE(option_result.ok());
  EXPECT_NE(option_result.error().message().find("max_iterations = 0"), std::string::npos);
}

TEST(Dlt, ResidualsAreObservedMinusProjected) {
  const ProjectionMatrix camera =
      ProjectionMatrix::FromCamera(Eigen::Vector3d(1000.0, 1000.0, 1.0).asDiagonal(), Rigid3::Identity());
  const std::vector<Eigen::Vector3d> points = {{0.1, 0.2, 2.0}, {0.0, 0.0, -1.0}};
  const std::vector<Eigen::Vector2d> pixels = {{51.0, 98.0}, {0.0, 0.0}};
  const std::vector<Eigen::Vector2d> residuals = ProjectionResiduals(camera, points, pixels);
  ASSERT_EQ(residuals.size(), 2u);
  EXPECT_MATRIX_NEAR(residuals[0], Eigen::Vector2d(1.0, -2.0), 1e-12);
  EXPECT_TRUE(std::isnan(residuals[1].x()));  // behind the camera
}

}  // namespace
}  // namespace presight::calib
