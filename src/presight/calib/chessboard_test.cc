#include "presight/calib/chessboard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

// The sample pairs present in the shared data (there is no pair 10).
const int kPairs[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14};

std::vector<std::string> SamplePaths(const std::string& side) {
  std::vector<std::string> paths;
  for (int i : kPairs) {
    paths.push_back(testing::DataPath("stereo_chessboard/" + side + (i < 10 ? "0" : "") + std::to_string(i) + ".jpg"));
  }
  return paths;
}

bool Contains(const std::vector<std::string>& names, const std::string& needle) {
  for (const std::string& n : names) {
    if (n.find(needle) != std::string::npos) return true;
  }
  return false;
}

TEST(BoardSpec, ParsesAndValidates) {
  const auto board = ParseBoardSpec("9x6", 0.025);
  ASSERT_TRUE(board.ok()) << board.error().message();
  EXPECT_EQ(board->columns, 9);
  EXPECT_EQ(board->rows, 6);
  const std::vector<Eigen::Vector3d> corners = board->CornersInBoard();
  ASSERT_EQ(corners.size(), 54u);
  EXPECT_MATRIX_NEAR(corners[10], Eigen::Vector3d(0.025, 0.025, 0.0), 1e-15);
  const auto bad = ParseBoardSpec("9-6", 0.025);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message(), "board size '9-6' is not WxH (e.g. 9x6)");
  const auto small = ParseBoardSpec("1x6", 0.025);
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.error().message(), "board '1x6': columns = 1 must be at least 2");
  EXPECT_FALSE(ParseBoardSpec("9x6", 0.0).ok());
}

TEST(CalibrateCamera, LeftSampleCameraMatchesOpenCvReference) {
  // OpenCV's own calibration of these images (left_intrinsics.yml): f = 535.916 px, c = (342.28, 235.57),
  // RMS 0.393 px, view left02 with 1.18 px far above the others.
  const auto calibration = CalibrateCameraFromImages(SamplePaths("left"), BoardSpec{9, 6, 0.025});
  ASSERT_TRUE(calibration.ok()) << calibration.error().message();
  const CameraModel& camera = calibration->camera;
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.height, 480);
  EXPECT_NEAR(camera.fx, 535.916, 0.01 * 535.916);
  EXPECT_NEAR(camera.fy, 535.916, 0.01 * 535.916);
  EXPECT_NEAR(camera.cx, 342.28, 5.0);
  EXPECT_NEAR(camera.cy, 235.57, 5.0);
  EXPECT_LE(calibration->rms_px, 0.45);
  EXPECT_GT(calibration->rms_px, 0.1);
  ASSERT_EQ(calibration->per_view_rms_px.size(), 13u);
  // The overall RMS is the corner-weighted mean of the per-view mean squares.
  double sum = 0.0;
  for (double e : calibration->per_view_rms_px) sum += e * e;
  EXPECT_NEAR(std::sqrt(sum / 13.0), calibration->rms_px, 1e-3);
  ASSERT_EQ(calibration->outlier_views.size(), 1u);
  EXPECT_NE(calibration->outlier_views[0].find("left02.jpg"), std::string::npos);
  EXPECT_TRUE(calibration->not_found.empty());
  // Every pose puts the board in front of the camera, about 0.3 to 0.5 m away.
  for (const Rigid3& pose : calibration->camera_from_board) {
    EXPECT_GT(pose.translation().z(), 0.2);
    EXPECT_LT(pose.translation().z(), 0.6);
  }
  EXPECT_GT(calibration->coverage.max_tilt_deg, 20.0);
}

TEST(CalibrateCamera, DropsTheOutlierViewAndImproves) {
  CameraCalibrationOptions options;
  options.drop_outliers = true;
  const auto calibration = CalibrateCameraFromImages(SamplePaths("left"), BoardSpec{9, 6, 0.025}, options);
  ASSERT_TRUE(calibration.ok()) << calibration.error().message();
  ASSERT_EQ(calibration->dropped_views.size(), 1u);
  EXPECT_NE(calibration->dropped_views[0].find("left02.jpg"), std::string::npos);
  EXPECT_EQ(calibration->per_view_rms_px.size(), 12u);
  EXPECT_FALSE(Contains(calibration->view_names, "left02.jpg"));
  EXPECT_LT(calibration->rms_px, 0.3);
  EXPECT_NEAR(calibration->camera.fx, 535.916, 0.01 * 535.916);
}

TEST(CalibrateCamera, TooFewBoardsNamesTheImagesWithout) {
  // The right image of one pair read with a board size it does not show: no board anywhere.
  const std::vector<std::string> paths = {SamplePaths("left")[0], SamplePaths("left")[1]};
  const auto calibration = CalibrateCameraFromImages(paths, BoardSpec{7, 7, 0.025});
  ASSERT_FALSE(calibration.ok());
  const std::string& message = calibration.error().message();
  EXPECT_NE(message.find("the board 7x7 was found in 0 of 2 images (needs 3); not found in: "), std::string::npos)
      << message;
  EXPECT_NE(message.find("left01.jpg"), std::string::npos) << message;
  EXPECT_NE(message.find("left02.jpg"), std::string::npos) << message;
}

TEST(CalibrateCamera, MissingImageIsAnError) {
  const auto calibration = CalibrateCameraFromImages({"/nonexistent/a.jpg"}, BoardSpec{9, 6, 0.025});
  ASSERT_FALSE(calibration.ok());
  EXPECT_NE(calibration.error().message().find("/nonexistent/a.jpg"), std::string::npos);
}

TEST(Coverage, NamesEmptyCellsAndAsksForTilt) {
  // Corners only in the top-left ninth of a 300x300 image, board facing the camera.
  BoardView view{"v", {}};
  for (int i = 0; i < 4; ++i) view.corners_px.emplace_back(10.0 + 10 * i, 20.0);
  const CalibrationCoverage coverage = ComputeCoverage({view}, {Rigid3::Identity()}, 300, 300);
  EXPECT_EQ(coverage.corners_per_cell[0], 4);
  EXPECT_EQ(coverage.empty_cells.size(), 8u);
  EXPECT_EQ(coverage.empty_cells[0], "top");
  EXPECT_NEAR(coverage.max_tilt_deg, 0.0, 1e-9);
  ASSERT_EQ(coverage.advice.size(), 2u);
  EXPECT_NE(coverage.advice[0].find("bottom-right"), std::string::npos);
  EXPECT_NE(coverage.advice[1].find("tilted by 20 to 45 deg"), std::string::npos);
}

TEST(Coverage, NamesSparseCells) {
  // 200 corners in the middle, 2 in the bottom-right corner, a board tilted by 30 deg.
  BoardView view{"v", {}};
  for (int i = 0; i < 200; ++i) view.corners_px.emplace_back(150.0, 150.0);
  view.corners_px.emplace_back(290.0, 290.0);
  view.corners_px.emplace_back(280.0, 285.0);
  const Rigid3 tilted = Rigid3::Rotation(RotationExp(Eigen::Vector3d(DegToRad(30.0), 0.0, 0.0)));
  const CalibrationCoverage coverage = ComputeCoverage({view}, {tilted}, 300, 300);
  EXPECT_EQ(coverage.sparse_cells, (std::vector<std::string>{"bottom-right"}));
  EXPECT_EQ(coverage.empty_cells.size(), 7u);
  EXPECT_NEAR(coverage.max_tilt_deg, 30.0, 1e-9);
  ASSERT_EQ(coverage.advice.size(), 3u);
  EXPECT_NE(coverage.advice[1].find("few corners fell in the bottom-right part"), std::string::npos);
  EXPECT_NE(coverage.advice[2].find("facing the camera"), std::string::npos);
}

TEST(EstimateBoardPose, RecoversASyntheticPose) {
  CameraModel camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 530.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  camera.distortion.k1 = -0.2;
  const BoardSpec board{9, 6, 0.025};
  const Rigid3 camera_from_board(RotationFromRollPitchYaw(0.3, -0.2, 0.1), Eigen::Vector3d(-0.1, -0.05, 0.45));
  std::vector<Eigen::Vector2d> corners;
  for (const Eigen::Vector3d& p : board.CornersInBoard()) corners.push_back(*camera.Project(camera_from_board * p));
  const auto pose = EstimateBoardPose(corners, board, camera);
  ASSERT_TRUE(pose.ok()) << pose.error().message();
  EXPECT_LT(RotationDistance(*pose, camera_from_board), 1e-6);
  EXPECT_LT(TranslationDistance(*pose, camera_from_board), 1e-6);
  corners.pop_back();
  EXPECT_FALSE(EstimateBoardPose(corners, board, camera).ok());
}

TEST(CalibrateStereo, SamplePairsRectifyToMatchingRows) {
  // Eight of the thirteen pairs keep the test short.
  std::vector<std::string> left = SamplePaths("left");
  std::vector<std::string> right = SamplePaths("right");
  left.resize(8);
  right.resize(8);
  const auto stereo = CalibrateStereoFromImages(left, right, BoardSpec{9, 6, 0.025});
  ASSERT_TRUE(stereo.ok()) << stereo.error().message();
  EXPECT_LT(stereo->rectified_row_error_px, 1.5);
  EXPECT_LT(stereo->rms_px, 1.0);
  // The sample rig: cameras side by side, right camera along +x of the left one, about 8 cm apart
  // when squares are 25 mm (right_from_left moves points to -x).
  EXPECT_GT(stereo->baseline_m, 0.03);
  EXPECT_LT(stereo->baseline_m, 0.15);
  EXPECT_LT(stereo->right_from_left.translation().x(), 0.0);
  EXPECT_LT(RadToDeg(RotationDistance(stereo->right_from_left, Rigid3::Identity())), 10.0);
  EXPECT_NEAR(stereo->left.fx, stereo->right.fx, 0.05 * stereo->left.fx);

  // The fixed-intrinsics fit keeps each side's single-camera result and still rectifies well.
  StereoCalibrationOptions fixed;
  fixed.fix_intrinsics = true;
  const auto stereo_fixed = CalibrateStereoFromImages(left, right, BoardSpec{9, 6, 0.025}, fixed);
  ASSERT_TRUE(stereo_fixed.ok()) << stereo_fixed.error().message();
  EXPECT_LT(stereo_fixed->rectified_row_error_px, 1.5);
  EXPECT_NEAR(stereo_fixed->baseline_m, stereo->baseline_m, 0.1 * stereo->baseline_m);
}

TEST(CalibrateStereo, UnpairedImagesAreRefused) {
  std::vector<std::string> left = SamplePaths("left");
  std::vector<std::string> right = SamplePaths("right");
  left.resize(3);
  right.resize(2);
  const auto stereo = CalibrateStereoFromImages(left, right, BoardSpec{9, 6, 0.025});
  ASSERT_FALSE(stereo.ok());
  EXPECT_EQ(stereo.error().message(), "3 left images and 2 right images: they must pair up");
}

}  // namespace
}  // namespace presight::calib
