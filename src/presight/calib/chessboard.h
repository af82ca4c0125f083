// Chessboard calibration: one camera (intrinsics and distortion) and a stereo pair (both cameras and
// right_from_left) from images of a planar chessboard, through OpenCV (findChessboardCorners,
// cornerSubPix, calibrateCamera, stereoCalibrate, stereoRectify), with the results expressed in
// presight's geometry::CameraModel.
//
// The board has `columns` x `rows` inner corners (OpenCV's pattern size, e.g. 9x6) spaced `square_m`
// metres apart. Its frame: origin at the first detected inner corner, x along a row, y along a column,
// z = 0 on the board, so corner (i, j) (column i, row j) is at (i square_m, j square_m, 0).
//
// A calibration says how well it fits and how to do better:
//   * the RMS reprojection error over all corners (what cv::calibrateCamera returns) and per view
//     (sqrt of the mean squared corner error of that view, OpenCV's perViewErrors);
//   * outlier views, whose error exceeds `outlier_factor` times the median view error; with
//     `drop_outliers` the camera is calibrated again without them;
//   * coverage: how many corners fell into each cell of a 3x3 grid over the image, which cells are
//     empty, the range of board tilts seen (angle between the board normal and the optical axis), and
//     what views to add.
//
// Stereo calibration starts cv::stereoCalibrate from the single-camera results of each side (or keeps
// them fixed) and reports right_from_left, the baseline and the rectified row error: the mean
// |v_left - v_right| of corresponding corners after cv::stereoRectify and cv::undistortPoints, which
// is zero for a perfect rig.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight::calib {

// A chessboard: inner corners and square size.
struct BoardSpec {
  int columns = 9;          // inner corners along a row (OpenCV's pattern width)
  int rows = 6;             // inner corners along a column (OpenCV's pattern height)
  double square_m = 0.025;  // side of one square, metres

  // kInvalidArgument naming the field: "columns = 1 must be at least 2", "square_m = 0 must be positive".
  Status Validate() const;
  int CornerCount() const { return columns * rows; }
  // The inner corners in the board frame (metres, z = 0), in OpenCV's detection order (row by row).
  std::vector<Eigen::Vector3d> CornersInBoard() const;
};

// Parses a board size "WxH" (e.g. "9x6", inner corners) with the square side in metres. Errors
// (kInvalidArgument): "board size '9-6' is not WxH (e.g. 9x6)", a size below 2, a square not positive.
Result<BoardSpec> ParseBoardSpec(std::string_view size, double square_m);

// The inner corners of `board` in an 8-bit grey or RGB image, refined to sub-pixel accuracy
// (cornerSubPix, 11x11 window), in pixels (OpenCV's convention, see camera_model.h), in the board's
// order. nullopt when the board is not found (or not all corners are).
std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const Image& image, const BoardSpec& board);

// The detected corners of one view.
struct BoardView {
  std::string name;                         // the image (file name) or another label, for messages
  std::vector<Eigen::Vector2d> corners_px;  // BoardSpec::CornerCount() corners, pixels
};

// The boards found in a set of images.
struct BoardDetections {
  int width = 0;  // image size, pixels (all images have it)
  int height = 0;
  std::vector<BoardView> found;        // in the order of the paths
  std::vector<std::string> not_found;  // paths of the images without a complete board
  std::vector<bool> found_mask;        // per input path: whether its board was found
};

// Reads the images (PNG or JPEG) and detects the board in each. Errors: an image that cannot be read
// (the image_io message), images of different sizes ("'b.jpg' is 320x240, the others 640x480"), no
// paths. Images without the board are listed in not_found, not an error.
Result<BoardDetections> DetectChessboardInImages(const std::vector<std::string>& paths, const BoardSpec& board);

// Which distortion terms to estimate and how to treat outliers.
struct CameraCalibrationOptions {
  // Default: k1, k2, p1, p2, k3 (OpenCV's default model, as its samples use). rational_model adds
  // k4, k5, k6; fix_k3 keeps k3 = 0; zero_tangential keeps p1 = p2 = 0; fix_aspect_ratio keeps fx = fy.
  bool rational_model = false;
  bool fix_k3 = false;
  bool zero_tangential = false;
  bool fix_aspect_ratio = false;
  // A view is an outlier when its RMS error exceeds outlier_factor times the median view RMS.
  double outlier_factor = 3.0;
  // Calibrate again without the outlier views (once); they are listed in dropped_views.
  bool drop_outliers = false;
  // Fewest views accepted.
  int min_views = 3;

  // kInvalidArgument naming the field: "outlier_factor = 0.5 must be > 1", "min_views = 1 must be >= 2".
  Status Validate() const;
};

// Where the corners fell in the image and which board orientations were seen.
struct CalibrationCoverage {
  // Corners per cell of a 3x3 grid over the image, row-major from the top-left cell.
  std::array<int, 9> corners_per_cell{};
  std::vector<std::string> empty_cells;  // names of cells without corners: "top-left", "middle", ...
  // Cells with corners, but fewer than a tenth of the mean count per cell.
  std::vector<std::string> sparse_cells;
  double min_tilt_deg = 0.0;        // smallest angle between the board normal and the optical axis over the views
  double max_tilt_deg = 0.0;        // largest
  std::vector<std::string> advice;  // what to add, one sentence each; empty when coverage is good
};

// Computes coverage from the views' corners and their board poses.
CalibrationCoverage ComputeCoverage(const std::vector<BoardView>& views, const std::vector<Rigid3>& camera_from_board,
                                    int width, int height);

struct CameraCalibration {
  CameraModel camera;
  double rms_px = 0.0;                     // RMS reprojection error over all corners of the views used, pixels
  std::vector<std::string> view_names;     // the views used, in order
  std::vector<double> per_view_rms_px;     // per view used
  std::vector<Rigid3> camera_from_board;   // per view used
  std::vector<std::string> outlier_views;  // views whose error exceeded outlier_factor x median (first fit)
  std::vector<std::string> dropped_views;  // views left out of the final fit (drop_outliers)
  std::vector<std::string> not_found;      // images without a board (from the detection step)
  CalibrationCoverage coverage;
};

// Calibrates one camera from board views in images of width x height pixels. Errors: fewer than
// min_views views (kInvalidArgument, "3 views are needed, got 2"), a view with the wrong corner count,
// bad options, an OpenCV failure (kNoSolution).
Result<CameraCalibration> CalibrateCamera(const std::vector<BoardView>& views, const BoardSpec& board, int width,
                                          int height, const CameraCalibrationOptions& options = {});

// Detects the board in the images and calibrates. Fewer than min_views boards found is an error that
// names the images without one: "the board 9x6 was found in 2 of 5 images (needs 3); not found in:
// a.jpg, b.jpg".
Result<CameraCalibration> CalibrateCameraFromImages(const std::vector<std::string>& paths, const BoardSpec& board,
                                                    const CameraCalibrationOptions& options = {});

// The pose of the board seen by a calibrated camera (cv::solvePnP, iterative, from the corners in
// pixels). Errors: wrong corner count (kInvalidArgument), no solution (kNoSolution).
Result<Rigid3> EstimateBoardPose(const std::vector<Eigen::Vector2d>& corners_px, const BoardSpec& board,
                                 const CameraModel& camera);

struct StereoCalibrationOptions {
  CameraCalibrationOptions camera;  // for the single-camera calibrations that start the stereo fit
  // Keep the single-camera intrinsics fixed in the stereo fit (only right_from_left is estimated).
  bool fix_intrinsics = false;
};

struct StereoCalibration {
  CameraModel left;
  CameraModel right;
  Rigid3 right_from_left;               // maps points in the left camera frame to the right camera frame
  double baseline_m = 0.0;              // |translation of right_from_left|
  double rms_px = 0.0;                  // stereo RMS reprojection error over both images of all pairs
  double rectified_row_error_px = 0.0;  // mean |v_left - v_right| of the rectified corners
  double left_rms_px = 0.0;             // single-camera RMS of each side
  double right_rms_px = 0.0;
  std::vector<std::string> pair_names;  // the pairs used (left names)
  std::vector<std::string> not_found;   // images of pairs left out because a board was not found
};

// Calibrates a stereo pair from corresponding views (left[i] with right[i], same board, same size
// images). Errors: different counts, fewer than min_views pairs, wrong corner counts, OpenCV failure.
Result<StereoCalibration> CalibrateStereo(const std::vector<BoardView>& left, const std::vector<BoardView>& right,
                                          const BoardSpec& board, int width, int height,
                                          const StereoCalibrationOptions& options = {});

// Detects the board in pairs of images (left_paths[i] with right_paths[i]); a pair is used when both
// boards are found. Errors: different counts ("12 left images and 13 right images"), images of different
// sizes, too few pairs (naming the images without a board).
Result<StereoCalibration> CalibrateStereoFromImages(const std::vector<std::string>& left_paths,
                                                    const std::vector<std::string>& right_paths, const BoardSpec& board,
                                                    const StereoCalibrationOptions& options = {});

// The rectification of a calibrated rig (cv::stereoRectify, alpha = -1 as OpenCV's default, zero
// disparity at infinity): rotations from each camera frame into its rectified frame, the rectified
// 3x4 projection matrices (pixels) and the 4x4 disparity-to-depth matrix Q.
struct StereoRectification {
  Eigen::Matrix3d left_rectified_from_left = Eigen::Matrix3d::Identity();              // R1
  Eigen::Matrix3d right_rectified_from_right = Eigen::Matrix3d::Identity();            // R2
  Eigen::Matrix<double, 3, 4> left_projection = Eigen::Matrix<double, 3, 4>::Zero();   // P1
  Eigen::Matrix<double, 3, 4> right_projection = Eigen::Matrix<double, 3, 4>::Zero();  // P2
  Eigen::Matrix4d disparity_to_depth = Eigen::Matrix4d::Zero();                        // Q
};
StereoRectification RectifyStereo(const CameraModel& left, const CameraModel& right, const Rigid3& right_from_left);

// Mean |v_left - v_right| (pixels) of corresponding corners after rectification with `rectification`.
double RectifiedRowError(const std::vector<BoardView>& left, const std::vector<BoardView>& right,
                         const CameraModel& left_camera, const CameraModel& right_camera,
                         const StereoRectification& rectification);

}  // namespace presight::calib
