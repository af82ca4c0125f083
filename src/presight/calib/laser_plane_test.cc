#include "presight/calib/laser_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

CameraModel MakeCamera() {
  CameraModel camera{640, 480, 1200.0, 1200.0, 319.5, 239.5, {}};
  camera.distortion.k1 = -0.1;
  camera.distortion.k2 = 0.05;
  return camera;
}

// The light plane of the test, in the camera frame: nearly vertical, 0.15 m to the left of the camera
// at the origin and turned 10 degrees towards the optical axis.
Plane TrueLaserPlane() {
  return *Plane::FromPointAndNormal({-0.15, 0.0, 0.0}, {std::cos(DegToRad(10.0)), 0.03, -std::sin(DegToRad(10.0))});
}

double AngleDegrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return RadToDeg(std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))));
}

// The stripe on a target plane: points of the line where the target meets the laser plane, projected
// into the camera with pixel noise.
StripeObservation Observe(const CameraModel& camera, const Plane& laser, const Plane& target, double noise_px,
                          std::mt19937_64& rng) {
  StripeObservation observation;
  observation.target_plane_in_camera = target;
  const Line3 line = *IntersectPlanes(laser, target);
  std::normal_distribution<double> noise(0.0, noise_px);
  for (double s = -1.0; s <= 1.0; s += 0.01) {
    const Eigen::Vector3d point = line.point() + s * line.direction().normalized();
    const std::optional<Eigen::Vector2d> pixel = camera.Project(point);
    if (!pixel || !camera.IsInImage(*pixel)) continue;
    observation.pixels.push_back(*pixel + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return observation;
}

std::vector<Plane> TargetPoses() {
  return {*Plane::FromPointAndNormal({0.0, 0.0, 0.9}, {0.1, 0.0, -1.0}),
          *Plane::FromPointAndNormal({0.0, 0.0, 1.3}, {-0.2, 0.1, -1.0}),
          *Plane::FromPointAndNormal({0.0, 0.0, 1.7}, {0.3, -0.1, -1.0}),
          *Plane::FromPointAndNormal({0.0, 0.0, 1.1}, {-0.4, 0.0, -1.0})};
}

TEST(LaserPlane, ExactObservationsGiveThePlane) {
  const CameraModel camera = MakeCamera();
  const Plane laser = TrueLaserPlane();
  std::mt19937_64 rng(testing::kTestSeed);
  std::vector<StripeObservation> observations;
  for (const Plane& target : TargetPoses()) observations.push_back(Observe(camera, laser, target, 0.0, rng));
  const Result<LaserPlaneFit> fit = FitLaserPlaneToObservations(camera, observations);
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  Plane plane = fit->plane;
  if (plane.normal().dot(laser.normal()) < 0.0) plane = plane.Flipped();
  EXPECT_MATRIX_NEAR(plane.coefficients(), laser.coefficients(), 1e-9);
  EXPECT_LT(fit->rms_m, 1e-9);
  EXPECT_NEAR(plane.normal().norm(), 1.0, 1e-12);  // p1..p3 a unit normal, p4 = -n . x0
  EXPECT_EQ(fit->inliers.size(), fit->points.size());
}

TEST(LaserPlane, NoisyObservationsGiveThePlaneWithinFiveHundredthsOfADegree) {
  const CameraModel camera = MakeCamera();
  const Plane laser = TrueLaserPlane();
  std::mt19937_64 rng(testing::kTestSeed);
  std::vector<StripeObservation> observations;
  for (const Plane& target : TargetPoses()) observations.push_back(Observe(camera, laser, target, 0.2, rng));
  const Result<LaserPlaneFit> fit = FitLaserPlaneToObservations(camera, observations);
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  EXPECT_LT(AngleDegrees(fit->plane.normal(), laser.normal()), 0.05);
  RecordProperty("angle_error_deg", std::to_string(AngleDegrees(fit->plane.normal(), laser.normal())));
  // Where the optical axis meets the true plane (0.85 m away), the fitted one is within a millimetre.
  const Eigen::Vector3d on_axis = IntersectRayPlane(Ray3{{0, 0, 0}, {0, 0, 1}}, laser)->point;
  EXPECT_LT(std::abs(fit->plane.SignedDistance(on_axis)), 1e-3);
  EXPECT_GT(fit->rms_m, 0.0);
  EXPECT_LT(fit->rms_m, 1e-3);
  ASSERT_EQ(fit->residuals_m.size(), fit->points.size());
}

TEST(LaserPlane, RefusesASinglePoseAndSaysWhatToAdd) {
  const CameraModel camera = MakeCamera();
  std::mt19937_64 rng(testing::kTestSeed);
  const std::vector<StripeObservation> one = {Observe(camera, TrueLaserPlane(), TargetPoses()[1], 0.0, rng)};
  const Result<LaserPlaneFit> fit = FitLaserPlaneToObservations(camera, one);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code(), ErrorCode::kNoSolution);
  EXPECT_NE(fit.error().message().find("collinear"), std::string::npos) << fit.error().message();
  EXPECT_NE(fit.error().message().find("only one pose"), std::string::npos) << fit.error().message();
  EXPECT_NE(fit.error().message().find("another distance or tilt"), std::string::npos);
  // The same target plane twice does not help.
  const std::vector<StripeObservation> twice = {one[0], one[0]};
  const Result<LaserPlaneFit> again = FitLaserPlaneToObservations(camera, twice);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message().find("same plane"), std::string::npos) << again.error().message();
}

TEST(LaserPlane, ParallelTargetsAtTwoDistancesDetermineThePlane) {
  const CameraModel camera = MakeCamera();
  std::mt19937_64 rng(testing::kTestSeed);
  const std::vector<StripeObservation> parallel = {
      Observe(camera, TrueLaserPlane(), *Plane::FromPointAndNormal({0, 0, 1.0}, {0, 0, -1}), 0.0, rng),
      Observe(camera, TrueLaserPlane(), *Plane::FromPointAndNormal({0, 0, 1.5}, {0, 0, -1}), 0.0, rng)};
  const Result<LaserPlaneFit> fit = FitLaserPlaneToObservations(camera, parallel);
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  EXPECT_LT(AngleDegrees(fit->plane.normal(), TrueLaserPlane().normal()), 1e-6);
}

TEST(LaserPlane, ReportsARayThatMissesItsTarget) {
  const CameraModel camera = MakeCamera();
  StripeObservation observation;
  observation.target_plane_in_camera = *Plane::FromPointAndNormal({0, 0, -1.0}, {0, 0, 1});  // behind
  observation.pixels = {{320.0, 240.0}};
  const Result<LaserPlaneFit> fit = FitLaserPlaneToObservations(camera, std::vector{observation});
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message().find("pose 0, stripe point 0"), std::string::npos) << fit.error().message();
}

TEST(LaserPlane, RobustFitIgnoresMismatchedPoints) {
  const Plane laser = TrueLaserPlane();
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.0003);
  // Stereo-triangulated stripe points on the plane with 0.3 mm noise, and 30 % mismatches.
  const Eigen::Vector3d u = laser.normal().cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d v = laser.normal().cross(u);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 700; ++i) {
    const Eigen::Vector3d on_plane = laser.PointNearestOrigin() + (1.2 + 0.4 * unit(rng)) * u + 0.4 * unit(rng) * v;
    points.push_back(on_plane + noise(rng) * laser.normal());
  }
  for (int i = 0; i < 300; ++i)
    points.push_back(Eigen::Vector3d(0.4 * unit(rng), 0.3 * unit(rng), 1.3 + 0.4 * unit(rng)));
  const Result<LaserPlaneFit> fit = FitLaserPlaneRobust(points);
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  EXPECT_LT(AngleDegrees(fit->plane.normal(), laser.normal()), 0.05);
  EXPECT_GE(fit->inliers.size(), 700u);
  EXPECT_LT(fit->inliers.size(), 760u);  // a few mismatches fall within 2 mm of the plane by chance
  EXPECT_LT(fit->rms_m, 0.001);
  // Deterministic for a given seed.
  const Result<LaserPlaneFit> again = FitLaserPlaneRobust(points);
  EXPECT_EQ(again->inliers, fit->inliers);
}

TEST(LaserPlane, RobustFitRefusesTooFewInliersAndCollinearPoints) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.push_back({0.1 * i, 0.05 * i, 1.0});
  const Result<LaserPlaneFit> collinear = FitLaserPlaneRobust(line);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.error().message().find("collinear"), std::string::npos);
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 200; ++i) cloud.push_back({unit(rng), unit(rng), 2.0 + unit(rng)});
  LaserRansacOptions options;
  options.min_inlier_fraction = 0.5;
  const Result<LaserPlaneFit> scattered = FitLaserPlaneRobust(cloud, options);
  ASSERT_FALSE(scattered.ok());
  EXPECT_NE(scattered.error().message().find("at least 50 %"), std::string::npos) << scattered.error().message();
  options.iterations = 0;
  EXPECT_FALSE(FitLaserPlaneRobust(cloud, options).ok());
}

TEST(LaserPlane, TriangulatesAStripePixelWithOneCamera) {
  const CameraModel camera = MakeCamera();
  const Plane laser = TrueLaserPlane();
  const Eigen::Vector3d point = laser.Project(Eigen::Vector3d(0.1, -0.08, 1.25));
  const Eigen::Vector2d pixel = *camera.Project(point);
  const Result<Eigen::Vector3d> from_model = TriangulateStripePixel(camera, laser, pixel);
  ASSERT_TRUE(from_model.ok()) << from_model.error().message();
  EXPECT_MATRIX_NEAR(*from_model, point, 1e-9);

  // With a 3x4 matrix in a world frame (eqs. 1-2 with eq. 3).
  const Eigen::Matrix3d k = CameraModel{640, 480, 1200.0, 1200.0, 319.5, 239.5, {}}.IntrinsicMatrix();
  const Rigid3 camera_from_world(RotationFromRollPitchYaw(0.1, 0.2, -0.3), Eigen::Vector3d(0.2, 0.1, 0.5));
  const ProjectionMatrix projection = ProjectionMatrix::FromCamera(k, camera_from_world);
  const Plane laser_in_world = TransformPlane(camera_from_world.Inverse(), laser);
  const Eigen::Vector3d point_in_world = camera_from_world.Inverse() * point;
  const Result<Eigen::Vector3d> from_matrix =
      TriangulateStripePixel(projection, laser_in_world, *projection.Project(point_in_world));
  ASSERT_TRUE(from_matrix.ok()) << from_matrix.error().message();
  EXPECT_MATRIX_NEAR(*from_matrix, point_in_world, 1e-9);

  // A ray in the plane itself: the camera centre on the laser plane.
  const Plane through_centre = *Plane::FromPointAndNormal({0, 0, 0}, {1, 0, 0});
  EXPECT_FALSE(TriangulateStripePixel(camera, through_centre, Eigen::Vector2d(319.5, 100.0)).ok());
  EXPECT_FALSE(
      TriangulateStripePixel(ProjectionMatrix::FromCamera(k, Rigid3::Identity()), through_centre, {319.5, 100.0}).ok());
}

}  // namespace
}  // namespace presight::calib
