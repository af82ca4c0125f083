#include "presight/calib/dlt.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <string>

#include "presight/util/text.h"

namespace presight::calib {
namespace {

using Matrix34 = ProjectionMatrix::Matrix34;
using Vector12 = Eigen::Matrix<double, 12, 1>;

// A similarity that moves `points` to their centroid and scales them to mean distance `target`.
template <int N>
Eigen::Matrix<double, N + 1, N + 1> NormalizingTransform(std::span<const Eigen::Matrix<double, N, 1>> points,
                                                         double target) {
  Eigen::Matrix<double, N, 1> centroid = Eigen::Matrix<double, N, 1>::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const auto& p : points) mean_distance += (p - centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  const double scale = mean_distance > 0.0 ? target / mean_distance : 1.0;
  Eigen::Matrix<double, N + 1, N + 1> t = Eigen::Matrix<double, N + 1, N + 1>::Identity();
  t.template topLeftCorner<N, N>() *= scale;
  t.template topRightCorner<N, 1>() = -scale * centroid;
  return t;
}

Matrix34 FromVector(const Vector12& p) {
  Matrix34 m;
  for (int r = 0; r < 3; ++r) m.row(r) = p.segment<4>(4 * r).transpose();
  return m;
}

Vector12 ToVector(const Matrix34& m) {
  Vector12 p;
  for (int r = 0; r < 3; ++r) p.segment<4>(4 * r) = m.row(r).transpose();
  return p;
}

double SumSquaredResiduals(const Matrix34& p, const std::vector<Eigen::Vector4d>& world,
                           const std::vector<Eigen::Vector2d>& image) {
  double sum = 0.0;
  for (size_t i = 0; i < world.size(); ++i) {
    const Eigen::Vector3d h = p * world[i];
    sum += (image[i] - h.head<2>() / h.z()).squaredNorm();
  }
  return sum;
}

// Levenberg-Marquardt (Marquardt's diagonal scaling) on the reprojection error of the normalized
// problem; the scale freedom of P is removed by keeping |p| = 1 after every step. Returns the number
// of iterations.
int RefineProjection(const std::vector<Eigen::Vector4d>& world, const std::vector<Eigen::Vector2d>& image,
                     int max_iterations, Matrix34* projection) {
  Vector12 p = ToVector(*projection).normalized();
  double cost = SumSquaredResiduals(FromVector(p), world, image);
  double lambda = -1.0;
  int iterations = 0;
  for (; iterations < max_iterations; ++iterations) {
    Eigen::Matrix<double, 12, 12> jtj = Eigen::Matrix<double, 12, 12>::Zero();
    Vector12 jtr = Vector12::Zero();
    const Matrix34 m = FromVector(p);
    for (size_t i = 0; i < world.size(); ++i) {
      const Eigen::Vector3d h = m * world[i];
      const double w = h.z();
      const Eigen::Vector2d projected = h.head<2>() / w;
      const Eigen::Vector2d r = image[i] - projected;
      // d(projected) / dp: row k of P enters through X~ / w; row 2 through -projected_k X~ / w.
      Eigen::Matrix<double, 2, 12> j = Eigen::Matrix<double, 2, 12>::Zero();
      const Eigen::RowVector4d x = world[i].transpose() / w;
      j.block<1, 4>(0, 0) = x;
      j.block<1, 4>(1, 4) = x;
      j.block<1, 4>(0, 8) = -projected.x() * x;
      j.block<1, 4>(1, 8) = -projected.y() * x;
      jtj += j.transpose() * j;
      jtr += j.transpose() * r;
    }
    if (lambda < 0.0) lambda = 1e-4 * jtj.diagonal().maxCoeff();
    bool improved = false;
    for (int attempt = 0; attempt < 20 && !improved; ++attempt) {
      Eigen::Matrix<double, 12, 12> damped = jtj;
      // The gauge direction p itself has no curvature; the damping term keeps the system regular.
      damped.diagonal() += lambda * (jtj.diagonal().array() + 1e-12 * jtj.diagonal().maxCoeff()).matrix();
      const Vector12 step = damped.ldlt().solve(jtr);
      if (!step.allFinite()) break;
      const Vector12 candidate = (p + step).normalized();
      const double candidate_cost = SumSquaredResiduals(FromVector(candidate), world, image);
      if (candidate_cost < cost) {
        const double decrease = cost - candidate_cost;
        p = candidate;
        cost = candidate_cost;
        lambda = std::max(lambda * 0.3, 1e-15 * jtj.diagonal().maxCoeff());
        improved = true;
        if (decrease <= 1e-14 * cost || step.norm() <= 1e-14) {
          *projection = FromVector(p);
          return iterations + 1;
        }
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  *projection = FromVector(p);
  return iterations;
}

double Rms(const std::vector<Eigen::Vector2d>& residuals) {
  double sum = 0.0;
  for (const Eigen::Vector2d& r : residuals) sum += r.squaredNorm();
  return std::sqrt(sum / static_cast<double>(residuals.size()));
}

}  // namespace

Status DltOptions::Validate() const {
  if (max_iterations <= 0) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("max_iterations = %d must be positive", max_iterations));
  }
  if (!(coplanarity_tolerance > 0.0 && coplanarity_tolerance < 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "coplanarity_tolerance = " + FormatShortest(coplanarity_tolerance) + " must lie in (0, 1)");
  }
  return OkStatus();
}

std::vector<Eigen::Vector2d> ProjectionResiduals(const ProjectionMatrix& camera,
                                                 std::span<const Eigen::Vector3d> points_in_world,
                                                 std::span<const Eigen::Vector2d> pixels) {
  PRESIGHT_CHECK(points_in_world.size() == pixels.size());
  std::vector<Eigen::Vector2d> residuals;
  residuals.reserve(pixels.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < pixels.size(); ++i) {
    const std::optional<Eigen::Vector2d> projected = camera.Project(points_in_world[i]);
    residuals.push_back(projected ? Eigen::Vector2d(pixels[i] - *projected) : Eigen::Vector2d(nan, nan));
  }
  return residuals;
}

Result<DltResult> Dlt(std::span<const Eigen::Vector3d> points_in_world, std::span<const Eigen::Vector2d> pixels,
                      const DltOptions& options) {
  PRESIGHT_TRY(options.Validate());
  if (points_in_world.size() != pixels.size()) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("DLT: %zu world points but %zu pixels", points_in_world.size(), pixels.size()));
  }
  const size_t n = pixels.size();
  if (n < 6) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("DLT needs at least 6 correspondences (11 unknowns, 2 equations each), got %zu", n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!points_in_world[i].allFinite() || !pixels[i].allFinite()) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("DLT: correspondence %zu has a NaN or infinite value", i));
    }
  }

  const Eigen::Matrix4d world_normalization = NormalizingTransform<3>(points_in_world, std::sqrt(3.0));
  const Eigen::Matrix3d image_normalization = NormalizingTransform<2>(pixels, std::sqrt(2.0));
  std::vector<Eigen::Vector4d> world(n);
  std::vector<Eigen::Vector2d> image(n);
  Eigen::MatrixXd centred(n, 3);
  for (size_t i = 0; i < n; ++i) {
    world[i] = world_normalization * points_in_world[i].homogeneous();
    image[i] = (image_normalization * pixels[i].homogeneous()).head<2>();
    centred.row(static_cast<Eigen::Index>(i)) = world[i].head<3>().transpose();
  }

  // Degeneracy of the world points: their principal extents.
  const Eigen::Vector3d extents = Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues();
  if (extents(1) <= options.coplanarity_tolerance * extents(0)) {
    return Error(ErrorCode::kNoSolution,
                 "DLT: the world points are collinear, which does not determine a projection matrix; use points "
                 "that span all three dimensions");
  }
  if (extents(2) <= options.coplanarity_tolerance * extents(0)) {
    return Error(ErrorCode::kNoSolution,
                 StringPrintf("DLT: the %zu world points are coplanar (thickness %.3g of their extent), which is "
                              "degenerate for DLT (a plane gives only a homography); add points off the plane or "
                              "calibrate a planar target with the chessboard calibration",
                              n, extents(2) / extents(0)));
  }

  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * static_cast<Eigen::Index>(n), 12);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Index r = 2 * static_cast<Eigen::Index>(i);
    const Eigen::RowVector4d x = world[i].transpose();
    a.block<1, 4>(r, 0) = x;
    a.block<1, 4>(r, 8) = -image[i].x() * x;
    a.block<1, 4>(r + 1, 4) = x;
    a.block<1, 4>(r + 1, 8) = -image[i].y() * x;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd singular = svd.singularValues();
  if (!(singular(10) > 1e-10 * singular(0))) {
    return Error(ErrorCode::kNoSolution,
                 "DLT: the correspondences do not determine a unique projection matrix (the null space of the "
                 "equations has more than one dimension)");
  }
  Matrix34 normalized = FromVector(svd.matrixV().col(11));

  DltResult result;
  const auto to_pixels = [&](const Matrix34& m) -> Matrix34 {
    return image_normalization.inverse() * m * world_normalization;
  };
  result.linear_rms_px = Rms(ProjectionResiduals(ProjectionMatrix(to_pixels(normalized)), points_in_world, pixels));
  if (options.refine) {
    Matrix34 refined = normalized;
    result.iterations = RefineProjection(world, image, options.max_iterations, &refined);
    normalized = refined;
  }
  const std::optional<ProjectionMatrix> scaled = ProjectionMatrix(to_pixels(normalized)).Normalized();
  if (!scaled) {
    return Error(ErrorCode::kNoSolution, "DLT: the fitted projection matrix has a zero third row");
  }
  result.projection = *scaled;
  PRESIGHT_ASSIGN_OR_RETURN(result.decomposition, result.projection.Decompose());
  result.residuals_px = ProjectionResiduals(result.projection, points_in_world, pixels);
  for (size_t i = 0; i < n; ++i) {
    if (!result.residuals_px[i].allFinite()) {
      return Error(ErrorCode::kNoSolution,
                   StringPrintf("DLT: correspondence %zu lies behind the fitted camera; the points cannot all be "
                                "seen by one pinhole camera",
                                i));
    }
  }
  result.rms_px = Rms(result.residuals_px);
  return result;
}

}  // namespace presight::calib
