// The laser plane of a stripe projector (eq. 3 of the report): p1 x + p2 y + p3 z + p4 = 0, kept as a
// geometry Plane with unit normal n = (p1, p2, p3) and p4 = -n . x0 for any point x0 on it. With the
// plane known, one camera suffices to measure the stripe: a stripe pixel's ray (eq. 1-2) meets the plane
// in one point (TriangulateStripePixel).
//
// Two ways to find the plane:
//   * from a calibration target: the stripe seen on a plane whose pose is known in the camera frame
//     (a chessboard, EstimateBoardPose), at several poses. Each stripe pixel is back-projected onto the
//     target plane of its pose, and the plane through all these 3-D points is fitted by total least
//     squares. One pose gives a line, which does not determine the plane: the poses must put the stripe
//     on targets at different distances or tilts. (Parallel targets at different distances do determine
//     it: the stripe lines they give are parallel but distinct.)
//   * from stereo-triangulated stripe points (MatchStripe of bilinear.h): a robust fit (RANSAC on
//     three-point samples, then total least squares on the inliers, repeated until the inlier set
//     settles) that ignores mismatched points.
//
// Lengths in metres, in the frame of the input (the camera frame for observations).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/plane.h"
#include "presight/geometry/projection_matrix.h"
#include "presight/util/status.h"

namespace presight::calib {

// The stripe seen on the calibration target at one pose.
struct StripeObservation {
  // Sub-pixel stripe points in the (distorted) image.
  std::vector<Eigen::Vector2d> pixels;
  // The target plane in the camera frame at this pose.
  Plane target_plane_in_camera = *Plane::FromCoefficients({0.0, 0.0, 1.0, -1.0});
};

// A fitted laser plane.
struct LaserPlaneFit {
  Plane plane;                          // in the frame of the points; coefficients() = (p1, p2, p3, p4)
  double rms_m = 0.0;                   // RMS point-plane distance over the inliers, metres
  std::vector<double> residuals_m;      // signed distance of every input point from the plane, metres
  std::vector<int> inliers;             // indices of the points used in the final fit (all, for a plain fit)
  std::vector<Eigen::Vector3d> points;  // the 3-D points fitted (for observations: the back-projected ones)
};

// How FitLaserPlaneToObservations rejects a plane it cannot determine.
struct LaserObservationOptions {
  // The points count as collinear (the plane undetermined) when their second principal extent is below
  // this fraction of their first; in (0, 1).
  double min_spread_ratio = 1e-3;

  Status Validate() const;
};

// The laser plane in the camera frame from stripe observations on a target at several poses. Errors:
// kInvalidArgument for an invalid camera or options, or a non-finite pixel (naming pose and point);
// kNoSolution when a pixel's ray misses its target plane (naming pose and point), when fewer than three
// points remain, or when the points are collinear (all poses put the stripe on one line: the error
// names the poses and asks for poses at other distances or tilts).
Result<LaserPlaneFit> FitLaserPlaneToObservations(const CameraModel& camera,
                                                  std::span<const StripeObservation> observations,
                                                  const LaserObservationOptions& options = {});

// How FitLaserPlaneRobust runs RANSAC. Validate() names the bad field.
struct LaserRansacOptions {
  // A point is an inlier when its distance from the plane is at most this (metres); positive.
  double inlier_distance_m = 0.002;
  // Three-point samples drawn; positive.
  int iterations = 500;
  // The seed of the sampling generator (the result depends only on the points and this).
  uint64_t seed = 1;
  // The least fraction of the points that must be inliers; in [0, 1].
  double min_inlier_fraction = 0.3;

  Status Validate() const;
};

// The laser plane from a 3-D point set with outliers (stereo-triangulated stripe points), in their
// frame. Errors: kInvalidArgument for fewer than three points, a non-finite point (naming it) or invalid
// options; kNoSolution when the points are collinear or fewer than min_inlier_fraction of them agree on
// a plane.
Result<LaserPlaneFit> FitLaserPlaneRobust(std::span<const Eigen::Vector3d> points,
                                          const LaserRansacOptions& options = {});

// The point (camera frame, metres) seen at a stripe pixel of `camera`, lying on the laser plane given in
// the camera frame: the pixel's ray meets the plane. Errors: kNoSolution when the pixel does not
// undistort or its ray is parallel to the plane or meets it behind the camera.
Result<Eigen::Vector3d> TriangulateStripePixel(const CameraModel& camera, const Plane& laser_plane_in_camera,
                                               const Eigen::Vector2d& pixel);

// The same for a camera given by its 3x4 matrix (eqs. 1-2 of the pixel with eq. 3 of the plane, solved
// as a 3x3 linear system); the point is in the world frame of `camera` and the plane. Errors:
// kNoSolution when the system is singular (the ray lies in or parallel to the plane) or the point is
// behind the camera.
Result<Eigen::Vector3d> TriangulateStripePixel(const ProjectionMatrix& camera, const Plane& laser_plane_in_world,
                                               const Eigen::Vector2d& pixel);

}  // namespace presight::calib
