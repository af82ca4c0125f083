#include "presight/calib/calibration_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

CameraModel SampleCamera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 535.91573396163199;
  c.fy = 535.0123;
  c.cx = 342.28315473308373;
  c.cy = 235.57082909788173;
  c.distortion.k1 = -0.26637260909660682;
  c.distortion.k2 = -0.038588898922304653;
  c.distortion.p1 = 1.7831947042852964e-03;
  c.distortion.p2 = -2.8122100441115472e-04;
  c.distortion.k3 = 0.23839153080878486;
  return c;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(OpenCvCameraFile, ReadsOpenCvsSampleCalibration) {
  const auto file = ReadOpenCvCameraFile(testing::DataPath("stereo_chessboard/left_intrinsics.yml"));
  ASSERT_TRUE(file.ok()) << file.error().message();
  EXPECT_EQ(file->camera.width, 640);
  EXPECT_EQ(file->camera.height, 480);
  EXPECT_DOUBLE_EQ(file->camera.fx, 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(file->camera.fy, 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(file->camera.cx, 3.4228315473308373e+02);
  EXPECT_DOUBLE_EQ(file->camera.cy, 2.3557082909788173e+02);
  EXPECT_DOUBLE_EQ(file->camera.distortion.k1, -2.6637260909660682e-01);
  EXPECT_DOUBLE_EQ(file->camera.distortion.k3, 2.3839153080878486e-01);
  ASSERT_TRUE(file->avg_reprojection_error_px.has_value());
  EXPECT_NEAR(*file->avg_reprojection_error_px, 0.3926, 1e-4);
  // The generic reader recognises the format.
  const auto camera = ReadCameraModelFile(testing::DataPath("stereo_chessboard/left_intrinsics.yml"));
  ASSERT_TRUE(camera.ok()) << camera.error().message();
  EXPECT_EQ(*camera, file->camera);
}

TEST(OpenCvCameraFile, StereoSampleHasNoSingleCameraKeys) {
  // intrinsics.yml holds M1, D1, M2, D2 (OpenCV's stereo sample), not a single camera: the error names the key.
  const std::string path = testing::DataPath("stereo_chessboard/intrinsics.yml");
  const auto file = ReadOpenCvCameraFile(path);
  ASSERT_FALSE(file.ok());
  EXPECT_NE(file.error().message().find(path), std::string::npos) << file.error().message();
  EXPECT_NE(file.error().message().find("image_width"), std::string::npos) << file.error().message();
}

TEST(OpenCvCameraFile, RoundTripsAndOpenCvReadsIt) {
  const std::string path = testing::TempDir() + "/cam.yaml";
  const OpenCvCameraFile written{SampleCamera(), 0.39};
  ASSERT_TRUE(WriteOpenCvCameraFile(path, written).ok());
  const auto read = ReadOpenCvCameraFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->camera, written.camera);
  EXPECT_EQ(read->avg_reprojection_error_px, 0.39);
  // OpenCV itself reads the keys its samples use.
  cv::FileStorage fs(path, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k;
  cv::Mat d;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
  EXPECT_DOUBLE_EQ(k.at<double>(0, 0), written.camera.fx);
  EXPECT_DOUBLE_EQ(k.at<double>(1, 2), written.camera.cy);
  EXPECT_EQ(d.total(), 5u);
  EXPECT_DOUBLE_EQ(d.at<double>(4), written.camera.distortion.k3);
  // A rational model keeps all eight coefficients.
  OpenCvCameraFile rational = written;
  rational.camera.distortion.k4 = 0.01;
  ASSERT_TRUE(WriteOpenCvCameraFile(path, rational).ok());
  EXPECT_EQ(ReadOpenCvCameraFile(path)->camera, rational.camera);
}

TEST(OpenCvCameraFile, ErrorsNameFileLineAndKey) {
  const std::string path = testing::TempDir() + "/bad.yml";
  WriteText(path,
            "%YAML:1.0\n"
            "image_width: 640\n"
            "image_height: 480\n"
            "camera_matrix: !!opencv-matrix\n"
            "   rows: 3\n"
            "   cols: 3\n"
            "   dt: d\n"
            "   data: [ 500., 0., 320., 0., 500., 240., 0., 0. ]\n"
            "distortion_coefficients: !!opencv-matrix\n"
            "   rows: 5\n"
            "   cols: 1\n"
            "   dt: d\n"
            "   data: [ 0., 0., 0., 0., 0. ]\n");
  const auto file = ReadOpenCvCameraFile(path);
  ASSERT_FALSE(file.ok());
  EXPECT_EQ(file.error().message(), path + ":4: key 'camera_matrix': a 3x3 matrix needs 9 values in data, got 8");
  const auto missing = ReadOpenCvCameraFile(testing::TempDir() + "/none.yml");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);
}

TEST(CameraInfoFile, RoundTripsWithRectificationAndProjection) {
  const std::string path = testing::TempDir() + "/camera_info.yaml";
  CameraInfoFile info = MakeCameraInfo(SampleCamera(), "left");
  EXPECT_MATRIX_NEAR(info.projection.leftCols<3>(), SampleCamera().IntrinsicMatrix(), 0.0);
  info.rectification = RotationFromRollPitchYaw(0.01, -0.02, 0.003).toRotationMatrix();
  info.projection(0, 3) = -37.5;
  ASSERT_TRUE(WriteCameraInfoFile(path, info).ok());
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("distortion_model: plumb_bob"), std::string::npos) << text;
  EXPECT_NE(text.find("camera_name: left"), std::string::npos) << text;
  const auto read = ReadCameraInfoFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->camera_name, "left");
  EXPECT_EQ(read->camera, info.camera);
  EXPECT_MATRIX_NEAR(read->rectification, info.rectification, 0.0);
  EXPECT_MATRIX_NEAR(read->projection, info.projection, 0.0);
  EXPECT_EQ(*ReadCameraModelFile(path), info.camera);
}

TEST(CameraInfoFile, UnknownDistortionModelNamesTheKey) {
  const std::string path = testing::TempDir() + "/ci.yaml";
  WriteText(path,
            "image_width: 640\n"
            "image_height: 480\n"
            "camera_name: c\n"
            "camera_matrix:\n"
            "  rows: 3\n"
            "  cols: 3\n"
            "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
            "distortion_model: equidistant\n"
            "distortion_coefficients:\n"
            "  rows: 1\n"
            "  cols: 4\n"
            "  data: [0, 0, 0, 0]\n");
  const auto read = ReadCameraInfoFile(path);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().message(), path +
                                        ":8: key 'distortion_model': distortion_model 'equidistant' is not "
                                        "supported (plumb_bob or rational_polynomial)");
}

RigFile SampleRig() {
  RigFile rig;
  rig.left = SampleCamera();
  rig.right = SampleCamera();
  rig.right.cx = 334.5;
  rig.right.distortion.k1 = -0.169;
  rig.right_from_left = Rigid3(RotationFromRollPitchYaw(0.002, 0.01, -0.004), Eigen::Vector3d(-0.0666, 0.0012, 0.0003));
  return rig;
}

TEST(RigFile, RoundTripsEveryPart) {
  const std::string path = testing::TempDir() + "/rig.yaml";
  RigFile rig = SampleRig();
  ASSERT_TRUE(WriteRigFile(path, rig).ok());
  auto read = ReadRigFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->left, rig.left);
  EXPECT_EQ(read->right, rig.right);
  EXPECT_LT(RotationDistance(read->right_from_left, rig.right_from_left), 1e-12);
  EXPECT_MATRIX_NEAR(read->right_from_left.translation(), rig.right_from_left.translation(), 1e-15);
  EXPECT_FALSE(read->rectification.has_value());
  EXPECT_FALSE(read->laser_plane_in_left.has_value());
  EXPECT_FALSE(read->gripper_from_camera.has_value());

  rig.rms_px = 0.41;
  rig.rectification = RectifyStereo(rig.left, rig.right, rig.right_from_left);
  rig.laser_plane_in_left = Eigen::Vector4d(0.0, 0.8, 0.6, -0.3);
  rig.gripper_from_camera = Rigid3(RotationFromRollPitchYaw(0.1, 0.2, 0.3), Eigen::Vector3d(0.01, 0.02, 0.1));
  ASSERT_TRUE(WriteRigFile(path, rig).ok());
  read = ReadRigFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->rms_px, 0.41);
  ASSERT_TRUE(read->rectification.has_value());
  EXPECT_MATRIX_NEAR(read->rectification->left_rectified_from_left, rig.rectification->left_rectified_from_left, 0.0);
  EXPECT_MATRIX_NEAR(read->rectification->right_projection, rig.rectification->right_projection, 0.0);
  EXPECT_MATRIX_NEAR(read->rectification->disparity_to_depth, rig.rectification->disparity_to_depth, 0.0);
  EXPECT_MATRIX_NEAR(*read->laser_plane_in_left, *rig.laser_plane_in_left, 0.0);
  ASSERT_TRUE(read->gripper_from_camera.has_value());
  EXPECT_LT(RotationDistance(*read->gripper_from_camera, *rig.gripper_from_camera), 1e-12);
  EXPECT_EQ(*ReadCameraModelFile(path), rig.left);
}

TEST(RigFile, ErrorsNameFileLineAndKey) {
  const std::string dir = testing::TempDir();
  const std::string good = dir + "/rig.yaml";
  ASSERT_TRUE(WriteRigFile(good, SampleRig()).ok());
  std::ifstream in(good);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  // A number that is not one.
  std::string bad = text;
  bad.replace(bad.find("  fx: "), bad.find('\n', bad.find("  fx: ")) - bad.find("  fx: "), "  fx: fast");
  WriteText(dir + "/fx.yaml", bad);
  auto read = ReadRigFile(dir + "/fx.yaml");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().message(), dir + "/fx.yaml:7: key 'left.fx': expected a finite number, got 'fast'");

  // A rotation that is not one.
  bad = text;
  const std::size_t rotation = bad.find("  rotation: [") + 13;
  bad.insert(rotation, "2");
  WriteText(dir + "/rot.yaml", bad);
  read = ReadRigFile(dir + "/rot.yaml");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().message().find(dir + "/rot.yaml:"), std::string::npos) << read.error().message();
  EXPECT_NE(read.error().message().find("key 'right_from_left.rotation': not a rotation matrix"), std::string::npos)
      << read.error().message();

  // A misspelt key.
  WriteText(dir + "/key.yaml", text + "laser_plane: [0, 0, 1, -1]\n");
  read = ReadRigFile(dir + "/key.yaml");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().message().find("laser_plane"), std::string::npos) << read.error().message();

  // A missing camera.
  WriteText(dir + "/right.yaml", text.substr(0, text.find("right:")));
  read = ReadRigFile(dir + "/right.yaml");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().message().find("right"), std::string::npos) << read.error().message();
}

TEST(PoseListFile, RoundTripsAndSkipsComments) {
  const std::string path = testing::TempDir() + "/poses.txt";
  const std::vector<Rigid3> poses = {Rigid3::Identity(),
                                     Rigid3(RotationFromRollPitchYaw(0.4, -0.3, 2.0), Eigen::Vector3d(0.5, -0.2, 0.1))};
  ASSERT_TRUE(WritePoseListFile(path, poses, "base_from_gripper").ok());
  const auto read = ReadPoseListFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  ASSERT_EQ(read->poses.size(), 2u);
  EXPECT_EQ(read->lines, (std::vector<int>{2, 3}));
  EXPECT_MATRIX_NEAR(read->poses[1].ToMatrix(), poses[1].ToMatrix(), 1e-15);
}

TEST(PoseListFile, ErrorsNameFileAndLine) {
  const std::string dir = testing::TempDir();
  WriteText(dir + "/short.txt", "# header\n\n1 0 0 0  0 1 0 0  0 0 1 0\n");
  auto read = ReadPoseListFile(dir + "/short.txt");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().message(), dir + "/short.txt:3: expected 16 numbers (a row-major 4x4 matrix), got 12");
  WriteText(dir + "/word.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 x 0 0 1 0 0 0 0 1 0 0 0 0 1 # two\n");
  read = ReadPoseListFile(dir + "/word.txt");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().message(), dir + "/word.txt:2: value 3 'x' is not a number");
  WriteText(dir + "/scaled.txt", "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  read = ReadPoseListFile(dir + "/scaled.txt");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().message().find(dir + "/scaled.txt:1: not a rigid transform: "), std::string::npos)
      << read.error().message();
  EXPECT_EQ(ReadPoseListFile(dir + "/none.txt").error().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace presight::calib
