// `presight calibrate camera | stereo | hand-eye` as a user runs them: on OpenCV's sample chessboard
// images, on pose files, and with the mistakes people make.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "presight/calib/calibration_io.h"
#include "presight/calib/chessboard.h"
#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"
#include "run_command.h"

namespace presight::testing {
namespace {

std::string Quoted(const std::string& s) {
  return "'" + s + "'";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Eigen::Matrix4d MatrixFromJson(const nlohmann::json& rows) {
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) m(i, j) = rows.at(i).at(j).get<double>();
  }
  return m;
}

const Rigid3 kGripperFromCamera(RotationFromRollPitchYaw(0.1, -0.2, 1.4), Eigen::Vector3d(0.03, -0.05, 0.12));
const Rigid3 kBaseFromTarget(RotationFromRollPitchYaw(3.0, 0.1, -0.4), Eigen::Vector3d(0.6, 0.2, -0.3));

// Poses of a camera on the gripper seeing a board 0.5 m away, tilted up to 35 deg; robot poses with noise.
void WriteHandEyePoses(const std::string& robot_path, const std::string& camera_path, int count) {
  std::mt19937_64 rng(kTestSeed);
  std::uniform_real_distribution<double> angle(-DegToRad(35.0), DegToRad(35.0));
  std::uniform_real_distribution<double> offset(-0.08, 0.08);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Rigid3> robot;
  std::vector<Rigid3> camera;
  for (int i = 0; i < count; ++i) {
    const Rigid3 camera_from_target(RotationFromRollPitchYaw(angle(rng), angle(rng), angle(rng)),
                                    Eigen::Vector3d(offset(rng), offset(rng), 0.5 + offset(rng)));
    const Rigid3 error(RotationExp(DegToRad(0.02) * Eigen::Vector3d(noise(rng), noise(rng), noise(rng))),
                       0.0002 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    robot.push_back(kBaseFromTarget * camera_from_target.Inverse() * kGripperFromCamera.Inverse() * error);
    camera.push_back(camera_from_target);
  }
  ASSERT_TRUE(calib::WritePoseListFile(robot_path, robot, "base_from_gripper").ok());
  ASSERT_TRUE(calib::WritePoseListFile(camera_path, camera, "camera_from_target").ok());
}

TEST(CalibrateCli, CameraOnSampleImagesPrintsTheCalibration) {
  const std::string out = TempDir() + "/cam.yaml";
  const CommandOutput r = RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/left0*.jpg")) +
                                      " --board 9x6 --square 0.025 --out " + out + " --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // Nine of the thirteen views, left02 (1.2 px) among them: a little above the 0.39 px of all thirteen.
  EXPECT_LT(j["rms_px"].get<double>(), 0.5);
  ASSERT_EQ(j["per_view_px"].size(), 9u);  // left01 .. left09
  EXPECT_NEAR(j["fx"].get<double>(), 535.9, 0.02 * 535.9);
  EXPECT_NEAR(j["fy"].get<double>(), 535.9, 0.02 * 535.9);
  EXPECT_NEAR(j["cx"].get<double>(), 342.3, 8.0);
  EXPECT_NEAR(j["cy"].get<double>(), 235.6, 8.0);
  EXPECT_EQ(j["distortion"].size(), 5u);
  EXPECT_EQ(j["image_width"].get<int>(), 640);
  ASSERT_EQ(j["outliers"].size(), 1u);
  EXPECT_NE(j["outliers"][0].get<std::string>().find("left02.jpg"), std::string::npos);
  EXPECT_TRUE(j["coverage"].contains("corners_per_cell"));
  EXPECT_GT(j["coverage"]["max_tilt_deg"].get<double>(), 20.0);
  // The file is OpenCV's format, and it reads back as the camera printed.
  const std::string text = Slurp(out);
  EXPECT_EQ(text.rfind("%YAML:1.0", 0), 0u) << text;
  EXPECT_NE(text.find("camera_matrix: !!opencv-matrix"), std::string::npos) << text;
  const auto camera = calib::ReadCameraModelFile(out);
  ASSERT_TRUE(camera.ok()) << camera.error().message();
  EXPECT_DOUBLE_EQ(camera->fx, j["fx"].get<double>());

  const CommandOutput text_run =
      RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/left0*.jpg")));
  ASSERT_EQ(text_run.exit_status, 0) << text_run.err;
  EXPECT_NE(text_run.out.find("outlier views"), std::string::npos) << text_run.out;
}

TEST(CalibrateCli, StereoOnSamplePairsWritesARig) {
  const std::string out = TempDir() + "/rig.yaml";
  const CommandOutput r = RunPresight("calibrate stereo --left " + Quoted(DataPath("stereo_chessboard/left0?.jpg")) +
                                      " --right " + Quoted(DataPath("stereo_chessboard/right0?.jpg")) +
                                      " --board 9x6 --square 0.025 --out " + out + " --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["rectified_row_error_px"].get<double>(), 1.5);
  EXPECT_LT(j["rms_px"].get<double>(), 1.0);
  EXPECT_GT(j["baseline_m"].get<double>(), 0.03);
  EXPECT_LT(j["baseline_m"].get<double>(), 0.15);
  for (const char* side : {"left", "right"}) {
    for (const char* key : {"fx", "fy", "cx", "cy", "distortion"}) EXPECT_TRUE(j[side].contains(key)) << side << key;
  }
  const auto rig = calib::ReadRigFile(out);
  ASSERT_TRUE(rig.ok()) << rig.error().message();
  EXPECT_TRUE(rig->rectification.has_value());
  EXPECT_NEAR(rig->right_from_left.translation().norm(), j["baseline_m"].get<double>(), 1e-12);
}

TEST(CalibrateCli, HandEyeFromPoseFiles) {
  const std::string dir = TempDir();
  WriteHandEyePoses(dir + "/robot.txt", dir + "/camera.txt", 12);
  for (const std::string mode : {"ax=xb", "ax=zb"}) {
    const CommandOutput r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot.txt --camera-poses " + dir +
                                        "/camera.txt --mode " + mode + " --json");
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const auto x = Rigid3::FromMatrix(MatrixFromJson(j["gripper_from_camera"]));
    ASSERT_TRUE(x.ok()) << x.error().message();
    EXPECT_LT(RadToDeg(RotationDistance(*x, kGripperFromCamera)), 0.1) << mode;
    EXPECT_LT(TranslationDistance(*x, kGripperFromCamera), 0.001) << mode;
    EXPECT_LT(j["rotation_residual_deg"].get<double>(), 0.1);
    EXPECT_LT(j["translation_residual_m"].get<double>(), 0.002);
    EXPECT_EQ(j["per_pose"].size(), 12u);
    EXPECT_EQ(j.contains("base_from_target"), mode == "ax=zb");
    if (mode == "ax=zb") {
      const auto z = Rigid3::FromMatrix(MatrixFromJson(j["base_from_target"]));
      ASSERT_TRUE(z.ok());
      EXPECT_LT(TranslationDistance(*z, kBaseFromTarget), 0.001);
      EXPECT_EQ(j["methods"].size(), 2u);
    } else {
      EXPECT_EQ(j["methods"].size(), 5u);
    }
  }
}

TEST(CalibrateCli, HandEyeFromBoardImages) {
  // The camera poses come from the sample images (solvePnP with the camera calibrated first); the robot
  // poses are made to fit a known gripper_from_camera exactly.
  const std::string dir = TempDir();
  const CommandOutput cam = RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/left*.jpg")) +
                                        " --out " + dir + "/cam.yaml --json");
  ASSERT_EQ(cam.exit_status, 0) << cam.err;
  const auto camera = calib::ReadCameraModelFile(dir + "/cam.yaml");
  ASSERT_TRUE(camera.ok());
  const std::vector<std::string> images = {"left01.jpg", "left03.jpg", "left04.jpg",
                                           "left05.jpg", "left06.jpg", "left07.jpg"};
  const calib::BoardSpec board{9, 6, 0.025};
  std::vector<Rigid3> robot;
  const std::string image_dir = dir + "/images";
  std::filesystem::create_directory(image_dir);
  for (const std::string& name : images) {
    const std::string source = DataPath("stereo_chessboard/" + name);
    std::filesystem::create_symlink(source, image_dir + "/" + name);
    const auto detections = calib::DetectChessboardInImages({source}, board);
    ASSERT_TRUE(detections.ok() && detections->found.size() == 1u) << name;
    const auto camera_from_target = calib::EstimateBoardPose(detections->found[0].corners_px, board, *camera);
    ASSERT_TRUE(camera_from_target.ok());
    robot.push_back(kBaseFromTarget * camera_from_target->Inverse() * kGripperFromCamera.Inverse());
  }
  ASSERT_TRUE(calib::WritePoseListFile(dir + "/robot.txt", robot).ok());
  const CommandOutput r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot.txt --images " +
                                      Quoted(image_dir + "/left*.jpg") + " --intrinsics " + dir +
                                      "/cam.yaml --board 9x6 --square 0.025 --mode ax=zb --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto x = Rigid3::FromMatrix(MatrixFromJson(j["gripper_from_camera"]));
  ASSERT_TRUE(x.ok());
  // The reprojection cost compares undistorted corners, solvePnP distorted ones: the optima differ a little.
  EXPECT_LT(RadToDeg(RotationDistance(*x, kGripperFromCamera)), 0.05);
  EXPECT_LT(TranslationDistance(*x, kGripperFromCamera), 0.0005);
  EXPECT_LT(j["reprojection_rms_px"].get<double>(), 0.5);
  EXPECT_EQ(j["per_pose"][0]["pose"].get<std::string>(), image_dir + "/left01.jpg");
}

TEST(CalibrateCli, BadInputGetsAClearMessage) {
  const std::string dir = TempDir();
  // No such folder, no matching files.
  CommandOutput r = RunPresight("calibrate camera --images '/nonexistent/left*.jpg'");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--images: no such folder '/nonexistent'"), std::string::npos) << r.err;
  r = RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/nothing*.png")));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--images: no files match"), std::string::npos) << r.err;
  // Boards not found: the images are named.
  r = RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/left1?.jpg")) + " --board 7x7");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("the board 7x7 was found in 0 of 4 images (needs 3)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("left14.jpg"), std::string::npos) << r.err;
  // A malformed board size is a usage error.
  r = RunPresight("calibrate camera --images " + Quoted(DataPath("stereo_chessboard/left1?.jpg")) + " --board 9-6");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--board: board size '9-6' is not WxH (e.g. 9x6)"), std::string::npos) << r.err;

  // Pose files: a short line, a matrix that is not rigid, too few poses, a bad mode.
  WriteHandEyePoses(dir + "/robot.txt", dir + "/camera.txt", 6);
  {
    std::ofstream bad(dir + "/short.txt");
    bad << "# robot poses\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0\n";
  }
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/short.txt --camera-poses " + dir + "/camera.txt");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find(dir + "/short.txt:3: expected 16 numbers (a row-major 4x4 matrix), got 12"), std::string::npos)
      << r.err;
  {
    std::ofstream bad(dir + "/scaled.txt");
    bad << "1 0 0 0 0 1 0 0 0 0 2 0 0 0 0 1\n";
  }
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/scaled.txt --camera-poses " + dir + "/camera.txt");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find(dir + "/scaled.txt:1: not a rigid transform"), std::string::npos) << r.err;
  {
    std::ofstream two_robot(dir + "/robot2.txt");
    std::ofstream two_camera(dir + "/camera2.txt");
    std::ifstream robot(dir + "/robot.txt");
    std::ifstream camera(dir + "/camera.txt");
    std::string line;
    for (int i = 0; i < 3 && std::getline(robot, line); ++i) two_robot << line << "\n";
    for (int i = 0; i < 3 && std::getline(camera, line); ++i) two_camera << line << "\n";
  }
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot2.txt --camera-poses " + dir + "/camera2.txt");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("needs at least 3 poses, got 2: add poses rotated"), std::string::npos) << r.err;
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot.txt --camera-poses " + dir + "/camera2.txt");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("6 robot poses"), std::string::npos) << r.err;
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot.txt --camera-poses " + dir +
                  "/camera.txt --mode ax=yb");
  EXPECT_EQ(r.exit_status, 2);
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/missing.txt --camera-poses " + dir + "/camera.txt");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--robot-poses: cannot read '" + dir + "/missing.txt': no such file"), std::string::npos)
      << r.err;
  // Neither camera poses nor images.
  r = RunPresight("calibrate hand-eye --robot-poses " + dir + "/robot.txt");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--camera-poses"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace presight::testing
