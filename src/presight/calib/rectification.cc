#include "presight/calib/rectification.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "presight/util/text.h"

namespace presight::calib {
namespace {

cv::Mat ToCv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

Eigen::Matrix3d RotationOf(const StereoSide side, const RectifiedPair& pair) {
  return side == StereoSide::kLeft ? pair.left_rectified_from_left : pair.right_rectified_from_right;
}

const CameraModel& CameraOf(const StereoSide side, const RectifiedPair& pair) {
  return side == StereoSide::kLeft ? pair.original.left : pair.original.right;
}

// The ray of an original pixel, in the rectified frame of its camera.
std::optional<Eigen::Vector3d> RectifiedRay(const CameraModel& camera, const Eigen::Matrix3d& rectified_from_camera,
                                            const Eigen::Vector2d& pixel) {
  const std::optional<Eigen::Vector3d> ray = camera.UnprojectToNormalized(pixel);
  if (!ray) return std::nullopt;
  const Eigen::Vector3d rotated = rectified_from_camera * *ray;
  if (!(rotated.z() > 0.0)) return std::nullopt;
  return rotated;
}

}  // namespace

Status RectificationOptions::Validate() const {
  if (width < 0 || height < 0 || (width == 0) != (height == 0)) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("rectified size %d x %d: give both positive, or both 0 for the left camera's size", width,
                              height));
  }
  if (!(focal_px >= 0.0 && std::isfinite(focal_px))) {
    return Error(ErrorCode::kInvalidArgument,
                 "focal_px = " + FormatShortest(focal_px) + " must be positive and finite (or 0 for the default)");
  }
  if (principal_point_px && !principal_point_px->allFinite()) {
    return Error(ErrorCode::kInvalidArgument, "principal_point_px must be finite");
  }
  return OkStatus();
}

ProjectionMatrix RectifiedPair::LeftProjection() const {
  return ProjectionMatrix::FromCamera(rectified_camera.IntrinsicMatrix(), Rigid3::Identity());
}

ProjectionMatrix RectifiedPair::RightProjection() const {
  return ProjectionMatrix::FromCamera(rectified_camera.IntrinsicMatrix(),
                                      Rigid3::Translation(Eigen::Vector3d(-baseline_m, 0.0, 0.0)));
}

std::optional<Eigen::Vector2d> RectifiedPair::RectifyPixel(StereoSide side, const Eigen::Vector2d& pixel) const {
  const std::optional<Eigen::Vector3d> ray = RectifiedRay(CameraOf(side, *this), RotationOf(side, *this), pixel);
  if (!ray) return std::nullopt;
  return rectified_camera.Project(*ray);
}

std::optional<Eigen::Vector2d> RectifiedPair::RectifyPixelNormalized(StereoSide side,
                                                                     const Eigen::Vector2d& pixel) const {
  const std::optional<Eigen::Vector3d> ray = RectifiedRay(CameraOf(side, *this), RotationOf(side, *this), pixel);
  if (!ray) return std::nullopt;
  return Eigen::Vector2d(ray->head<2>() / ray->z());
}

std::optional<Eigen::Vector2d> RectifiedPair::UnrectifyPixel(StereoSide side,
                                                             const Eigen::Vector2d& rectified_pixel) const {
  const Eigen::Vector3d ray_in_rectified = rectified_camera.PixelToNormalized(rectified_pixel).homogeneous();
  return CameraOf(side, *this).Project(RotationOf(side, *this).transpose() * ray_in_rectified);
}

std::optional<Segment2> RectifiedPair::RectifySegment(StereoSide side, const Segment2& segment) const {
  const std::optional<Eigen::Vector2d> start = RectifyPixel(side, segment.start);
  const std::optional<Eigen::Vector2d> end = RectifyPixel(side, segment.end);
  if (!start || !end) return std::nullopt;
  return Segment2{*start, *end};
}

std::optional<Segment2> RectifiedPair::RectifySegmentNormalized(StereoSide side, const Segment2& segment) const {
  const std::optional<Eigen::Vector2d> start = RectifyPixelNormalized(side, segment.start);
  const std::optional<Eigen::Vector2d> end = RectifyPixelNormalized(side, segment.end);
  if (!start || !end) return std::nullopt;
  return Segment2{*start, *end};
}

void RectifiedPair::ComputeMaps(StereoSide side, cv::Mat* map_x, cv::Mat* map_y) const {
  PRESIGHT_CHECK(map_x != nullptr && map_y != nullptr);
  const CameraModel& camera = CameraOf(side, *this);
  const Distortion::Vector d = camera.distortion.ToVector();
  cv::Mat distortion(1, Distortion::kNumCoefficients, CV_64F);
  for (int i = 0; i < Distortion::kNumCoefficients; ++i) distortion.at<double>(0, i) = d(i);
  cv::initUndistortRectifyMap(ToCv(camera.IntrinsicMatrix()), distortion, ToCv(RotationOf(side, *this)),
                              ToCv(rectified_camera.IntrinsicMatrix()),
                              cv::Size(rectified_camera.width, rectified_camera.height), CV_32FC1, *map_x, *map_y);
}

Result<cv::Mat> RectifiedPair::RectifyImage(StereoSide side, const cv::Mat& image) const {
  const CameraModel& camera = CameraOf(side, *this);
  if (image.empty() || image.cols != camera.width || image.rows != camera.height) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("rectify image: the image is %d x %d but the %s camera's is %d x %d", image.cols,
                              image.rows, side == StereoSide::kLeft ? "left" : "right", camera.width, camera.height));
  }
  cv::Mat map_x, map_y;
  ComputeMaps(side, &map_x, &map_y);
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

Result<RectifiedPair> ComputeRectification(const StereoCameras& cameras, const RectificationOptions& options) {
  PRESIGHT_TRY(options.Validate());
  if (Status s = cameras.left.Validate(); !s.ok()) return s.error().WithContext("left camera");
  if (Status s = cameras.right.Validate(); !s.ok()) return s.error().WithContext("right camera");

  // Half of the relative rotation for each camera: then both share one orientation.
  const Eigen::AngleAxisd relative(cameras.right_from_left.RotationMatrix());
  const Eigen::Matrix3d half = Eigen::AngleAxisd(-0.5 * relative.angle(), relative.axis()).toRotationMatrix();
  const Eigen::Vector3d t_half = half * cameras.right_from_left.translation();
  const double t_norm = t_half.norm();
  if (!(t_norm > 0.0)) {
    return Error(ErrorCode::kInvalidArgument, "rectification: the baseline is zero (the cameras share their centre)");
  }
  if (!(std::abs(t_half.x()) > std::abs(t_half.y()))) {
    return Error(ErrorCode::kInvalidArgument,
                 "rectification: the baseline is closer to vertical than horizontal; rows of a vertical pair cannot "
                 "be aligned without turning the images on their side");
  }
  // The smallest rotation that lays the baseline along x.
  const Eigen::Vector3d target(t_half.x() > 0.0 ? 1.0 : -1.0, 0.0, 0.0);
  const Eigen::Vector3d axis = t_half.cross(target);
  Eigen::Matrix3d align = Eigen::Matrix3d::Identity();
  if (axis.norm() > 0.0) {
    align = Eigen::AngleAxisd(std::acos(std::min(1.0, std::abs(t_half.x()) / t_norm)), axis.normalized())
                .toRotationMatrix();
  }

  RectifiedPair pair;
  pair.original = cameras;
  pair.left_rectified_from_left = align * half.transpose();
  pair.right_rectified_from_right = align * half;
  const Eigen::Vector3d t_rectified = pair.right_rectified_from_right * cameras.right_from_left.translation();
  pair.baseline_m = -t_rectified.x();

  CameraModel& rectified = pair.rectified_camera;
  rectified.width = options.width > 0 ? options.width : cameras.left.width;
  rectified.height = options.height > 0 ? options.height : cameras.left.height;
  const double focal = options.focal_px > 0.0
                           ? options.focal_px
                           : std::min({cameras.left.fx, cameras.left.fy, cameras.right.fx, cameras.right.fy});
  rectified.fx = rectified.fy = focal;
  if (options.principal_point_px) {
    rectified.cx = options.principal_point_px->x();
    rectified.cy = options.principal_point_px->y();
  } else {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const StereoSide side : {StereoSide::kLeft, StereoSide::kRight}) {
      const CameraModel& camera = CameraOf(side, pair);
      const Eigen::Vector2d centre(0.5 * (camera.width - 1), 0.5 * (camera.height - 1));
      const std::optional<Eigen::Vector3d> ray = RectifiedRay(camera, RotationOf(side, pair), centre);
      if (!ray) {
        return Error(ErrorCode::kNoSolution,
                     std::string("rectification: the centre of the ") + (side == StereoSide::kLeft ? "left" : "right") +
                         " image cannot be undistorted and rectified; give the principal point");
      }
      sum += focal * ray->head<2>() / ray->z();
    }
    rectified.cx = 0.5 * (rectified.width - 1) - 0.5 * sum.x();
    rectified.cy = 0.5 * (rectified.height - 1) - 0.5 * sum.y();
  }
  PRESIGHT_TRY(rectified.Validate());
  return pair;
}

}  // namespace presight::calib
