#include "presight/calib/hand_eye.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <span>

#include "presight/geometry/rotation.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

constexpr HandEyeMethod kAxxbMethods[] = {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud,
                                          HandEyeMethod::kAndreff, HandEyeMethod::kDaniilidis};
constexpr HandEyeMethod kAxzbMethods[] = {HandEyeMethod::kShah, HandEyeMethod::kLi};

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

void ToCv(const std::vector<Rigid3>& poses, std::vector<cv::Mat>& rotations, std::vector<cv::Mat>& translations) {
  rotations.clear();
  translations.clear();
  for (const Rigid3& pose : poses) {
    cv::Mat r;
    cv::Mat t;
    cv::eigen2cv(pose.RotationMatrix(), r);
    cv::eigen2cv(pose.translation(), t);
    rotations.push_back(r);
    translations.push_back(t);
  }
}

Result<Rigid3> FromCv(const cv::Mat& r, const cv::Mat& t) {
  if (r.rows != 3 || r.cols != 3 || t.total() != 3) return Error(ErrorCode::kNoSolution, "no solution returned");
  cv::Mat r64;
  cv::Mat t64;
  r.convertTo(r64, CV_64F);
  t.convertTo(t64, CV_64F);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r64.at<double>(i, j);
    m(i, 3) = t64.at<double>(i);
  }
  if (!m.allFinite()) return Error(ErrorCode::kNoSolution, "non-finite solution");
  // The closed forms return rotations orthonormal to about 1e-6; project onto SO(3).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  if (rotation.determinant() < 0.0) return Error(ErrorCode::kNoSolution, "a reflection instead of a rotation");
  if ((rotation - m.topLeftCorner<3, 3>()).norm() > 1e-2) {
    return Error(ErrorCode::kNoSolution, "the rotation returned is not orthonormal");
  }
  return Rigid3(Eigen::Quaterniond(rotation), m.block<3, 1>(0, 3));
}

// The average of base_from_gripper_i * gripper_from_camera * camera_from_target_i over the poses.
Rigid3 MeanBaseFromTarget(const std::vector<Rigid3>& base_from_gripper, const std::vector<Rigid3>& camera_from_target,
                          const Rigid3& gripper_from_camera) {
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
  Eigen::Vector4d reference = Eigen::Vector4d::Zero();
  for (std::size_t i = 0; i < base_from_gripper.size(); ++i) {
    const Rigid3 base_from_target = base_from_gripper[i] * gripper_from_camera * camera_from_target[i];
    Eigen::Vector4d q = base_from_target.rotation().coeffs();
    if (i == 0) reference = q;
    if (q.dot(reference) < 0.0) q = -q;
    q_sum += q;
    t_sum += base_from_target.translation();
  }
  const double n = static_cast<double>(base_from_gripper.size());
  return Rigid3(Eigen::Quaterniond(q_sum(3), q_sum(0), q_sum(1), q_sum(2)), t_sum / n);
}

template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

template <typename T>
Mat3<T> RotationOf(const T* angle_axis) {
  Mat3<T> r;
  ceres::AngleAxisToRotationMatrix(angle_axis, ceres::ColumnMajorAdapter3x3(r.data()));
  return r;
}

// The closure error E_i = Z^-1 G_i X C_i as (angle-axis / sigma_r, translation / sigma_t).
struct PoseChainCost {
  PoseChainCost(const Rigid3& base_from_gripper, const Rigid3& camera_from_target, double rotation_sigma_rad,
                double translation_sigma_m)
      : rg(base_from_gripper.RotationMatrix()),
        tg(base_from_gripper.translation()),
        rc(camera_from_target.RotationMatrix()),
        tc(camera_from_target.translation()),
        inv_sigma_r(1.0 / rotation_sigma_rad),
        inv_sigma_t(1.0 / translation_sigma_m) {}

  template <typename T>
  bool operator()(const T* gripper_from_camera, const T* base_from_target, T* residual) const {
    const Mat3<T> rx = RotationOf(gripper_from_camera);
    const Mat3<T> rz = RotationOf(base_from_target);
    const Vec3<T> tx(gripper_from_camera[3], gripper_from_camera[4], gripper_from_camera[5]);
    const Vec3<T> tz(base_from_target[3], base_from_target[4], base_from_target[5]);
    const Mat3<T> rgt = rg.cast<T>();
    const Mat3<T> re = rz.transpose() * rgt * rx * rc.cast<T>();
    const Vec3<T> te = rz.transpose() * (rgt * (rx * tc.cast<T>() + tx) + tg.cast<T>() - tz);
    T angle_axis[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(re.data()), angle_axis);
    for (int k = 0; k < 3; ++k) {
      residual[k] = angle_axis[k] * inv_sigma_r;
      residual[k + 3] = te(k) * inv_sigma_t;
    }
    return true;
  }

  Eigen::Matrix3d rg;
  Eigen::Vector3d tg;
  Eigen::Matrix3d rc;
  Eigen::Vector3d tc;
  double inv_sigma_r;
  double inv_sigma_t;
};

// One board corner seen at pose i: the corner in the target frame through
// camera_from_target = X^-1 G_i^-1 Z, compared with the observed corner undistorted to ideal normalized
// coordinates and scaled back to pixels by fx, fy.
struct ReprojectionCost {
  ReprojectionCost(const Rigid3& base_from_gripper, const Eigen::Vector3d& corner_in_target,
                   const Eigen::Vector2d& normalized, double fx, double fy, double pixel_sigma)
      : rg(base_from_gripper.RotationMatrix()),
        tg(base_from_gripper.translation()),
        p(corner_in_target),
        xy(normalized),
        sx(fx / pixel_sigma),
        sy(fy / pixel_sigma) {}

  template <typename T>
  bool operator()(const T* gripper_from_camera, const T* base_from_target, T* residual) const {
    const Mat3<T> rx = RotationOf(gripper_from_camera);
    const Mat3<T> rz = RotationOf(base_from_target);
    const Vec3<T> tx(gripper_from_camera[3], gripper_from_camera[4], gripper_from_camera[5]);
    const Vec3<T> tz(base_from_target[3], base_from_target[4], base_from_target[5]);
    const Vec3<T> in_base = rz * p.cast<T>() + tz;
    const Vec3<T> in_gripper = rg.cast<T>().transpose() * (in_base - tg.cast<T>());
    const Vec3<T> in_camera = rx.transpose() * (in_gripper - tx);
    if (in_camera.z() <= T(1e-9)) return false;
    residual[0] = (in_camera.x() / in_camera.z() - T(xy.x())) * sx;
    residual[1] = (in_camera.y() / in_camera.z() - T(xy.y())) * sy;
    return true;
  }

  Eigen::Matrix3d rg;
  Eigen::Vector3d tg;
  Eigen::Vector3d p;
  Eigen::Vector2d xy;
  double sx;
  double sy;
};

void ToParameters(const Rigid3& pose, double* out) {
  const Eigen::Vector3d w = RotationLog(pose.rotation());
  const Eigen::Vector3d& t = pose.translation();
  for (int k = 0; k < 3; ++k) {
    out[k] = w(k);
    out[k + 3] = t(k);
  }
}

Rigid3 FromParameters(const double* p) {
  return Rigid3(RotationExp(Eigen::Vector3d(p[0], p[1], p[2])), Eigen::Vector3d(p[3], p[4], p[5]));
}

struct Problem {
  const std::vector<Rigid3>& base_from_gripper;
  const std::vector<Rigid3>& camera_from_target;
  const HandEyeOptions& options;
  const HandEyeBoardObservations* board;
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> normalized;  // per input pose, per corner
};

struct Solution {
  Rigid3 gripper_from_camera;
  Rigid3 base_from_target;
  double cost = 0.0;
};

// Builds the cost over the active poses; `x` and `z` are the parameter blocks.
void AddResiduals(const Problem& problem, const std::vector<int>& active, double* x, double* z,
                  ceres::Problem& ceres_problem) {
  for (int i : active) {
    const auto index = static_cast<std::size_t>(i);
    if (problem.board != nullptr) {
      const CameraModel& camera = problem.board->camera;
      for (std::size_t k = 0; k < problem.board->corners_in_target.size(); ++k) {
        const std::optional<Eigen::Vector3d>& n = problem.normalized[index][k];
        if (!n) continue;
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 6, 6>(
            new ReprojectionCost(problem.base_from_gripper[index], problem.board->corners_in_target[k], n->head<2>(),
                                 camera.fx, camera.fy, problem.options.pixel_sigma));
        ceres_problem.AddResidualBlock(cost, nullptr, x, z);
      }
    } else {
      auto* cost = new ceres::AutoDiffCostFunction<PoseChainCost, 6, 6, 6>(
          new PoseChainCost(problem.base_from_gripper[index], problem.camera_from_target[index],
                            problem.options.rotation_sigma_rad, problem.options.translation_sigma_m));
      ceres_problem.AddResidualBlock(cost, nullptr, x, z);
    }
  }
}

double EvaluateCost(const Problem& problem, const std::vector<int>& active, const Solution& s) {
  double x[6];
  double z[6];
  ToParameters(s.gripper_from_camera, x);
  ToParameters(s.base_from_target, z);
  ceres::Problem ceres_problem;
  AddResiduals(problem, active, x, z, ceres_problem);
  double cost = 0.0;
  ceres_problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

Solution Refine(const Problem& problem, const std::vector<int>& active, const Solution& start) {
  double x[6];
  double z[6];
  ToParameters(start.gripper_from_camera, x);
  ToParameters(start.base_from_target, z);
  ceres::Problem ceres_problem;
  AddResiduals(problem, active, x, z, ceres_problem);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 100;
  solver_options.function_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);
  Solution out{FromParameters(x), FromParameters(z), summary.final_cost};
  if (!std::isfinite(out.cost) || summary.final_cost > summary.initial_cost) {
    out = start;
    out.cost = summary.initial_cost;
  }
  return out;
}

void RmsOf(const std::vector<PoseResidual>& residuals, const std::vector<int>& active, double* rotation_deg,
           double* translation_m) {
  double r = 0.0;
  double t = 0.0;
  for (int i : active) {
    r += std::pow(residuals[static_cast<std::size_t>(i)].rotation_residual_deg, 2);
    t += std::pow(residuals[static_cast<std::size_t>(i)].translation_residual_m, 2);
  }
  const double n = std::max<double>(1.0, static_cast<double>(active.size()));
  *rotation_deg = std::sqrt(r / n);
  *translation_m = std::sqrt(t / n);
}

template <typename T>
std::vector<T> Select(const std::vector<T>& values, const std::vector<int>& active) {
  std::vector<T> out;
  out.reserve(active.size());
  for (int i : active) out.push_back(values[static_cast<std::size_t>(i)]);
  return out;
}

// The closed-form solution of one method on the active poses.
Result<Solution> ClosedForm(HandEyeMethod method, const Problem& problem, const std::vector<int>& active) {
  const std::vector<Rigid3> g = Select(problem.base_from_gripper, active);
  const std::vector<Rigid3> c = Select(problem.camera_from_target, active);
  cv::Mat r_x;
  cv::Mat t_x;
  try {
    if (method == HandEyeMethod::kShah || method == HandEyeMethod::kLi) {
      std::vector<Rigid3> gripper_from_base;
      for (const Rigid3& pose : g) gripper_from_base.push_back(pose.Inverse());
      std::vector<cv::Mat> r_cam, t_cam, r_base, t_base;
      ToCv(c, r_cam, t_cam);
      ToCv(gripper_from_base, r_base, t_base);
      cv::Mat r_z;
      cv::Mat t_z;
      cv::calibrateRobotWorldHandEye(
          r_cam, t_cam, r_base, t_base, r_z, t_z, r_x, t_x,
          method == HandEyeMethod::kShah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI);
      // OpenCV returns target_from_base (wTb) and camera_from_gripper (cTg).
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 target_from_base, FromCv(r_z, t_z));
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 camera_from_gripper, FromCv(r_x, t_x));
      return Solution{camera_from_gripper.Inverse(), target_from_base.Inverse(), 0.0};
    }
    std::vector<cv::Mat> r_g, t_g, r_c, t_c;
    ToCv(g, r_g, t_g);
    ToCv(c, r_c, t_c);
    cv::HandEyeCalibrationMethod cv_method = cv::CALIB_HAND_EYE_TSAI;
    switch (method) {
      case HandEyeMethod::kPark: cv_method = cv::CALIB_HAND_EYE_PARK; break;
      case HandEyeMethod::kHoraud: cv_method = cv::CALIB_HAND_EYE_HORAUD; break;
      case HandEyeMethod::kAndreff: cv_method = cv::CALIB_HAND_EYE_ANDREFF; break;
      case HandEyeMethod::kDaniilidis: cv_method = cv::CALIB_HAND_EYE_DANIILIDIS; break;
      default: break;
    }
    cv::calibrateHandEye(r_g, t_g, r_c, t_c, r_x, t_x, cv_method);
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kNoSolution, std::string("OpenCV failed: ") + e.what());
  }
  PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 gripper_from_camera, FromCv(r_x, t_x));
  return Solution{gripper_from_camera, MeanBaseFromTarget(g, c, gripper_from_camera), 0.0};
}

double Score(const PoseResidual& r, const HandEyeOptions& o) {
  return std::hypot(DegToRad(r.rotation_residual_deg) / o.rotation_sigma_rad,
                    r.translation_residual_m / o.translation_sigma_m);
}

Result<HandEyeResult> Solve(const std::vector<Rigid3>& base_from_gripper, const std::vector<Rigid3>& camera_from_target,
                            const HandEyeOptions& options, const std::vector<std::string>& names,
                            const HandEyeBoardObservations* board, std::span<const HandEyeMethod> methods) {
  PRESIGHT_TRY(options.Validate());
  const std::size_t n = base_from_gripper.size();
  if (camera_from_target.size() != n) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("%zu robot poses and %zu camera poses: they must pair up", n, camera_from_target.size()));
  }
  if (!names.empty() && names.size() != n) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("%zu names for %zu poses", names.size(), n));
  }
  PRESIGHT_TRY(CheckHandEyeMotion(base_from_gripper, options));
  Problem problem{base_from_gripper, camera_from_target, options, board, {}};
  if (board != nullptr) {
    PRESIGHT_TRY(board->camera.Validate());
    if (board->corners_px.size() != n) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("board corners for %zu poses, %zu poses given", board->corners_px.size(), n));
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (board->corners_px[i].size() != board->corners_in_target.size()) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("pose %zu has %zu corners, the board %zu", i + 1, board->corners_px[i].size(),
                                  board->corners_in_target.size()));
      }
      std::vector<std::optional<Eigen::Vector3d>> row;
      for (const Eigen::Vector2d& c : board->corners_px[i]) row.push_back(board->camera.UnprojectToNormalized(c));
      problem.normalized.push_back(std::move(row));
    }
  }
  auto name_of = [&](int i) {
    return names.empty() ? StringPrintf("pose %d", i + 1) : names[static_cast<std::size_t>(i)];
  };

  std::vector<int> active(n);
  for (std::size_t i = 0; i < n; ++i) active[i] = static_cast<int>(i);
  HandEyeResult result;
  while (true) {
    result.methods.clear();
    std::optional<Solution> best;
    for (HandEyeMethod method : methods) {
      HandEyeMethodResult m;
      m.method = method;
      Result<Solution> start = ClosedForm(method, problem, active);
      if (!start.ok()) {
        m.error = start.error().message();
        result.methods.push_back(m);
        continue;
      }
      m.solved = true;
      RmsOf(
          HandEyeResiduals(base_from_gripper, camera_from_target, start->gripper_from_camera, start->base_from_target),
          active, &m.initial_rotation_residual_deg, &m.initial_translation_residual_m);
      Solution solution = *start;
      if (options.refine) {
        solution = Refine(problem, active, *start);
      } else {
        solution.cost = EvaluateCost(problem, active, solution);
      }
      RmsOf(HandEyeResiduals(base_from_gripper, camera_from_target, solution.gripper_from_camera,
                             solution.base_from_target),
            active, &m.rotation_residual_deg, &m.translation_residual_m);
      m.cost = solution.cost;
      result.methods.push_back(m);
      if (!best || solution.cost < best->cost) {
        best = solution;
        result.method = method;
      }
    }
    if (!best) {
      std::string why;
      for (const HandEyeMethodResult& m : result.methods) why += "; " + HandEyeMethodName(m.method) + ": " + m.error;
      return Error(ErrorCode::kNoSolution, "no hand-eye method found a solution" + why);
    }
    result.gripper_from_camera = best->gripper_from_camera;
    result.base_from_target = best->base_from_target;
    result.per_pose =
        HandEyeResiduals(base_from_gripper, camera_from_target, best->gripper_from_camera, best->base_from_target);
    if (!options.reject_outliers) break;
    std::vector<double> scores;
    int worst = -1;
    double worst_score = -1.0;
    for (int i : active) {
      const double s = Score(result.per_pose[static_cast<std::size_t>(i)], options);
      scores.push_back(s);
      if (s > worst_score) {
        worst_score = s;
        worst = i;
      }
    }
    const double median = Median(scores);
    const bool outlier = worst_score > options.outlier_factor * median && worst_score > options.min_outlier_score;
    const bool room = static_cast<double>(result.rejected.size() + 1) <= options.max_rejected_fraction * n &&
                      static_cast<int>(active.size()) - 1 >= options.min_poses;
    if (!outlier || !room) break;
    std::vector<int> remaining;
    for (int i : active) {
      if (i != worst) remaining.push_back(i);
    }
    if (!CheckHandEyeMotion(Select(base_from_gripper, remaining), options).ok()) break;
    active = std::move(remaining);
    result.rejected.push_back(worst);
    result.rejected_names.push_back(name_of(worst));
  }
  RmsOf(result.per_pose, active, &result.rotation_residual_deg, &result.translation_residual_m);
  if (board != nullptr) {
    double cost = 0.0;
    for (const HandEyeMethodResult& m : result.methods) {
      if (m.solved && m.method == result.method) cost = m.cost;
    }
    std::size_t corners = 0;
    for (int i : active) {
      for (const auto& c : problem.normalized[static_cast<std::size_t>(i)]) corners += c ? 1 : 0;
    }
    // cost = 1/2 sum (e / sigma)^2 over corners with 2 residuals each.
    if (corners > 0) {
      result.reprojection_rms_px = options.pixel_sigma * std::sqrt(2.0 * cost / static_cast<double>(corners));
    }
  }
  std::sort(result.rejected.begin(), result.rejected.end());
  return result;
}

}  // namespace

std::string HandEyeMethodName(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai: return "tsai";
    case HandEyeMethod::kPark: return "park";
    case HandEyeMethod::kHoraud: return "horaud";
    case HandEyeMethod::kAndreff: return "andreff";
    case HandEyeMethod::kDaniilidis: return "daniilidis";
    case HandEyeMethod::kShah: return "shah";
    case HandEyeMethod::kLi: return "li";
  }
  return "unknown";
}

Status HandEyeOptions::Validate() const {
  auto positive = [](double v, const char* name) -> Status {
    if (!(v > 0.0) || !std::isfinite(v)) {
      return Error(ErrorCode::kInvalidArgument, std::string(name) + " = " + FormatShortest(v) + " must be positive");
    }
    return OkStatus();
  };
  PRESIGHT_TRY(positive(rotation_sigma_rad, "rotation_sigma_rad"));
  PRESIGHT_TRY(positive(translation_sigma_m, "translation_sigma_m"));
  PRESIGHT_TRY(positive(pixel_sigma, "pixel_sigma"));
  PRESIGHT_TRY(positive(min_rotation_deg, "min_rotation_deg"));
  PRESIGHT_TRY(positive(min_axis_angle_deg, "min_axis_angle_deg"));
  if (!(outlier_factor > 1.0)) {
    return Error(ErrorCode::kInvalidArgument, "outlier_factor = " + FormatShortest(outlier_factor) + " must be > 1");
  }
  if (!(max_rejected_fraction >= 0.0 && max_rejected_fraction < 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "max_rejected_fraction = " + FormatShortest(max_rejected_fraction) + " must be in [0, 1)");
  }
  if (min_poses < 3) return Error(ErrorCode::kInvalidArgument, StringPrintf("min_poses = %d must be >= 3", min_poses));
  return OkStatus();
}

Status CheckHandEyeMotion(const std::vector<Rigid3>& base_from_gripper, const HandEyeOptions& options) {
  const std::size_t n = base_from_gripper.size();
  if (static_cast<int>(n) < options.min_poses) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("hand-eye calibration needs at least %d poses, got %zu: add poses rotated about at "
                              "least two different axes by > %.0f deg",
                              options.min_poses, n, options.min_rotation_deg));
  }
  std::vector<Eigen::Vector3d> axes;
  double largest_deg = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector3d w =
          RotationLog(base_from_gripper[i].rotation().inverse() * base_from_gripper[j].rotation());
      const double angle_deg = RadToDeg(w.norm());
      largest_deg = std::max(largest_deg, angle_deg);
      if (angle_deg > options.min_rotation_deg) axes.push_back(w.normalized());
    }
  }
  if (axes.empty()) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("the robot poses differ in rotation by at most %.1f deg, too little to determine the "
                              "hand-eye transform: add poses rotated by > %.0f deg about two different axes",
                              largest_deg, options.min_rotation_deg));
  }
  const double cos_limit = std::cos(DegToRad(options.min_axis_angle_deg));
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (std::size_t b = a + 1; b < axes.size(); ++b) {
      if (std::abs(axes[a].dot(axes[b])) < cos_limit) return OkStatus();
    }
  }
  return Error(ErrorCode::kInvalidArgument,
               StringPrintf("all relative rotations of the robot poses are about one axis (within %.0f deg), which "
                            "leaves the hand-eye translation along it undetermined: add poses rotated about a "
                            "different axis by > %.0f deg",
                            options.min_axis_angle_deg, options.min_rotation_deg));
}

std::vector<PoseResidual> HandEyeResiduals(const std::vector<Rigid3>& base_from_gripper,
                                           const std::vector<Rigid3>& camera_from_target,
                                           const Rigid3& gripper_from_camera, const Rigid3& base_from_target) {
  PRESIGHT_CHECK(base_from_gripper.size() == camera_from_target.size());
  std::vector<PoseResidual> out;
  const Rigid3 target_from_base = base_from_target.Inverse();
  for (std::size_t i = 0; i < base_from_gripper.size(); ++i) {
    const Rigid3 e = target_from_base * base_from_gripper[i] * gripper_from_camera * camera_from_target[i];
    out.push_back({RadToDeg(RotationDistance(e, Rigid3::Identity())), e.translation().norm()});
  }
  return out;
}

Result<HandEyeResult> CalibrateHandEye(const std::vector<Rigid3>& base_from_gripper,
                                       const std::vector<Rigid3>& camera_from_target, const HandEyeOptions& options,
                                       const std::vector<std::string>& names, const HandEyeBoardObservations* board) {
  return Solve(base_from_gripper, camera_from_target, options, names, board, kAxxbMethods);
}

Result<HandEyeResult> CalibrateRobotWorldHandEye(const std::vector<Rigid3>& base_from_gripper,
                                                 const std::vector<Rigid3>& camera_from_target,
                                                 const HandEyeOptions& options, const std::vector<std::string>& names,
                                                 const HandEyeBoardObservations* board) {
  return Solve(base_from_gripper, camera_from_target, options, names, board, kAxzbMethods);
}

}  // namespace presight::calib
