#include "presight/calib/bilinear.h"

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "presight/geometry/rotation.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

double Det(const Eigen::RowVector4d& r1, const Eigen::RowVector4d& r2, const Eigen::RowVector4d& r3,
           const Eigen::RowVector4d& r4) {
  Eigen::Matrix4d m;
  m << r1, r2, r3, r4;
  return m.determinant();
}

// A point where the right stripe meets the epipolar line; `segment` is the index of the stripe point
// it lies at or after.
struct Crossing {
  Eigen::Vector2d pixel;
  int segment = 0;
};

}  // namespace

Result<BilinearConstraint> BilinearConstraint::FromProjections(const ProjectionMatrix& camera_1,
                                                               const ProjectionMatrix& camera_2) {
  if (!camera_1.matrix().allFinite() || !camera_2.matrix().allFinite()) {
    return Error(ErrorCode::kInvalidArgument, "bilinear constraint: a projection matrix has a NaN or infinite entry");
  }
  const double norm_1 = camera_1.matrix().norm();
  const double norm_2 = camera_2.matrix().norm();
  if (!(norm_1 > 0.0 && norm_2 > 0.0)) {
    return Error(ErrorCode::kInvalidArgument, "bilinear constraint: a projection matrix is zero");
  }
  const ProjectionMatrix::Matrix34 p1 = camera_1.matrix() / norm_1;
  const ProjectionMatrix::Matrix34 p2 = camera_2.matrix() / norm_2;
  const Eigen::RowVector4d a1 = p1.row(0), b1 = p1.row(1), c1 = p1.row(2);
  const Eigen::RowVector4d a2 = p2.row(0), b2 = p2.row(1), c2 = p2.row(2);
  Coefficients m;
  m(0) = Det(c1, b1, c2, b2);   // x1 x2
  m(1) = Det(a1, c1, a2, c2);   // y1 y2
  m(2) = Det(c1, b1, a2, c2);   // x1 y2
  m(3) = Det(a1, c1, c2, b2);   // x2 y1
  m(4) = -Det(c1, b1, a2, b2);  // x1
  m(5) = -Det(a1, b1, c2, b2);  // x2
  m(6) = -Det(a1, c1, a2, b2);  // y1
  m(7) = -Det(a1, b1, a2, c2);  // y2
  m(8) = Det(a1, b1, a2, b2);   // 1
  const double norm = m.norm();
  if (!(norm > 1e-12)) {
    return Error(ErrorCode::kNoSolution,
                 "bilinear constraint: every coefficient vanishes; the two cameras share their centre, so there is "
                 "no epipolar geometry");
  }
  return BilinearConstraint(m / norm);
}

Eigen::Matrix3d BilinearConstraint::FundamentalMatrix() const {
  Eigen::Matrix3d f;
  f << m_(0), m_(3), m_(5), m_(2), m_(1), m_(7), m_(4), m_(6), m_(8);
  return f;
}

double BilinearConstraint::Evaluate(const Eigen::Vector2d& pixel_1, const Eigen::Vector2d& pixel_2) const {
  const double x1 = pixel_1.x(), y1 = pixel_1.y(), x2 = pixel_2.x(), y2 = pixel_2.y();
  return x1 * x2 * m_(0) + y1 * y2 * m_(1) + x1 * y2 * m_(2) + x2 * y1 * m_(3) + x1 * m_(4) + x2 * m_(5) + y1 * m_(6) +
         y2 * m_(7) + m_(8);
}

std::optional<Line2> BilinearConstraint::EpipolarLineInImage2(const Eigen::Vector2d& pixel_1) const {
  return Line2::FromCoefficients(FundamentalMatrix() * pixel_1.homogeneous());
}

std::optional<Line2> BilinearConstraint::EpipolarLineInImage1(const Eigen::Vector2d& pixel_2) const {
  return Line2::FromCoefficients(FundamentalMatrix().transpose() * pixel_2.homogeneous());
}

double BilinearConstraint::EpipolarDistanceInImage2(const Eigen::Vector2d& pixel_1,
                                                    const Eigen::Vector2d& pixel_2) const {
  const std::optional<Line2> line = EpipolarLineInImage2(pixel_1);
  if (!line) return std::numeric_limits<double>::infinity();
  return std::abs(line->SignedDistance(pixel_2));
}

Result<Eigen::Matrix3d> FundamentalFromProjections(const ProjectionMatrix& camera_1, const ProjectionMatrix& camera_2) {
  if (!camera_1.matrix().allFinite() || !camera_2.matrix().allFinite()) {
    return Error(ErrorCode::kInvalidArgument, "fundamental matrix: a projection matrix has a NaN or infinite entry");
  }
  const std::optional<Eigen::Vector3d> centre_1 = camera_1.CameraCentreInWorld();
  if (!centre_1) {
    return Error(ErrorCode::kNoSolution, "fundamental matrix: camera 1 has no finite centre");
  }
  const Eigen::Vector3d epipole_2 = camera_2.matrix() * centre_1->homogeneous();
  const Eigen::Matrix<double, 4, 3> pseudo_inverse =
      camera_1.matrix().completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::Matrix3d f = Skew(epipole_2) * camera_2.matrix() * pseudo_inverse;
  const double norm = f.norm();
  if (!(norm > 1e-12 * camera_2.matrix().norm() * camera_2.matrix().norm())) {
    return Error(ErrorCode::kNoSolution,
                 "fundamental matrix: the cameras share their centre, so there is no epipolar geometry");
  }
  return Eigen::Matrix3d(f / norm);
}

Status StripeMatchOptions::Validate() const {
  if (!(max_epipolar_distance_px >= 0.0 && std::isfinite(max_epipolar_distance_px))) {
    return Error(ErrorCode::kInvalidArgument, "max_epipolar_distance_px = " + FormatShortest(max_epipolar_distance_px) +
                                                  " must be non-negative and finite");
  }
  if (!(max_gap_px > 0.0 && std::isfinite(max_gap_px))) {
    return Error(ErrorCode::kInvalidArgument,
                 "max_gap_px = " + FormatShortest(max_gap_px) + " must be positive and finite");
  }
  if (!(min_depth_m >= 0.0 && std::isfinite(min_depth_m))) {
    return Error(ErrorCode::kInvalidArgument,
                 "min_depth_m = " + FormatShortest(min_depth_m) + " must be non-negative and finite");
  }
  if (!(max_depth_m > min_depth_m)) {
    return Error(ErrorCode::kInvalidArgument, "max_depth_m = " + FormatShortest(max_depth_m) +
                                                  " must exceed min_depth_m = " + FormatShortest(min_depth_m));
  }
  return OkStatus();
}

Result<StripeMatchResult> MatchStripe(const ProjectionMatrix& camera_1, const ProjectionMatrix& camera_2,
                                      std::span<const Eigen::Vector2d> left_pixels,
                                      std::span<const Eigen::Vector2d> right_pixels,
                                      const StripeMatchOptions& options) {
  PRESIGHT_TRY(options.Validate());
  for (size_t i = 0; i < left_pixels.size(); ++i) {
    if (!left_pixels[i].allFinite()) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("stripe matching: left point %zu is not finite", i));
    }
  }
  for (size_t j = 0; j < right_pixels.size(); ++j) {
    if (!right_pixels[j].allFinite()) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("stripe matching: right point %zu is not finite", j));
    }
  }
  PRESIGHT_ASSIGN_OR_RETURN(const BilinearConstraint constraint,
                            BilinearConstraint::FromProjections(camera_1, camera_2));
  const std::optional<ProjectionMatrix> depth_camera = camera_1.Normalized();
  if (!depth_camera) {
    return Error(ErrorCode::kInvalidArgument, "stripe matching: camera 1 has a zero third row");
  }

  const int num_right = static_cast<int>(right_pixels.size());
  std::vector<bool> joined(num_right > 0 ? num_right - 1 : 0);
  for (int j = 0; j + 1 < num_right; ++j) {
    joined[j] = (right_pixels[j + 1] - right_pixels[j]).norm() <= options.max_gap_px;
  }

  StripeMatchResult result;
  std::optional<double> previous_depth;
  std::vector<double> distance(num_right);
  std::vector<Crossing> crossings;
  std::vector<StripeMatch> candidates;
  for (size_t i = 0; i < left_pixels.size(); ++i) {
    const std::optional<Line2> line = constraint.EpipolarLineInImage2(left_pixels[i]);
    if (!line) {
      ++result.num_no_crossing;
      continue;
    }
    for (int j = 0; j < num_right; ++j) distance[j] = line->SignedDistance(right_pixels[j]);

    // Crossings of the stripe polyline with the line, then stripe points close to it that no crossing
    // accounts for (an end of the stripe, or a point beside a gap).
    crossings.clear();
    std::vector<bool> near_crossing(num_right, false);
    for (int j = 0; j + 1 < num_right; ++j) {
      if (!joined[j]) continue;
      const double d0 = distance[j], d1 = distance[j + 1];
      if ((d0 > 0.0 && d1 > 0.0) || (d0 < 0.0 && d1 < 0.0)) continue;
      const double t = d0 == d1 ? 0.0 : d0 / (d0 - d1);
      crossings.push_back({right_pixels[j] + t * (right_pixels[j + 1] - right_pixels[j]), j});
      near_crossing[j] = near_crossing[j + 1] = true;
    }
    for (int j = 0; j < num_right; ++j) {
      if (!near_crossing[j] && std::abs(distance[j]) <= options.max_epipolar_distance_px) {
        crossings.push_back({right_pixels[j], j});
      }
    }
    // One crossing seen twice (the line passes through a stripe point, or noise makes the stripe zigzag
    // across it between neighbours) is merged into one.
    std::sort(crossings.begin(), crossings.end(),
              [](const Crossing& a, const Crossing& b) { return a.segment < b.segment; });
    std::vector<Crossing> merged;
    for (const Crossing& c : crossings) {
      if (!merged.empty() && c.segment - merged.back().segment <= 2 &&
          (c.pixel - merged.back().pixel).norm() <= options.max_gap_px) {
        merged.back().pixel = 0.5 * (merged.back().pixel + c.pixel);
        merged.back().segment = c.segment;
        continue;
      }
      merged.push_back(c);
    }
    if (merged.empty()) {
      ++result.num_no_crossing;
      continue;
    }

    candidates.clear();
    for (const Crossing& c : merged) {
      const Result<Eigen::Vector3d> point = Triangulate(camera_1, left_pixels[i], camera_2, c.pixel);
      if (!point.ok()) continue;
      const double depth = depth_camera->matrix().row(2).dot(point->homogeneous());
      if (!(depth >= options.min_depth_m && depth <= options.max_depth_m)) continue;
      candidates.push_back({static_cast<int>(i), left_pixels[i], c.pixel, *point, depth});
    }
    if (candidates.empty()) {
      ++result.num_out_of_range;
      continue;
    }
    if (candidates.size() > 1) {
      if (options.ambiguity == StripeAmbiguity::kReject || !previous_depth) {
        ++result.num_ambiguous;
        continue;
      }
      size_t best = 0;
      for (size_t k = 1; k < candidates.size(); ++k) {
        if (std::abs(candidates[k].depth_m - *previous_depth) < std::abs(candidates[best].depth_m - *previous_depth)) {
          best = k;
        }
      }
      candidates[0] = candidates[best];
    }
    previous_depth = candidates[0].depth_m;
    result.matches.push_back(candidates[0]);
  }
  return result;
}

}  // namespace presight::calib
