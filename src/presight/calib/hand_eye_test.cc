#include "presight/calib/hand_eye.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

// A camera on the gripper looking at a board fixed in the robot's world, seen from `count` poses with
// the board about 0.5 m in front, tilted up to 35 deg about varied axes.
struct Scene {
  Rigid3 gripper_from_camera{RotationFromRollPitchYaw(0.1, -0.2, 1.4), Eigen::Vector3d(0.03, -0.05, 0.12)};
  Rigid3 base_from_target{RotationFromRollPitchYaw(3.0, 0.1, -0.4), Eigen::Vector3d(0.6, 0.2, -0.3)};
  std::vector<Rigid3> base_from_gripper;
  std::vector<Rigid3> camera_from_target;
};

Scene MakeScene(int count, double robot_rotation_noise_deg, double robot_translation_noise_m,
                double camera_rotation_noise_deg, double camera_translation_noise_m) {
  Scene scene;
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> angle(-DegToRad(35.0), DegToRad(35.0));
  std::uniform_real_distribution<double> offset(-0.08, 0.08);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto noise = [&](double rotation_deg, double translation_m) {
    const Eigen::Vector3d w(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d t(unit(rng), unit(rng), unit(rng));
    return Rigid3(RotationExp(DegToRad(rotation_deg) * w), translation_m * t);
  };
  for (int i = 0; i < count; ++i) {
    const Rigid3 camera_from_target(RotationFromRollPitchYaw(angle(rng), angle(rng), angle(rng)),
                                    Eigen::Vector3d(offset(rng) - 0.1, offset(rng) - 0.07, 0.5 + offset(rng)));
    const Rigid3 base_from_gripper =
        scene.base_from_target * camera_from_target.Inverse() * scene.gripper_from_camera.Inverse();
    scene.base_from_gripper.push_back(base_from_gripper * noise(robot_rotation_noise_deg, robot_translation_noise_m));
    scene.camera_from_target.push_back(noise(camera_rotation_noise_deg, camera_translation_noise_m) *
                                       camera_from_target);
  }
  return scene;
}

TEST(HandEye, AxEqualsXbRecoversTheCameraFromNoisyPoses) {
  const Scene scene = MakeScene(15, 0.03, 0.0003, 0.03, 0.0005);
  const auto result = CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target);
  ASSERT_TRUE(result.ok()) << result.error().message();
  EXPECT_LT(RadToDeg(RotationDistance(result->gripper_from_camera, scene.gripper_from_camera)), 0.1);
  EXPECT_LT(TranslationDistance(result->gripper_from_camera, scene.gripper_from_camera), 0.001);
  EXPECT_LT(TranslationDistance(result->base_from_target, scene.base_from_target), 0.002);
  ASSERT_EQ(result->methods.size(), 5u);
  for (const HandEyeMethodResult& m : result->methods) {
    EXPECT_TRUE(m.solved) << HandEyeMethodName(m.method) << ": " << m.error;
    // Refinement never makes a closed form worse.
    EXPECT_LE(m.rotation_residual_deg + 1e3 * m.translation_residual_m,
              m.initial_rotation_residual_deg + 1e3 * m.initial_translation_residual_m + 1e-6)
        << HandEyeMethodName(m.method);
  }
  EXPECT_TRUE(result->rejected.empty());
  ASSERT_EQ(result->per_pose.size(), 15u);
  // The residuals reflect the noise: a few hundredths of a degree, below a couple of millimetres.
  EXPECT_GT(result->rotation_residual_deg, 0.005);
  EXPECT_LT(result->rotation_residual_deg, 0.2);
  EXPECT_LT(result->translation_residual_m, 0.003);
}

TEST(HandEye, ExactPosesGiveTheExactSolution) {
  const Scene scene = MakeScene(6, 0.0, 0.0, 0.0, 0.0);
  for (const bool robot_world : {false, true}) {
    const auto result = robot_world ? CalibrateRobotWorldHandEye(scene.base_from_gripper, scene.camera_from_target)
                                    : CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target);
    ASSERT_TRUE(result.ok()) << result.error().message();
    EXPECT_LT(RotationDistance(result->gripper_from_camera, scene.gripper_from_camera), 1e-7);
    EXPECT_LT(TranslationDistance(result->gripper_from_camera, scene.gripper_from_camera), 1e-7);
    EXPECT_LT(TranslationDistance(result->base_from_target, scene.base_from_target), 1e-7);
    EXPECT_TRUE(result->rejected.empty());
  }
}

TEST(HandEye, AxEqualsZbRecoversCameraAndTarget) {
  const Scene scene = MakeScene(15, 0.03, 0.0003, 0.03, 0.0005);
  const auto result = CalibrateRobotWorldHandEye(scene.base_from_gripper, scene.camera_from_target);
  ASSERT_TRUE(result.ok()) << result.error().message();
  ASSERT_EQ(result->methods.size(), 2u);
  EXPECT_EQ(HandEyeMethodName(result->methods[0].method), "shah");
  EXPECT_EQ(HandEyeMethodName(result->methods[1].method), "li");
  EXPECT_LT(RadToDeg(RotationDistance(result->gripper_from_camera, scene.gripper_from_camera)), 0.1);
  EXPECT_LT(TranslationDistance(result->gripper_from_camera, scene.gripper_from_camera), 0.001);
  EXPECT_LT(RadToDeg(RotationDistance(result->base_from_target, scene.base_from_target)), 0.1);
  EXPECT_LT(TranslationDistance(result->base_from_target, scene.base_from_target), 0.001);
}

TEST(HandEye, RejectsAndNamesAnOutlierPose) {
  Scene scene = MakeScene(12, 0.03, 0.0003, 0.03, 0.0005);
  // Pose 5 was recorded with the wrong robot position: 4 deg and 3 cm off.
  scene.base_from_gripper[4] =
      scene.base_from_gripper[4] * Rigid3(RotationExp(Eigen::Vector3d(0.0, DegToRad(4.0), 0.0)), {0.03, 0.0, 0.0});
  std::vector<std::string> names;
  for (int i = 1; i <= 12; ++i) names.push_back("line " + std::to_string(i + 1));
  for (const bool robot_world : {false, true}) {
    const auto result = robot_world
                            ? CalibrateRobotWorldHandEye(scene.base_from_gripper, scene.camera_from_target, {}, names)
                            : CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target, {}, names);
    ASSERT_TRUE(result.ok()) << result.error().message();
    EXPECT_EQ(result->rejected, (std::vector<int>{4}));
    EXPECT_EQ(result->rejected_names, (std::vector<std::string>{"line 6"}));
    EXPECT_GT(result->per_pose[4].rotation_residual_deg, 2.0);
    EXPECT_LT(RadToDeg(RotationDistance(result->gripper_from_camera, scene.gripper_from_camera)), 0.1);
    EXPECT_LT(TranslationDistance(result->gripper_from_camera, scene.gripper_from_camera), 0.001);
  }
  // Without rejection the outlier pulls the solution away.
  HandEyeOptions keep;
  keep.reject_outliers = false;
  const auto kept = CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target, keep);
  ASSERT_TRUE(kept.ok());
  EXPECT_TRUE(kept->rejected.empty());
  EXPECT_GT(TranslationDistance(kept->gripper_from_camera, scene.gripper_from_camera), 0.001);
}

TEST(HandEye, RefusesTooFewPoses) {
  const Scene scene = MakeScene(2, 0.0, 0.0, 0.0, 0.0);
  const auto result = CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().message(),
            "hand-eye calibration needs at least 3 poses, got 2: add poses rotated about at least two different axes "
            "by > 10 deg");
}

TEST(HandEye, RefusesRotationsAboutOneAxis) {
  const Scene truth;
  std::vector<Rigid3> base_from_gripper;
  std::vector<Rigid3> camera_from_target;
  for (int i = 0; i < 6; ++i) {
    // The gripper turns about base z only (and moves): the screw axes are all parallel.
    const Rigid3 g(RotationExp(Eigen::Vector3d(0.0, 0.0, DegToRad(15.0 * i))), Eigen::Vector3d(0.4, 0.01 * i, 0.3));
    base_from_gripper.push_back(g);
    camera_from_target.push_back((g * truth.gripper_from_camera).Inverse() * truth.base_from_target);
  }
  const auto result = CalibrateHandEye(base_from_gripper, camera_from_target);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message().find("add poses rotated about a different axis by > 10 deg"), std::string::npos)
      << result.error().message();
  const auto robot_world = CalibrateRobotWorldHandEye(base_from_gripper, camera_from_target);
  ASSERT_FALSE(robot_world.ok());
}

TEST(HandEye, RefusesRotationsTooSmall) {
  const Scene truth;
  std::vector<Rigid3> base_from_gripper;
  std::vector<Rigid3> camera_from_target;
  for (int i = 0; i < 5; ++i) {
    const Rigid3 g(RotationFromRollPitchYaw(DegToRad(1.0 * i), DegToRad(-0.5 * i), 0.0),
                   Eigen::Vector3d(0.4 + 0.05 * i, 0.0, 0.3));
    base_from_gripper.push_back(g);
    camera_from_target.push_back((g * truth.gripper_from_camera).Inverse() * truth.base_from_target);
  }
  const auto result = CalibrateHandEye(base_from_gripper, camera_from_target);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message().find("add poses rotated by > 10 deg about two different axes"), std::string::npos)
      << result.error().message();
}

TEST(HandEye, MismatchedCountsAreRefused) {
  const Scene scene = MakeScene(5, 0.0, 0.0, 0.0, 0.0);
  std::vector<Rigid3> camera = scene.camera_from_target;
  camera.pop_back();
  const auto result = CalibrateHandEye(scene.base_from_gripper, camera);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().message(), "5 robot poses and 4 camera poses: they must pair up");
}

TEST(HandEye, ReprojectionCostUsesTheBoardCorners) {
  const Scene scene = MakeScene(10, 0.0, 0.0, 0.0, 0.0);
  HandEyeBoardObservations board;
  board.camera.width = 640;
  board.camera.height = 480;
  board.camera.fx = board.camera.fy = 530.0;
  board.camera.cx = 320.0;
  board.camera.cy = 240.0;
  board.camera.distortion.k1 = -0.25;
  board.camera.distortion.k2 = 0.05;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) board.corners_in_target.emplace_back(0.025 * i, 0.025 * j, 0.0);
  }
  std::mt19937_64 rng(testing::kTestSeed);
  std::normal_distribution<double> pixel_noise(0.0, 0.2);
  // Exact robot poses; the corners carry 0.2 px of noise.
  for (const Rigid3& camera_from_target : scene.camera_from_target) {
    std::vector<Eigen::Vector2d> corners;
    for (const Eigen::Vector3d& p : board.corners_in_target) {
      const std::optional<Eigen::Vector2d> pixel = board.camera.Project(camera_from_target * p);
      ASSERT_TRUE(pixel.has_value());
      corners.push_back(*pixel + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)));
    }
    board.corners_px.push_back(corners);
  }
  const auto result = CalibrateHandEye(scene.base_from_gripper, scene.camera_from_target, {}, {}, &board);
  ASSERT_TRUE(result.ok()) << result.error().message();
  EXPECT_LT(RadToDeg(RotationDistance(result->gripper_from_camera, scene.gripper_from_camera)), 0.1);
  EXPECT_LT(TranslationDistance(result->gripper_from_camera, scene.gripper_from_camera), 0.001);
  // Exact robot poses: what is left is the corner noise, 0.2 px per axis, sqrt(2) 0.2 px in the image.
  EXPECT_NEAR(result->reprojection_rms_px, 0.2 * std::sqrt(2.0), 0.03);
  // The camera poses handed in play no part in the reprojection cost: corrupting them changes nothing.
  std::vector<Rigid3> wrong = scene.camera_from_target;
  for (Rigid3& pose : wrong) pose = Rigid3::Translation({0.001, 0.0, 0.0}) * pose;
  const auto same = CalibrateHandEye(scene.base_from_gripper, wrong, {}, {}, &board);
  ASSERT_TRUE(same.ok()) << same.error().message();
  EXPECT_LT(TranslationDistance(same->gripper_from_camera, result->gripper_from_camera), 1e-6);
}

}  // namespace
}  // namespace presight::calib
