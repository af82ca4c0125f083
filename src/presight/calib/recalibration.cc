#include "presight/calib/recalibration.h"

#include <algorithm>
#include <cmath>

#include "presight/calib/dlt.h"
#include "presight/util/text.h"

namespace presight::calib {

Result<ProjectionMatrix> MoveCamera(const ProjectionMatrix& at_reference, const Rigid3& flange_from_camera,
                                    const Rigid3& base_from_flange_reference, const Rigid3& base_from_flange_new) {
  PRESIGHT_ASSIGN_OR_RETURN(const ProjectionDecomposition reference, at_reference.Decompose());
  const Rigid3 camera_new_from_camera_reference =
      flange_from_camera.Inverse() * base_from_flange_new.Inverse() * base_from_flange_reference * flange_from_camera;
  const Rigid3 camera_new_from_world = camera_new_from_camera_reference * reference.camera_from_world;
  return ProjectionMatrix(reference.scale *
                          ProjectionMatrix::FromCamera(reference.intrinsic_matrix, camera_new_from_world).matrix());
}

Result<StereoHead> MoveStereoHead(const StereoHead& at_reference, const Rigid3& base_from_flange_reference,
                                  const Rigid3& base_from_flange_new) {
  StereoHead moved = at_reference;
  Result<ProjectionMatrix> left = MoveCamera(at_reference.left, at_reference.flange_from_left_camera,
                                             base_from_flange_reference, base_from_flange_new);
  if (!left.ok()) return left.error().WithContext("left camera");
  Result<ProjectionMatrix> right = MoveCamera(at_reference.right, at_reference.flange_from_right_camera,
                                              base_from_flange_reference, base_from_flange_new);
  if (!right.ok()) return right.error().WithContext("right camera");
  moved.left = *left;
  moved.right = *right;
  return moved;
}

Result<ReprojectionCheck> CheckReprojection(const ProjectionMatrix& camera,
                                            std::span<const Eigen::Vector3d> points_in_world,
                                            std::span<const Eigen::Vector2d> observed_pixels, double max_rms_px) {
  if (points_in_world.size() != observed_pixels.size()) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("reprojection check: %zu world points but %zu pixels",
                                                           points_in_world.size(), observed_pixels.size()));
  }
  if (points_in_world.empty()) {
    return Error(ErrorCode::kInvalidArgument, "reprojection check: no points");
  }
  if (!(max_rms_px > 0.0 && std::isfinite(max_rms_px))) {
    return Error(ErrorCode::kInvalidArgument,
                 "reprojection check: threshold " + FormatShortest(max_rms_px) + " px must be positive and finite");
  }
  for (size_t i = 0; i < points_in_world.size(); ++i) {
    if (!points_in_world[i].allFinite() || !observed_pixels[i].allFinite()) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("reprojection check: point %zu is not finite", i));
    }
  }
  ReprojectionCheck check;
  check.residuals_px = ProjectionResiduals(camera, points_in_world, observed_pixels);
  double sum = 0.0;
  for (size_t i = 0; i < check.residuals_px.size(); ++i) {
    const Eigen::Vector2d& r = check.residuals_px[i];
    if (!r.allFinite()) {
      return Error(ErrorCode::kNoSolution, StringPrintf("reprojection check: point %zu lies behind the camera", i));
    }
    sum += r.squaredNorm();
    check.max_px = std::max(check.max_px, r.norm());
  }
  check.rms_px = std::sqrt(sum / static_cast<double>(check.residuals_px.size()));
  check.drifted = check.rms_px > max_rms_px;
  return check;
}

}  // namespace presight::calib
