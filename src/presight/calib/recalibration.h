// Recalibration under sensor motion (seed 001 §4.2): the cameras ride on the robot, so each move of
// the arm changes their 3x4 matrices. Instead of calibrating again, the new matrices follow from the
// calibration at a reference pose, the known flange motion and the hand-eye transform.
//
// With P_ref = s K [camera_from_world_ref] (decomposed by ProjectionMatrix::Decompose), the hand-eye
// transform X = flange_from_camera and the flange poses F_ref, F_new = base_from_flange:
//
//   camera_new_from_camera_ref = X^-1 F_new^-1 F_ref X,
//   P_new = s K [camera_new_from_camera_ref * camera_from_world_ref].
//
// The world frame is that of the calibration (a target, the site); it need not be known relative to
// the robot base: the hand-eye transform turns the flange motion into the camera motion. The intrinsic
// matrix K is unchanged by the motion.
//
// A recalibration is checked by reprojecting known world points (targets fixed in the site) into the
// moved cameras: when the RMS residual exceeds a threshold, the calibration has drifted (a wrong
// hand-eye transform, a slipped camera, joint encoder errors) and a fresh calibration is due.
//
// Lengths in metres, pixels as in camera_model.h.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "presight/geometry/projection_matrix.h"
#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::calib {

// The 3x4 matrix of a camera rigidly mounted on the flange after the flange moved from
// base_from_flange_reference (where `at_reference` was calibrated) to base_from_flange_new. Errors:
// those of ProjectionMatrix::Decompose for a degenerate or non-finite matrix.
Result<ProjectionMatrix> MoveCamera(const ProjectionMatrix& at_reference, const Rigid3& flange_from_camera,
                                    const Rigid3& base_from_flange_reference, const Rigid3& base_from_flange_new);

// A stereo head on the flange: both cameras' matrices and hand-eye transforms.
struct StereoHead {
  ProjectionMatrix left;
  ProjectionMatrix right;
  Rigid3 flange_from_left_camera;
  Rigid3 flange_from_right_camera;
};

// Both cameras' matrices after the move (MoveCamera for each); the hand-eye transforms are kept.
Result<StereoHead> MoveStereoHead(const StereoHead& at_reference, const Rigid3& base_from_flange_reference,
                                  const Rigid3& base_from_flange_new);

// How well a camera matrix explains known world points.
struct ReprojectionCheck {
  std::vector<Eigen::Vector2d> residuals_px;  // observed - projected, pixels, in input order
  double rms_px = 0.0;                        // sqrt(mean |residual|^2)
  double max_px = 0.0;                        // the largest |residual|
  bool drifted = false;                       // rms_px > the threshold given
};

// Reprojects points_in_world into `camera` and compares with observed_pixels. `max_rms_px` is the
// threshold above which the calibration counts as drifted. Errors: kInvalidArgument when the spans
// differ in size or are empty, a value is not finite, or the threshold is not positive; kNoSolution when
// a point lies behind the camera (naming it).
Result<ReprojectionCheck> CheckReprojection(const ProjectionMatrix& camera,
                                            std::span<const Eigen::Vector3d> points_in_world,
                                            std::span<const Eigen::Vector2d> observed_pixels, double max_rms_px);

}  // namespace presight::calib
