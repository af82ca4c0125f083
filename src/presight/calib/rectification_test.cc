#include "presight/calib/rectification.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

// A 640x480 pair with 12 mm lenses (about 1200 px), mild barrel distortion, a 0.12 m baseline and
// deliberate pan, tilt and roll deviations between the cameras.
StereoCameras MakeCameras() {
  StereoCameras cameras;
  cameras.left = {640, 480, 1210.0, 1204.0, 322.0, 236.5, {}};
  cameras.left.distortion.k1 = -0.12;
  cameras.left.distortion.k2 = 0.08;
  cameras.left.distortion.p1 = 4e-4;
  cameras.right = {640, 480, 1195.0, 1199.0, 316.0, 243.0, {}};
  cameras.right.distortion.k1 = -0.1;
  cameras.right.distortion.p2 = -3e-4;
  const Eigen::Quaterniond rotation = RotationFromRollPitchYaw(DegToRad(0.8), DegToRad(-3.0), DegToRad(1.2));
  // The right camera's centre in the left frame, slightly off the x axis.
  const Eigen::Vector3d centre(0.12, 0.004, -0.003);
  cameras.right_from_left = Rigid3(rotation, -(rotation * centre));
  return cameras;
}

cv::Mat ToCv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

cv::Mat DistortionToCv(const Distortion& d) {
  const Distortion::Vector v = d.ToVector();
  cv::Mat out(1, Distortion::kNumCoefficients, CV_64F);
  for (int i = 0; i < Distortion::kNumCoefficients; ++i) out.at<double>(0, i) = v(i);
  return out;
}

Eigen::Matrix3d FromCv(const cv::Mat& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  }
  return out;
}

struct OpenCvRectification {
  cv::Mat r1, r2, p1, p2, q;
};

OpenCvRectification RunStereoRectify(const StereoCameras& cameras) {
  OpenCvRectification cv_result;
  const cv::Mat t = (cv::Mat_<double>(3, 1) << cameras.right_from_left.translation().x(),
                     cameras.right_from_left.translation().y(), cameras.right_from_left.translation().z());
  cv::stereoRectify(ToCv(cameras.left.IntrinsicMatrix()), DistortionToCv(cameras.left.distortion),
                    ToCv(cameras.right.IntrinsicMatrix()), DistortionToCv(cameras.right.distortion),
                    cv::Size(cameras.left.width, cameras.left.height), ToCv(cameras.right_from_left.RotationMatrix()),
                    t, cv_result.r1, cv_result.r2, cv_result.p1, cv_result.p2, cv_result.q, cv::CALIB_ZERO_DISPARITY);
  return cv_result;
}

TEST(Rectification, RotationsAgreeWithOpenCv) {
  const StereoCameras cameras = MakeCameras();
  const Result<RectifiedPair> pair = ComputeRectification(cameras);
  ASSERT_TRUE(pair.ok()) << pair.error().message();
  const OpenCvRectification cv_result = RunStereoRectify(cameras);
  EXPECT_MATRIX_NEAR(pair->left_rectified_from_left, FromCv(cv_result.r1), 1e-9);
  EXPECT_MATRIX_NEAR(pair->right_rectified_from_right, FromCv(cv_result.r2), 1e-9);
  // OpenCV's P2 holds -baseline times the focal length in its last column.
  EXPECT_NEAR(cv_result.p2.at<double>(0, 3) / cv_result.p2.at<double>(0, 0), -pair->baseline_m, 1e-9);
  EXPECT_NEAR(pair->baseline_m, cameras.right_from_left.translation().norm(), 1e-12);
  EXPECT_GT(pair->baseline_m, 0.0);
  // Our projections reproduce OpenCV's up to the intrinsic choices: P2 = K [I | (-B, 0, 0)].
  EXPECT_NEAR(pair->RightProjection().matrix()(0, 3), -pair->baseline_m * pair->rectified_camera.fx, 1e-9);
  EXPECT_DOUBLE_EQ(pair->rectified_camera.fx, 1195.0);
  EXPECT_TRUE(pair->rectified_camera.distortion.IsZero());
}

TEST(Rectification, AlignsRowsOfCorrespondingPoints) {
  const StereoCameras cameras = MakeCameras();
  const RectifiedPair pair = *ComputeRectification(cameras);
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int tested = 0;
  double max_row_error = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double z = 1.5 + 0.8 * unit(rng);
    const Eigen::Vector3d in_left(0.22 * z * unit(rng), 0.17 * z * unit(rng), z);
    const std::optional<Eigen::Vector2d> left_pixel = cameras.left.Project(in_left);
    const std::optional<Eigen::Vector2d> right_pixel = cameras.right.Project(cameras.right_from_left * in_left);
    if (!left_pixel || !right_pixel || !cameras.left.IsInImage(*left_pixel) || !cameras.right.IsInImage(*right_pixel))
      continue;
    const std::optional<Eigen::Vector2d> left_rectified = pair.RectifyPixel(StereoSide::kLeft, *left_pixel);
    const std::optional<Eigen::Vector2d> right_rectified = pair.RectifyPixel(StereoSide::kRight, *right_pixel);
    ASSERT_TRUE(left_rectified && right_rectified);
    max_row_error = std::max(max_row_error, std::abs(left_rectified->y() - right_rectified->y()));
    // The seed's point method (eq. 1) in the rectified frame: depth from the horizontal disparity.
    const double disparity = left_rectified->x() - right_rectified->x();
    const Eigen::Vector3d in_rectified = pair.left_rectified_from_left * in_left;
    EXPECT_NEAR(pair.rectified_camera.fx * pair.baseline_m / disparity, in_rectified.z(), 1e-9);
    // Normalized coordinates are the pixel through the inverse of the rectified K.
    const Eigen::Vector2d normalized = *pair.RectifyPixelNormalized(StereoSide::kLeft, *left_pixel);
    EXPECT_MATRIX_NEAR(normalized, in_rectified.head<2>() / in_rectified.z(), 1e-9);
    ++tested;
  }
  EXPECT_GT(tested, 100);
  EXPECT_LT(max_row_error, 1e-6);
  RecordProperty("max_row_error_px", FormatShortest(max_row_error));
}

TEST(Rectification, SegmentsHaveTheirEndPointsRectified) {
  const StereoCameras cameras = MakeCameras();
  const RectifiedPair pair = *ComputeRectification(cameras);
  const Segment2 segment{{100.0, 50.0}, {420.0, 300.0}};
  const std::optional<Segment2> rectified = pair.RectifySegment(StereoSide::kRight, segment);
  ASSERT_TRUE(rectified.has_value());
  EXPECT_MATRIX_NEAR(rectified->start, *pair.RectifyPixel(StereoSide::kRight, segment.start), 0.0);
  EXPECT_MATRIX_NEAR(rectified->end, *pair.RectifyPixel(StereoSide::kRight, segment.end), 0.0);
  const std::optional<Segment2> normalized = pair.RectifySegmentNormalized(StereoSide::kRight, segment);
  ASSERT_TRUE(normalized.has_value());
  const CameraModel& k = pair.rectified_camera;
  EXPECT_NEAR(normalized->end.x(), (rectified->end.x() - k.cx) / k.fx, 1e-12);
  EXPECT_NEAR(normalized->end.y(), (rectified->end.y() - k.cy) / k.fy, 1e-12);
}

TEST(Rectification, MapsAgreeWithPointsAndWithOpenCv) {
  const StereoCameras cameras = MakeCameras();
  const RectifiedPair pair = *ComputeRectification(cameras);
  for (const StereoSide side : {StereoSide::kLeft, StereoSide::kRight}) {
    cv::Mat map_x, map_y;
    pair.ComputeMaps(side, &map_x, &map_y);
    ASSERT_EQ(map_x.type(), CV_32FC1);
    ASSERT_EQ(map_x.cols, 640);
    ASSERT_EQ(map_x.rows, 480);
    double max_error = 0.0;
    for (int v = 0; v < 480; v += 37) {
      for (int u = 0; u < 640; u += 41) {
        const std::optional<Eigen::Vector2d> original = pair.UnrectifyPixel(side, Eigen::Vector2d(u, v));
        ASSERT_TRUE(original.has_value());
        const Eigen::Vector2d from_map(map_x.at<float>(v, u), map_y.at<float>(v, u));
        max_error = std::max(max_error, (from_map - *original).norm());
        // Unrectify inverts Rectify.
        const std::optional<Eigen::Vector2d> back = pair.RectifyPixel(side, *original);
        ASSERT_TRUE(back.has_value());
        EXPECT_MATRIX_NEAR(*back, Eigen::Vector2d(u, v), 1e-7);
      }
    }
    EXPECT_LT(max_error, 1e-3);  // the maps are single precision
  }
}

TEST(Rectification, RectifiedImageShowsAPointOnOneRowInBoth) {
  const StereoCameras cameras = MakeCameras();
  const RectifiedPair pair = *ComputeRectification(cameras);
  // A bright dot where both cameras see the point (0.05, -0.03, 1.4) of the left frame.
  const Eigen::Vector3d in_left(0.05, -0.03, 1.4);
  const Eigen::Vector2d left_pixel = *cameras.left.Project(in_left);
  const Eigen::Vector2d right_pixel = *cameras.right.Project(cameras.right_from_left * in_left);
  const auto dot_image = [](const Eigen::Vector2d& at) {
    cv::Mat image(480, 640, CV_8UC1, cv::Scalar(0));
    cv::circle(image, cv::Point(static_cast<int>(std::lround(at.x())), static_cast<int>(std::lround(at.y()))), 3,
               cv::Scalar(255), -1);
    return image;
  };
  const Result<cv::Mat> left = pair.RectifyImage(StereoSide::kLeft, dot_image(left_pixel));
  const Result<cv::Mat> right = pair.RectifyImage(StereoSide::kRight, dot_image(right_pixel));
  ASSERT_TRUE(left.ok() && right.ok());
  const cv::Moments ml = cv::moments(*left, false), mr = cv::moments(*right, false);
  ASSERT_GT(ml.m00, 0.0);
  ASSERT_GT(mr.m00, 0.0);
  // Row alignment to the rounding of the drawn dot (half a pixel), disparity positive.
  EXPECT_NEAR(ml.m01 / ml.m00, mr.m01 / mr.m00, 1.0);
  EXPECT_GT(ml.m10 / ml.m00 - mr.m10 / mr.m00, 50.0);
  const Result<cv::Mat> wrong_size = pair.RectifyImage(StereoSide::kLeft, cv::Mat(10, 10, CV_8UC1));
  ASSERT_FALSE(wrong_size.ok());
  EXPECT_NE(wrong_size.error().message().find("10 x 10"), std::string::npos);
}

TEST(Rectification, GivenIntrinsicsReproduceOpenCvMaps) {
  // With OpenCV's choice of the rectified camera, our maps are OpenCV's maps for its R1, P1.
  const StereoCameras cameras = MakeCameras();
  const OpenCvRectification cv_result = RunStereoRectify(cameras);
  RectificationOptions options;
  options.focal_px = cv_result.p1.at<double>(0, 0);
  options.principal_point_px = Eigen::Vector2d(cv_result.p1.at<double>(0, 2), cv_result.p1.at<double>(1, 2));
  const RectifiedPair pair = *ComputeRectification(cameras, options);
  cv::Mat map_x, map_y, cv_map_x, cv_map_y;
  pair.ComputeMaps(StereoSide::kLeft, &map_x, &map_y);
  cv::initUndistortRectifyMap(ToCv(cameras.left.IntrinsicMatrix()), DistortionToCv(cameras.left.distortion),
                              cv_result.r1, cv_result.p1, cv::Size(640, 480), CV_32FC1, cv_map_x, cv_map_y);
  EXPECT_LT(cv::norm(map_x, cv_map_x, cv::NORM_INF), 1e-3);
  EXPECT_LT(cv::norm(map_y, cv_map_y, cv::NORM_INF), 1e-3);
}

TEST(Rectification, RefusesVerticalAndZeroBaselines) {
  StereoCameras cameras = MakeCameras();
  cameras.right_from_left = Rigid3::Translation({0.0, -0.12, 0.0});
  const Result<RectifiedPair> vertical = ComputeRectification(cameras);
  ASSERT_FALSE(vertical.ok());
  EXPECT_NE(vertical.error().message().find("vertical"), std::string::npos);
  cameras.right_from_left = Rigid3::Identity();
  EXPECT_FALSE(ComputeRectification(cameras).ok());
  cameras = MakeCameras();
  cameras.right.fx = -1.0;
  const Result<RectifiedPair> bad_camera = ComputeRectification(cameras);
  ASSERT_FALSE(bad_camera.ok());
  EXPECT_NE(bad_camera.error().message().find("right camera"), std::string::npos);
}

}  // namespace
}  // namespace presight::calib
