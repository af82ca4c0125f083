// DLT: the 3x4 projection matrix of a camera from correspondences between known world points and
// their pixels, the calibration of the report's cameras (eqs. 1-2).
//
// Each correspondence (X, u) gives the two linear equations of eqs. 1-2 in the twelve entries a_ij of
// P, written as two rows of a 2n x 12 system A p = 0:
//
//   ( X~^T   0^T   -u X~^T ) p = 0,
//   ( 0^T    X~^T  -v X~^T ) p = 0,        X~ = (x, y, z, 1), p = (row 0, row 1, row 2 of P).
//
// Six points in general position fix P up to scale (11 degrees of freedom). The linear solution is the
// right singular vector of A for its smallest singular value, computed after Hartley's normalization of
// both point sets (centroid to the origin, mean distance sqrt(3) for the world points and sqrt(2) for
// the pixels), without which the system is badly conditioned. It is then refined by Levenberg-
// Marquardt on the reprojection error (the sum of squared pixel distances between observed and
// projected points), which is the maximum-likelihood estimate for Gaussian pixel noise.
//
// Degenerate configurations: world points on one plane (or one line) do not determine P (a plane
// gives only a homography; calibrate planar targets with chessboard.h instead). They are refused with
// a message saying so. Exact for noiseless data (tested: a known P is recovered to 1e-9 relative).
//
// Units: world points in metres (any length unit works, the result is in that unit), pixels in the
// convention of camera_model.h.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "presight/geometry/projection_matrix.h"
#include "presight/util/status.h"

namespace presight::calib {

// How the DLT is computed. Validate() names the bad field.
struct DltOptions {
  // Refine the linear solution by Levenberg-Marquardt on the reprojection error.
  bool refine = true;
  // The most Levenberg-Marquardt iterations; positive.
  int max_iterations = 100;
  // The world points count as coplanar (degenerate) when the smallest principal extent of their
  // normalized cloud is below this fraction of the largest; in (0, 1).
  double coplanarity_tolerance = 1e-6;

  Status Validate() const;
};

// What Dlt finds.
struct DltResult {
  // P, scaled so that (a31, a32, a33) is a unit vector and det M > 0 (ProjectionMatrix::Normalized).
  ProjectionMatrix projection;
  // P = scale K [R | t] (ProjectionMatrix::Decompose).
  ProjectionDecomposition decomposition;
  // observed - projected pixel of every correspondence, in input order (pixels).
  std::vector<Eigen::Vector2d> residuals_px;
  // sqrt(mean of |residual|^2) over the correspondences, pixels.
  double rms_px = 0.0;
  // The same for the linear solution before refinement.
  double linear_rms_px = 0.0;
  // Levenberg-Marquardt iterations run (0 without refinement).
  int iterations = 0;
};

// The projection matrix from points_in_world[i] seen at pixels[i]. Errors: kInvalidArgument when the
// spans differ in size, hold fewer than six correspondences, a non-finite value, or the options are
// invalid; kNoSolution when the world points are coplanar or collinear (degenerate for DLT), when the
// system does not fix a unique matrix, or when the fitted camera sees some points behind it (naming
// the first such point).
Result<DltResult> Dlt(std::span<const Eigen::Vector3d> points_in_world, std::span<const Eigen::Vector2d> pixels,
                      const DltOptions& options = {});

// observed - projected pixel for each correspondence, pixels. Points on or behind the principal plane of
// the camera get a residual of NaN. Precondition: the spans have equal sizes.
std::vector<Eigen::Vector2d> ProjectionResiduals(const ProjectionMatrix& camera,
                                                 std::span<const Eigen::Vector3d> points_in_world,
                                                 std::span<const Eigen::Vector2d> pixels);

}  // namespace presight::calib
