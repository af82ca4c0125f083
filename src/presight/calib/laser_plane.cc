#include "presight/calib/laser_plane.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <random>
#include <string>

#include "presight/util/text.h"

namespace presight::calib {
namespace {

// Principal extents (standard deviations along the principal axes) of a point set, largest first.
Eigen::Vector3d PrincipalExtents(std::span<const Eigen::Vector3d> points) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) covariance += (p - centroid) * (p - centroid).transpose();
  covariance /= static_cast<double>(points.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  const Eigen::Vector3d values = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  return {values(2), values(1), values(0)};
}

LaserPlaneFit MakeFit(const Plane& plane, std::span<const Eigen::Vector3d> points, std::vector<int> inliers) {
  LaserPlaneFit fit{plane, 0.0, {}, std::move(inliers), std::vector<Eigen::Vector3d>(points.begin(), points.end())};
  fit.residuals_m.reserve(points.size());
  for (const Eigen::Vector3d& p : points) fit.residuals_m.push_back(plane.SignedDistance(p));
  double sum = 0.0;
  for (const int i : fit.inliers) sum += fit.residuals_m[i] * fit.residuals_m[i];
  fit.rms_m = fit.inliers.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(fit.inliers.size()));
  return fit;
}

std::vector<int> Inliers(const Plane& plane, std::span<const Eigen::Vector3d> points, double threshold) {
  std::vector<int> inliers;
  for (size_t i = 0; i < points.size(); ++i) {
    if (std::abs(plane.SignedDistance(points[i])) <= threshold) inliers.push_back(static_cast<int>(i));
  }
  return inliers;
}

}  // namespace

Status LaserObservationOptions::Validate() const {
  if (!(min_spread_ratio > 0.0 && min_spread_ratio < 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "min_spread_ratio = " + FormatShortest(min_spread_ratio) + " must lie in (0, 1)");
  }
  return OkStatus();
}

Status LaserRansacOptions::Validate() const {
  if (!(inlier_distance_m > 0.0 && std::isfinite(inlier_distance_m))) {
    return Error(ErrorCode::kInvalidArgument,
                 "inlier_distance_m = " + FormatShortest(inlier_distance_m) + " must be positive and finite");
  }
  if (iterations <= 0) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("iterations = %d must be positive", iterations));
  }
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "min_inlier_fraction = " + FormatShortest(min_inlier_fraction) + " must lie in [0, 1]");
  }
  return OkStatus();
}

Result<LaserPlaneFit> FitLaserPlaneToObservations(const CameraModel& camera,
                                                  std::span<const StripeObservation> observations,
                                                  const LaserObservationOptions& options) {
  PRESIGHT_TRY(options.Validate());
  if (Status s = camera.Validate(); !s.ok()) return s.error().WithContext("laser plane: camera");
  std::vector<Eigen::Vector3d> points;
  for (size_t k = 0; k < observations.size(); ++k) {
    const StripeObservation& observation = observations[k];
    for (size_t i = 0; i < observation.pixels.size(); ++i) {
      const Eigen::Vector2d& pixel = observation.pixels[i];
      if (!pixel.allFinite()) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("laser plane: pose %zu, stripe point %zu is not finite", k, i));
      }
      const std::optional<Eigen::Vector3d> ray = camera.UnprojectToRay(pixel);
      const std::optional<RayPlaneHit> hit =
          ray ? IntersectRayPlane(Ray3{Eigen::Vector3d::Zero(), *ray}, observation.target_plane_in_camera)
              : std::nullopt;
      if (!hit) {
        return Error(ErrorCode::kNoSolution,
                     StringPrintf("laser plane: pose %zu, stripe point %zu (%.2f, %.2f): its ray does not meet the "
                                  "target plane in front of the camera",
                                  k, i, pixel.x(), pixel.y()));
      }
      points.push_back(hit->point);
    }
  }
  if (points.size() < 3) {
    return Error(ErrorCode::kNoSolution,
                 StringPrintf("laser plane: %zu stripe points over %zu poses; at least 3 are needed", points.size(),
                              observations.size()));
  }
  const Eigen::Vector3d extents = PrincipalExtents(points);
  if (!(extents(1) > options.min_spread_ratio * extents(0))) {
    // Say why: one pose, or all targets in one plane, or stripes that happen to line up.
    bool all_coplanar = true;
    for (size_t k = 1; k < observations.size(); ++k) {
      const Plane& a = observations[0].target_plane_in_camera;
      const Plane& b = observations[k].target_plane_in_camera;
      const bool same = (a.normal() - b.normal()).norm() < 1e-6 && std::abs(a.offset() - b.offset()) < 1e-6;
      const bool flipped = (a.normal() + b.normal()).norm() < 1e-6 && std::abs(a.offset() + b.offset()) < 1e-6;
      all_coplanar = all_coplanar && (same || flipped);
    }
    std::string why = observations.size() == 1 ? "there is only one pose (0)"
                      : all_coplanar
                          ? StringPrintf("all %zu poses (0-%zu) put the target in the same plane", observations.size(),
                                         observations.size() - 1)
                          : StringPrintf("the stripes of poses 0-%zu lie on one line", observations.size() - 1);
    return Error(ErrorCode::kNoSolution,
                 "laser plane: the stripe points are collinear, so the light plane is not determined (" + why +
                     "); add poses with the target at another distance or tilt");
  }
  const std::optional<PlaneFit> fit = FitPlane(points);
  if (!fit) return Error(ErrorCode::kNoSolution, "laser plane: the stripe points do not determine a plane");
  std::vector<int> all(points.size());
  for (size_t i = 0; i < points.size(); ++i) all[i] = static_cast<int>(i);
  return MakeFit(fit->plane, points, std::move(all));
}

Result<LaserPlaneFit> FitLaserPlaneRobust(std::span<const Eigen::Vector3d> points, const LaserRansacOptions& options) {
  PRESIGHT_TRY(options.Validate());
  if (points.size() < 3) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("laser plane: %zu points; at least 3 are needed", points.size()));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("laser plane: point %zu is not finite", i));
    }
  }
  const Eigen::Vector3d extents = PrincipalExtents(points);
  if (!(extents(1) > 1e-9 * extents(0))) {
    return Error(ErrorCode::kNoSolution, "laser plane: the points are collinear, so the light plane is not determined");
  }

  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  std::vector<int> best_inliers;
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    const size_t a = pick(rng), b = pick(rng), c = pick(rng);
    if (a == b || b == c || a == c) continue;
    const std::optional<Plane> candidate = Plane::Through(points[a], points[b], points[c]);
    if (!candidate) continue;
    std::vector<int> inliers = Inliers(*candidate, points, options.inlier_distance_m);
    if (inliers.size() > best_inliers.size()) best_inliers = std::move(inliers);
  }
  if (best_inliers.size() < 3) {
    return Error(ErrorCode::kNoSolution, "laser plane: no three points agree on a plane within " +
                                             FormatShortest(options.inlier_distance_m) + " m");
  }
  // Refit on the inliers until the set no longer changes.
  std::optional<Plane> plane;
  for (int round = 0; round < 20; ++round) {
    std::vector<Eigen::Vector3d> selected;
    selected.reserve(best_inliers.size());
    for (const int i : best_inliers) selected.push_back(points[i]);
    const std::optional<PlaneFit> fit = FitPlane(selected);
    if (!fit) break;
    plane = fit->plane;
    std::vector<int> inliers = Inliers(*plane, points, options.inlier_distance_m);
    if (inliers == best_inliers || inliers.size() < 3) break;
    best_inliers = std::move(inliers);
  }
  if (!plane) return Error(ErrorCode::kNoSolution, "laser plane: the inliers are collinear");
  const double fraction = static_cast<double>(best_inliers.size()) / static_cast<double>(points.size());
  if (fraction < options.min_inlier_fraction) {
    return Error(ErrorCode::kNoSolution,
                 StringPrintf("laser plane: only %zu of %zu points (%.0f %%) lie within %s m of one plane; at least "
                              "%.0f %% must",
                              best_inliers.size(), points.size(), 100.0 * fraction,
                              FormatShortest(options.inlier_distance_m).c_str(), 100.0 * options.min_inlier_fraction));
  }
  return MakeFit(*plane, points, std::move(best_inliers));
}

Result<Eigen::Vector3d> TriangulateStripePixel(const CameraModel& camera, const Plane& laser_plane_in_camera,
                                               const Eigen::Vector2d& pixel) {
  const std::optional<Eigen::Vector3d> ray = camera.UnprojectToRay(pixel);
  if (!ray) {
    return Error(ErrorCode::kNoSolution,
                 StringPrintf("stripe pixel (%.2f, %.2f) cannot be undistorted", pixel.x(), pixel.y()));
  }
  const std::optional<RayPlaneHit> hit = IntersectRayPlane(Ray3{Eigen::Vector3d::Zero(), *ray}, laser_plane_in_camera);
  if (!hit) {
    return Error(ErrorCode::kNoSolution,
                 StringPrintf("the ray of stripe pixel (%.2f, %.2f) does not meet the laser plane in front of the "
                              "camera",
                              pixel.x(), pixel.y()));
  }
  return hit->point;
}

Result<Eigen::Vector3d> TriangulateStripePixel(const ProjectionMatrix& camera, const Plane& laser_plane_in_world,
                                               const Eigen::Vector2d& pixel) {
  if (!pixel.allFinite() || !camera.matrix().allFinite()) {
    return Error(ErrorCode::kInvalidArgument, "stripe triangulation: a NaN or infinite input");
  }
  Eigen::Matrix<double, 3, 4> system;
  system.topRows<2>() = camera.LinearConstraints(pixel);
  system.row(2) = laser_plane_in_world.coefficients().transpose();
  // Rows scaled to unit norm so that the singularity test is relative.
  for (int r = 0; r < 3; ++r) system.row(r).normalize();
  const Eigen::Matrix3d a = system.leftCols<3>();
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
  if (!(std::abs(a.determinant()) > 1e-12)) {
    return Error(
        ErrorCode::kNoSolution,
        StringPrintf("the ray of stripe pixel (%.2f, %.2f) is parallel to the laser plane", pixel.x(), pixel.y()));
  }
  const Eigen::Vector3d point = lu.solve(-system.col(3));
  if (!camera.Project(point)) {
    return Error(
        ErrorCode::kNoSolution,
        StringPrintf("stripe pixel (%.2f, %.2f) meets the laser plane behind the camera", pixel.x(), pixel.y()));
  }
  return point;
}

}  // namespace presight::calib
