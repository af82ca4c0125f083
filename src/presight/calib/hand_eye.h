// Hand-eye calibration: where a camera sits on the robot's gripper (eye in hand), from pairs of robot
// poses base_from_gripper_i and board poses camera_from_target_i, with the target fixed in the robot's
// world.
//
// The pose chain closes at every pose i:
//
//   base_from_target = base_from_gripper_i * gripper_from_camera * camera_from_target_i
//
// AX = XB (Tsai-Lenz and its successors) eliminates the unknown base_from_target through relative
// motions: A = base_from_gripper_j^-1 base_from_gripper_i, B = camera_from_target_j camera_from_target_i^-1,
// X = gripper_from_camera. AX = ZB (robot-world-hand-eye; Shah, Li) solves the absolute form for
// X = gripper_from_camera and Z = base_from_target together. OpenCV's cv::calibrateHandEye (Tsai, Park,
// Horaud, Andreff, Daniilidis) and cv::calibrateRobotWorldHandEye (Shah, Li) give the starting points.
//
// Every method's solution is then refined with Ceres over gripper_from_camera and base_from_target
// (rotations as angle-axis), minimising per pose the closure error
//
//   E_i = base_from_target^-1 * base_from_gripper_i * gripper_from_camera * camera_from_target_i
//
// as the residual (Log(R(E_i)) / rotation_sigma_rad, t(E_i) / translation_sigma_m), or, when the board
// corners and the camera's intrinsics are given, the reprojection error of the corners through
// camera_from_target = gripper_from_camera^-1 base_from_gripper_i^-1 base_from_target (pixels /
// pixel_sigma). The solution with the lowest refined cost wins; all methods' residuals are reported.
//
// Residuals per pose: rotation_residual_deg = the angle of E_i, translation_residual_m = |t(E_i)| (the
// distance between the target's origin as seen through pose i and its fitted place, metres). Outlier
// poses (score sqrt((rot/sigma_r)^2 + (t/sigma_t)^2) above outlier_factor x the median and above
// min_outlier_score) are removed one at a time, worst first, and the problem solved again.
//
// Degenerate input is refused with what to add: fewer than 3 poses; no two poses whose relative
// rotation exceeds min_rotation_deg; relative rotations all about one axis (within min_axis_angle_deg),
// which leaves the translation along that axis undetermined.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::calib {

// The starting-point methods.
enum class HandEyeMethod { kTsai, kPark, kHoraud, kAndreff, kDaniilidis, kShah, kLi };

// "tsai", "park", "horaud", "andreff", "daniilidis", "shah", "li".
std::string HandEyeMethodName(HandEyeMethod method);

// The board seen in every pose, for the reprojection cost.
struct HandEyeBoardObservations {
  CameraModel camera;                                    // intrinsics of the camera on the gripper
  std::vector<Eigen::Vector3d> corners_in_target;        // board corners in the target frame, metres
  std::vector<std::vector<Eigen::Vector2d>> corners_px;  // per pose: the corners detected, pixels
};

struct HandEyeOptions {
  bool refine = true;                // run the Ceres refinement (otherwise report the closed forms)
  double rotation_sigma_rad = 1e-3;  // the rotation error that weighs as much as translation_sigma_m
  double translation_sigma_m = 1e-3;
  double pixel_sigma = 0.5;  // corner noise for the reprojection cost, pixels
  bool reject_outliers = true;
  double outlier_factor = 4.0;          // score above this times the median score ...
  double min_outlier_score = 5.0;       // ... and above this (in sigmas) is an outlier
  double max_rejected_fraction = 0.34;  // reject at most this share of the poses
  double min_rotation_deg = 10.0;       // a relative rotation below this does not count
  double min_axis_angle_deg = 10.0;     // two rotation axes closer than this are about parallel
  int min_poses = 3;

  // kInvalidArgument naming the field: "rotation_sigma_rad = 0 must be positive".
  Status Validate() const;
};

struct PoseResidual {
  double rotation_residual_deg = 0.0;
  double translation_residual_m = 0.0;
};

// One method's outcome.
struct HandEyeMethodResult {
  HandEyeMethod method = HandEyeMethod::kTsai;
  bool solved = false;                         // false when OpenCV failed or returned non-finite values
  std::string error;                           // why, when not solved
  double initial_rotation_residual_deg = 0.0;  // RMS over poses of the closed-form solution
  double initial_translation_residual_m = 0.0;
  double rotation_residual_deg = 0.0;  // RMS over poses after refinement
  double translation_residual_m = 0.0;
  double cost = 0.0;  // the refined cost (half the sum of squared weighted residuals)
};

struct HandEyeResult {
  Rigid3 gripper_from_camera;
  Rigid3 base_from_target;                      // estimated in both modes (AX = XB: from the chain after the solve)
  HandEyeMethod method = HandEyeMethod::kTsai;  // the winning method
  double rotation_residual_deg = 0.0;           // RMS over the poses kept
  double translation_residual_m = 0.0;          // RMS over the poses kept
  double reprojection_rms_px = 0.0;             // with board observations: RMS corner error; 0 otherwise
  std::vector<PoseResidual> per_pose;           // per input pose, rejected ones included
  std::vector<HandEyeMethodResult> methods;     // every method tried (final pose set)
  std::vector<int> rejected;                    // indices of the rejected poses (input order)
  std::vector<std::string> rejected_names;      // their names
};

// AX = XB. `base_from_gripper[i]` and `camera_from_target[i]` are one pose; `names` (optional, same
// length) label poses in messages. `board` (optional) turns on the reprojection cost. Errors
// (kInvalidArgument or kNoSolution) as described at the top of this file, e.g. "all relative rotations
// are about one axis (within 10 deg): add poses rotated about a different axis by > 10 deg".
Result<HandEyeResult> CalibrateHandEye(const std::vector<Rigid3>& base_from_gripper,
                                       const std::vector<Rigid3>& camera_from_target,
                                       const HandEyeOptions& options = {}, const std::vector<std::string>& names = {},
                                       const HandEyeBoardObservations* board = nullptr);

// AX = ZB: the same input, gripper_from_camera and base_from_target solved together (Shah, Li).
Result<HandEyeResult> CalibrateRobotWorldHandEye(const std::vector<Rigid3>& base_from_gripper,
                                                 const std::vector<Rigid3>& camera_from_target,
                                                 const HandEyeOptions& options = {},
                                                 const std::vector<std::string>& names = {},
                                                 const HandEyeBoardObservations* board = nullptr);

// Checks that the robot poses determine a hand-eye solution (count, rotation size, two axes); the error
// says what to add.
Status CheckHandEyeMotion(const std::vector<Rigid3>& base_from_gripper, const HandEyeOptions& options = {});

// The per-pose closure residuals of a solution (see the top of the file).
std::vector<PoseResidual> HandEyeResiduals(const std::vector<Rigid3>& base_from_gripper,
                                           const std::vector<Rigid3>& camera_from_target,
                                           const Rigid3& gripper_from_camera, const Rigid3& base_from_target);

}  // namespace presight::calib
