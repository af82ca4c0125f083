// Rectification of a calibrated stereo pair to a virtually parallel camera pair (seed 000 §3.2): both
// cameras are turned about their centres so that their image planes become one plane parallel to the
// baseline, and are given one common ideal pinhole camera. Corresponding points then lie on the same
// image row, so the epipolar constraint becomes "equal vertical position" and depth follows from the
// horizontal disparity alone (the point method of the seed, eq. 1).
//
// The rotations are those of OpenCV's cv::stereoRectify (tested against it to 1e-9): each camera is
// turned by half of the relative rotation towards the other, so both share one orientation, and then
// both by the smallest rotation that lays the baseline along the x axis. The common camera has square
// pixels: by default the focal length is the smallest of the four focal lengths (fx, fy of both
// cameras), and the principal point is chosen so that the centres of the two original images,
// rectified, average to the centre of the rectified image, the same for both cameras (zero disparity at
// infinity); RectificationOptions can set it instead.
//
// Frames: a camera frame is that of camera_model.h (x right, y down, z forward); the rectified frame of
// a camera shares its centre, with the rotation `rectified_from_camera`. The left rectified frame is
// the rig frame of the result: the right camera's centre is at (baseline_m, 0, 0) in it, baseline_m > 0
// for a right camera to the right of the left one.
//
// Besides image maps (cv::initUndistortRectifyMap + cv::remap), points and line segments can be
// rectified one by one, as the seed does for its edge segments: the pixel is undistorted (radial
// distortion and principal point), turned into the rectified frame and reprojected. The seed's
// normalized coordinates (divided by the pixel size and the focal length) are given too.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <optional>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/line2.h"
#include "presight/geometry/projection_matrix.h"
#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::calib {

// A calibrated stereo pair.
struct StereoCameras {
  CameraModel left;
  CameraModel right;
  // Maps points in the left camera frame to the right camera frame (OpenCV's R, T of stereoCalibrate).
  Rigid3 right_from_left;
};

enum class StereoSide { kLeft, kRight };

// Choices for ComputeRectification; zero fields take the defaults of the top of the file.
struct RectificationOptions {
  // The rectified image size in pixels; 0 x 0: that of the left camera.
  int width = 0;
  int height = 0;
  // The common focal length of the rectified cameras in pixels; 0: the smallest original one.
  double focal_px = 0.0;
  // The common principal point in pixels; nullopt: centred as described at the top of the file.
  std::optional<Eigen::Vector2d> principal_point_px;

  Status Validate() const;
};

// The rectified pair.
struct RectifiedPair {
  StereoCameras original;
  // Rotations from each camera frame into its rectified frame (OpenCV's R1 and R2).
  Eigen::Matrix3d left_rectified_from_left = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d right_rectified_from_right = Eigen::Matrix3d::Identity();
  // The common ideal camera of both rectified images (no distortion, fx = fy).
  CameraModel rectified_camera;
  // The distance between the centres along the rectified x axis, metres (positive: right camera at +x).
  double baseline_m = 0.0;

  // The 3x4 matrices of the rectified cameras in the left rectified frame: K [I | 0] and
  // K [I | (-baseline_m, 0, 0)] (OpenCV's P1 and P2 up to the scale of their last column).
  ProjectionMatrix LeftProjection() const;
  ProjectionMatrix RightProjection() const;

  // The rectified pixel of an original (distorted) pixel of one camera. nullopt where the distortion
  // cannot be inverted or the ray points away from the rectified image plane.
  std::optional<Eigen::Vector2d> RectifyPixel(StereoSide side, const Eigen::Vector2d& pixel) const;
  // The seed's normalized coordinates of the same point: (x, y) on the rectified image plane at unit
  // focal distance, that is (u - cx, v - cy) / f in the rectified camera.
  std::optional<Eigen::Vector2d> RectifyPixelNormalized(StereoSide side, const Eigen::Vector2d& pixel) const;
  // The original (distorted) pixel of a rectified pixel: what cv::initUndistortRectifyMap stores.
  // nullopt where the ray points behind the original camera or distortion is undefined.
  std::optional<Eigen::Vector2d> UnrectifyPixel(StereoSide side, const Eigen::Vector2d& rectified_pixel) const;
  // A line segment of an original image with both end points rectified. (A straight segment of the
  // ideal image stays straight under the rotation; a distorted one is bent, so long distorted segments
  // should be split before.) nullopt when an end point cannot be rectified.
  std::optional<Segment2> RectifySegment(StereoSide side, const Segment2& segment) const;
  // The same in normalized coordinates.
  std::optional<Segment2> RectifySegmentNormalized(StereoSide side, const Segment2& segment) const;

  // The maps for cv::remap that produce the rectified image of one camera (CV_32FC1 x and y maps of the
  // rectified size; cv::initUndistortRectifyMap).
  void ComputeMaps(StereoSide side, cv::Mat* map_x, cv::Mat* map_y) const;
  // The rectified image of `image` taken by camera `side` (bilinear interpolation, black outside).
  // Errors: kInvalidArgument when the image is empty or not the camera's size.
  Result<cv::Mat> RectifyImage(StereoSide side, const cv::Mat& image) const;
};

// Rectifies a stereo pair. Errors: kInvalidArgument for an invalid camera model or options, or a rig
// whose baseline is zero or closer to vertical than horizontal (rows cannot then be aligned without
// turning the images on their side); kNoSolution when the default principal point cannot be found
// (an image centre that does not undistort).
Result<RectifiedPair> ComputeRectification(const StereoCameras& cameras, const RectificationOptions& options = {});

}  // namespace presight::calib
