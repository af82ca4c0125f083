#include "presight/calib/recalibration.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

// A stereo head on the flange of an arm, the site (world) frame placed arbitrarily relative to the base.
struct MountedHead {
  Eigen::Matrix3d k_left;
  Eigen::Matrix3d k_right;
  Rigid3 flange_from_left;
  Rigid3 flange_from_right;
  Rigid3 base_from_world;
  Rigid3 base_from_flange_reference;
  Rigid3 base_from_flange_new;

  // The true matrix of a camera with intrinsics k mounted at flange_from_camera when the flange is at
  // base_from_flange.
  ProjectionMatrix Camera(const Eigen::Matrix3d& k, const Rigid3& flange_from_camera,
                          const Rigid3& base_from_flange) const {
    const Rigid3 camera_from_world = flange_from_camera.Inverse() * base_from_flange.Inverse() * base_from_world;
    return ProjectionMatrix::FromCamera(k, camera_from_world);
  }
};

MountedHead MakeMountedHead() {
  MountedHead s;
  s.k_left << 1200.0, 0.0, 320.0, 0.0, 1198.0, 241.0, 0.0, 0.0, 1.0;
  s.k_right << 1190.0, 0.0, 317.0, 0.0, 1193.0, 236.0, 0.0, 0.0, 1.0;
  s.flange_from_left = Rigid3(RotationFromRollPitchYaw(0.02, -0.01, 0.0), Eigen::Vector3d(-0.06, 0.05, 0.08));
  s.flange_from_right = Rigid3(RotationFromRollPitchYaw(0.02, -0.045, 0.003), Eigen::Vector3d(0.06, 0.05, 0.08));
  s.base_from_world = Rigid3(RotationFromRollPitchYaw(0.0, 0.0, 0.7), Eigen::Vector3d(1.2, -0.4, -0.6));
  // The flange looking along +x of the base at both poses; the second one moved 0.3 m and turned.
  const Eigen::Quaterniond look = RotationFromRollPitchYaw(-M_PI / 2, 0.0, -M_PI / 2);
  s.base_from_flange_reference = Rigid3(look, Eigen::Vector3d(0.5, 0.1, 0.3));
  s.base_from_flange_new = Rigid3(RotationFromRollPitchYaw(0.05, 0.1, -0.2) * look, Eigen::Vector3d(0.6, -0.15, 0.45));
  return s;
}

double RelativeDifference(const ProjectionMatrix& a, const ProjectionMatrix& b) {
  return (a.matrix() - b.matrix()).norm() / b.matrix().norm();
}

// World points in front of the new head: 1.5-2.5 m along the flange's optical direction.
std::vector<Eigen::Vector3d> SitePoints(const MountedHead& s, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Rigid3 world_from_left = (s.base_from_world.Inverse() * s.base_from_flange_new * s.flange_from_left);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 40; ++i) {
    const double z = 2.0 + 0.5 * unit(rng);
    points.push_back(world_from_left * Eigen::Vector3d(0.2 * z * unit(rng), 0.15 * z * unit(rng), z));
  }
  return points;
}

TEST(Recalibration, ReproducesTheMatricesOfTheMovedCameras) {
  const MountedHead s = MakeMountedHead();
  StereoHead reference;
  reference.left = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_reference);
  reference.right = s.Camera(s.k_right, s.flange_from_right, s.base_from_flange_reference);
  // A calibration gives P only up to scale, with either sign.
  reference.right = ProjectionMatrix(-3.5 * reference.right.matrix());
  reference.flange_from_left_camera = s.flange_from_left;
  reference.flange_from_right_camera = s.flange_from_right;
  const Result<StereoHead> moved = MoveStereoHead(reference, s.base_from_flange_reference, s.base_from_flange_new);
  ASSERT_TRUE(moved.ok()) << moved.error().message();
  const ProjectionMatrix true_left = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_new);
  const ProjectionMatrix true_right = s.Camera(s.k_right, s.flange_from_right, s.base_from_flange_new);
  EXPECT_LT(RelativeDifference(moved->left, true_left), 1e-12);
  // The scale (and sign) of the reference matrix is kept.
  EXPECT_LT(RelativeDifference(moved->right, ProjectionMatrix(-3.5 * true_right.matrix())), 1e-12);
  EXPECT_LT(TranslationDistance(moved->flange_from_right_camera, s.flange_from_right), 1e-15);
}

TEST(Recalibration, NoMotionChangesNothing) {
  const MountedHead s = MakeMountedHead();
  const ProjectionMatrix camera = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_reference);
  const Result<ProjectionMatrix> same =
      MoveCamera(camera, s.flange_from_left, s.base_from_flange_reference, s.base_from_flange_reference);
  ASSERT_TRUE(same.ok());
  EXPECT_LT(RelativeDifference(*same, camera), 1e-12);
}

TEST(Recalibration, ReprojectionCheckPassesForTheTrueHandEyeAndFlagsAWrongOne) {
  const MountedHead s = MakeMountedHead();
  std::mt19937_64 rng(testing::kTestSeed);
  const std::vector<Eigen::Vector3d> points = SitePoints(s, rng);
  // What the moved left camera observes, with 0.2 px noise.
  const ProjectionMatrix truth = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_new);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<Eigen::Vector2d> observed;
  for (const Eigen::Vector3d& p : points)
    observed.push_back(*truth.Project(p) + Eigen::Vector2d(noise(rng), noise(rng)));

  const ProjectionMatrix reference = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_reference);
  const ProjectionMatrix good =
      *MoveCamera(reference, s.flange_from_left, s.base_from_flange_reference, s.base_from_flange_new);
  const Result<ReprojectionCheck> good_check = CheckReprojection(good, points, observed, 1.0);
  ASSERT_TRUE(good_check.ok()) << good_check.error().message();
  EXPECT_FALSE(good_check->drifted);
  EXPECT_LT(good_check->rms_px, 0.4);
  EXPECT_GE(good_check->max_px, good_check->rms_px);
  ASSERT_EQ(good_check->residuals_px.size(), points.size());

  // A hand-eye transform off by 2 cm and 2 degrees: the moved matrix no longer explains the points.
  const Rigid3 wrong_hand_eye =
      s.flange_from_left * Rigid3(RotationFromRollPitchYaw(DegToRad(2.0), 0.0, 0.0), Eigen::Vector3d(0.02, 0, 0));
  const ProjectionMatrix drifted =
      *MoveCamera(reference, wrong_hand_eye, s.base_from_flange_reference, s.base_from_flange_new);
  const Result<ReprojectionCheck> drifted_check = CheckReprojection(drifted, points, observed, 1.0);
  ASSERT_TRUE(drifted_check.ok());
  EXPECT_TRUE(drifted_check->drifted);
  EXPECT_GT(drifted_check->rms_px, 2.0);
  RecordProperty("good_rms_px", std::to_string(good_check->rms_px));
  RecordProperty("drifted_rms_px", std::to_string(drifted_check->rms_px));
}

TEST(Recalibration, CheckRefusesBadInput) {
  const MountedHead s = MakeMountedHead();
  const ProjectionMatrix camera = s.Camera(s.k_left, s.flange_from_left, s.base_from_flange_new);
  std::mt19937_64 rng(testing::kTestSeed);
  std::vector<Eigen::Vector3d> points = SitePoints(s, rng);
  std::vector<Eigen::Vector2d> pixels;
  for (const Eigen::Vector3d& p : points) pixels.push_back(*camera.Project(p));
  EXPECT_FALSE(CheckReprojection(camera, points, pixels, 0.0).ok());
  EXPECT_FALSE(CheckReprojection(camera, std::span(points).first(3), pixels, 1.0).ok());
  EXPECT_FALSE(CheckReprojection(camera, {}, {}, 1.0).ok());
  // A point behind the camera is named.
  const Rigid3 world_from_left = s.base_from_world.Inverse() * s.base_from_flange_new * s.flange_from_left;
  points[7] = world_from_left * Eigen::Vector3d(0.0, 0.0, -1.0);
  const Result<ReprojectionCheck> behind = CheckReprojection(camera, points, pixels, 1.0);
  ASSERT_FALSE(behind.ok());
  EXPECT_NE(behind.error().message().find("point 7 lies behind"), std::string::npos) << behind.error().message();
  // A degenerate reference matrix cannot be moved.
  EXPECT_FALSE(MoveCamera(ProjectionMatrix(ProjectionMatrix::Matrix34::Zero()), s.flange_from_left,
                          s.base_from_flange_reference, s.base_from_flange_new)
                   .ok());
}

}  // namespace
}  // namespace presight::calib
