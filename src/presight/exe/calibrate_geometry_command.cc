// `presight calibrate dlt|laser`: geometric calibration from correspondence files.
//
//   presight calibrate dlt   --points FILE [--no-refine] [--json]
//       FILE: one correspondence per line "X Y Z u v" (world point in metres, pixel); '#' starts a
//       comment. Prints the 3x4 matrix P (scaled so that (a31, a32, a33) is a unit vector), its
//       decomposition K, R, t (P = scale K [R | t]), the RMS reprojection error and the residual of every
//       point.
//   presight calibrate laser --points FILE [--inlier-distance M] [--iterations N] [--seed S]
//                            [--min-inlier-fraction F] [--json]
//       FILE: one stereo-triangulated stripe point per line "X Y Z" (metres). Prints the laser plane
//       p1 x + p2 y + p3 z + p4 = 0 (unit normal), the RMS distance of the inliers and the inlier count
//       (RANSAC, then total least squares on the inliers).
//   presight calibrate laser --observations FILE --intrinsics "fx fy cx cy [k1 k2 p1 p2 [k3 [k4 k5 k6]]]"
//                            [--json]
//       FILE: the stripe seen on a calibration target at several poses. A line "plane a b c d" starts a
//       pose: the target plane a x + b y + c z + d = 0 in the camera frame (metres); each following line
//       "u v" is a stripe pixel of that pose (distorted image). Prints the laser plane in the camera frame
//       fitted by total least squares to the back-projected stripe points.
//
// With --json the result is one JSON object on standard output:
//   dlt   {"projection": [[..] x3], "K": [[..] x3], "R": [[..] x3], "t": [..], "scale": s, "rms_px": ..,
//          "linear_rms_px": .., "iterations": n, "residuals_px": [[du, dv], ..], "lines": [..]}
//   laser {"plane": [p1, p2, p3, p4], "rms_m": .., "num_points": n, "num_inliers": n,
//          "outlier_lines": [..]}   (with --observations also "num_poses"; every point is an inlier)
// Errors name the file and line: "points.txt:7: expected 5 numbers (X Y Z u v), got 3".
#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "presight/calib/dlt.h"
#include "presight/calib/laser_plane.h"
#include "presight/exe/command.h"
#include "presight/geometry/camera_model.h"
#include "presight/geometry/plane.h"
#include "presight/util/text.h"

namespace presight::exe {
namespace {

// The rows of numbers of a text file, each with its line number; blank lines and '#' comments skipped.
struct NumberRows {
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;
};

Result<NumberRows> ReadNumberRows(const std::string& path, size_t count, const char* layout) {
  std::ifstream in(path);
  if (!in) return Error(ErrorCode::kNotFound, "cannot open points file '" + path + "'");
  NumberRows out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::vector<std::string_view> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    if (tokens.size() != count) {
      return Error(ErrorCode::kParse, StringPrintf("%s:%d: expected %zu numbers (%s), got %zu", path.c_str(), number,
                                                   count, layout, tokens.size()));
    }
    std::vector<double> row;
    for (const std::string_view token : tokens) {
      const std::optional<double> value = ParseFiniteDouble(token);
      if (!value) {
        return Error(ErrorCode::kParse, StringPrintf("%s:%d: '%.*s' is not a finite number", path.c_str(), number,
                                                     static_cast<int>(token.size()), token.data()));
      }
      row.push_back(*value);
    }
    out.rows.push_back(std::move(row));
    out.lines.push_back(number);
  }
  if (in.bad()) return Error(ErrorCode::kIo, "reading '" + path + "' failed");
  return out;
}

template <typename Derived>
nlohmann::json MatrixToJson(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

template <typename Derived>
void PrintMatrix(const char* label, const Eigen::MatrixBase<Derived>& m) {
  for (int r = 0; r < m.rows(); ++r) {
    std::printf("%-10s", r == 0 ? label : "");
    for (int c = 0; c < m.cols(); ++c) std::printf(" %16.9g", m(r, c) + 0.0);  // + 0.0: no "-0"
    std::printf("\n");
  }
}

struct DltCommandOptions {
  std::string points;
  bool no_refine = false;
  bool json = false;
};

int RunDlt(const DltCommandOptions& o) {
  const Result<NumberRows> rows = ReadNumberRows(o.points, 5, "X Y Z u v");
  if (!rows.ok()) return ReportError(rows.error());
  std::vector<Eigen::Vector3d> world;
  std::vector<Eigen::Vector2d> pixels;
  for (const std::vector<double>& r : rows->rows) {
    world.emplace_back(r[0], r[1], r[2]);
    pixels.emplace_back(r[3], r[4]);
  }
  calib::DltOptions options;
  options.refine = !o.no_refine;
  const Result<calib::DltResult> result = calib::Dlt(world, pixels, options);
  if (!result.ok()) return ReportError(result.error().WithContext(o.points));
  const ProjectionDecomposition& d = result->decomposition;
  const Eigen::Matrix3d r = d.camera_from_world.RotationMatrix();
  const Eigen::Vector3d t = d.camera_from_world.translation();
  if (o.json) {
    nlohmann::json residuals = nlohmann::json::array();
    for (const Eigen::Vector2d& e : result->residuals_px) residuals.push_back({e.x(), e.y()});
    const nlohmann::json out = {{"projection", MatrixToJson(result->projection.matrix())},
                                {"K", MatrixToJson(d.intrinsic_matrix)},
                                {"R", MatrixToJson(r)},
                                {"t", {t.x(), t.y(), t.z()}},
                                {"scale", d.scale},
                                {"rms_px", result->rms_px},
                                {"linear_rms_px", result->linear_rms_px},
                                {"iterations", result->iterations},
                                {"residuals_px", residuals},
                                {"lines", rows->lines}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("DLT from %zu correspondences of %s: rms %.6g px (linear solution %.6g px, %d iterations)\n",
              pixels.size(), o.points.c_str(), result->rms_px, result->linear_rms_px, result->iterations);
  PrintMatrix("P", result->projection.matrix());
  PrintMatrix("K [px]", d.intrinsic_matrix);
  PrintMatrix("R", r);
  PrintMatrix("t [m]", t.transpose());
  std::printf("scale      %16.9g\n", d.scale);
  std::printf("residuals (observed - projected) [px]\n");
  for (size_t i = 0; i < result->residuals_px.size(); ++i) {
    std::printf("  line %4d  %12.6f %12.6f\n", rows->lines[i], result->residuals_px[i].x(),
                result->residuals_px[i].y());
  }
  return 0;
}

struct LaserCommandOptions {
  std::string points;
  std::string observations;
  std::string intrinsics;
  double inlier_distance_m = 0.002;
  int iterations = 500;
  uint64_t seed = 1;
  double min_inlier_fraction = 0.3;
  bool json = false;
};

// Reads an observations file ("plane a b c d" starts a pose, "u v" lines are its stripe pixels).
Result<std::vector<calib::StripeObservation>> ReadObservations(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error(ErrorCode::kNotFound, "cannot open observations file '" + path + "'");
  std::vector<calib::StripeObservation> observations;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::vector<std::string_view> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    const bool plane_line = tokens[0] == "plane";
    if (plane_line) tokens.erase(tokens.begin());
    const size_t expected = plane_line ? 4 : 2;
    if (tokens.size() != expected) {
      return Error(ErrorCode::kParse,
                   StringPrintf("%s:%d: expected %s, got %zu numbers", path.c_str(), number,
                                plane_line ? "'plane a b c d'" : "a stripe pixel 'u v'", tokens.size()));
    }
    std::vector<double> values;
    for (const std::string_view token : tokens) {
      const std::optional<double> value = ParseFiniteDouble(token);
      if (!value) {
        return Error(ErrorCode::kParse, StringPrintf("%s:%d: '%.*s' is not a finite number", path.c_str(), number,
                                                     static_cast<int>(token.size()), token.data()));
      }
      values.push_back(*value);
    }
    if (plane_line) {
      const std::optional<Plane> plane = Plane::FromCoefficients({values[0], values[1], values[2], values[3]});
      if (!plane) {
        return Error(ErrorCode::kParse,
                     StringPrintf("%s:%d: the plane's normal (a, b, c) is zero", path.c_str(), number));
      }
      calib::StripeObservation observation;
      observation.target_plane_in_camera = *plane;
      observations.push_back(std::move(observation));
      continue;
    }
    if (observations.empty()) {
      return Error(ErrorCode::kParse,
                   StringPrintf("%s:%d: a stripe pixel before the first 'plane a b c d' line", path.c_str(), number));
    }
    observations.back().pixels.emplace_back(values[0], values[1]);
  }
  if (in.bad()) return Error(ErrorCode::kIo, "reading '" + path + "' failed");
  return observations;
}

// The camera of --intrinsics "fx fy cx cy [distortion]". The image size plays no part in back-projection;
// it is set to cover the principal point.
Result<CameraModel> ParseIntrinsics(const std::string& text) {
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, ParseNumberList(text, "--intrinsics"));
  if (v.size() != 4 && v.size() != 8 && v.size() != 9 && v.size() != 12) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("--intrinsics: expected 4 numbers (fx fy cx cy), or 8, 9 or 12 with OpenCV's distortion "
                              "coefficients, got %zu",
                              v.size()));
  }
  CameraModel camera;
  camera.fx = v[0];
  camera.fy = v[1];
  camera.cx = v[2];
  camera.cy = v[3];
  camera.width = std::max(1, static_cast<int>(std::ceil(2.0 * v[2] + 1.0)));
  camera.height = std::max(1, static_cast<int>(std::ceil(2.0 * v[3] + 1.0)));
  if (v.size() > 4) {
    Result<Distortion> distortion = Distortion::FromCoefficients(std::span(v).subspan(4));
    if (!distortion.ok()) return distortion.error().WithContext("--intrinsics");
    camera.distortion = *distortion;
  }
  if (Status valid = camera.Validate(); !valid.ok()) return valid.error().WithContext("--intrinsics");
  return camera;
}

void PrintPlane(const char* what, const std::string& path, const Eigen::Vector4d& p) {
  std::printf("laser plane p1 x + p2 y + p3 z + p4 = 0 from %s of %s\n", what, path.c_str());
  std::printf("  p1 p2 p3 p4   %.9f %.9f %.9f %.9f\n", p(0), p(1), p(2), p(3));
}

int RunLaserObservations(const LaserCommandOptions& o) {
  const Result<CameraModel> camera = ParseIntrinsics(o.intrinsics);
  if (!camera.ok()) return ReportError(camera.error());
  const Result<std::vector<calib::StripeObservation>> observations = ReadObservations(o.observations);
  if (!observations.ok()) return ReportError(observations.error());
  const Result<calib::LaserPlaneFit> fit = calib::FitLaserPlaneToObservations(*camera, *observations);
  if (!fit.ok()) return ReportError(fit.error().WithContext(o.observations));
  const Eigen::Vector4d p = fit->plane.coefficients();
  if (o.json) {
    const nlohmann::json out = {{"plane", {p(0), p(1), p(2), p(3)}}, {"rms_m", fit->rms_m},
                                {"num_points", fit->points.size()},  {"num_inliers", fit->inliers.size()},
                                {"num_poses", observations->size()}, {"outlier_lines", nlohmann::json::array()}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  PrintPlane(StringPrintf("%zu stripe points at %zu poses", fit->points.size(), observations->size()).c_str(),
             o.observations, p);
  std::printf("  rms           %.6g m (camera frame)\n", fit->rms_m);
  return 0;
}

int RunLaser(const LaserCommandOptions& o) {
  if (o.points.empty() == o.observations.empty()) {
    std::fprintf(stderr, "presight: error: calibrate laser: give either --points or --observations\n");
    return 2;
  }
  if (!o.observations.empty()) {
    if (o.intrinsics.empty()) {
      std::fprintf(stderr, "presight: error: calibrate laser: --observations needs --intrinsics\n");
      return 2;
    }
    return RunLaserObservations(o);
  }
  const Result<NumberRows> rows = ReadNumberRows(o.points, 3, "X Y Z");
  if (!rows.ok()) return ReportError(rows.error());
  std::vector<Eigen::Vector3d> points;
  for (const std::vector<double>& r : rows->rows) points.emplace_back(r[0], r[1], r[2]);
  calib::LaserRansacOptions options;
  options.inlier_distance_m = o.inlier_distance_m;
  options.iterations = o.iterations;
  options.seed = o.seed;
  options.min_inlier_fraction = o.min_inlier_fraction;
  const Result<calib::LaserPlaneFit> fit = calib::FitLaserPlaneRobust(points, options);
  if (!fit.ok()) return ReportError(fit.error().WithContext(o.points));
  const Eigen::Vector4d p = fit->plane.coefficients();
  std::vector<bool> inlier(points.size(), false);
  for (const int i : fit->inliers) inlier[i] = true;
  std::vector<int> outlier_lines;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!inlier[i]) outlier_lines.push_back(rows->lines[i]);
  }
  if (o.json) {
    const nlohmann::json out = {{"plane", {p(0), p(1), p(2), p(3)}},
                                {"rms_m", fit->rms_m},
                                {"num_points", points.size()},
                                {"num_inliers", fit->inliers.size()},
                                {"outlier_lines", outlier_lines}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  PrintPlane(StringPrintf("%zu points", points.size()).c_str(), o.points, p);
  std::printf("  rms           %.6g m over %zu inliers (%zu outliers)\n", fit->rms_m, fit->inliers.size(),
              outlier_lines.size());
  return 0;
}

}  // namespace

void RegisterCalibrateGeometryCommands(CommandRegistry& registry) {
  CLI::App* group = registry.AddGroup(nullptr, "calibrate", "Camera, stereo, laser and hand-eye calibration");
  {
    auto o = std::make_shared<DltCommandOptions>();
    CLI::App* app =
        registry.AddCommand(group, "dlt", "A camera's 3x4 projection matrix, K, R and t from 3-D/2-D correspondences",
                            [o] { return RunDlt(*o); });
    app->add_option("--points", o->points, "Text file, one correspondence per line: X Y Z [m] u v [px]")->required();
    app->add_flag("--no-refine", o->no_refine, "Keep the linear (normalized DLT) solution");
    app->add_flag("--json", o->json, "Print JSON {\"projection\", \"K\", \"R\", \"t\", \"rms_px\", ...}");
  }
  {
    auto o = std::make_shared<LaserCommandOptions>();
    CLI::App* app = registry.AddCommand(
        group, "laser", "The laser light plane from stereo-triangulated stripe points or from target observations",
        [o] { return RunLaser(*o); });
    app->add_option("--points", o->points, "Text file, one 3-D stripe point per line: X Y Z [m]");
    app->add_option("--observations", o->observations,
                    "Text file of target poses ('plane a b c d' in the camera frame) each followed by its stripe "
                    "pixels ('u v')");
    app->add_option("--intrinsics", o->intrinsics,
                    "With --observations: \"fx fy cx cy [k1 k2 p1 p2 [k3 [k4 k5 k6]]]\" (pixels, OpenCV's order)");
    app->add_option("--inlier-distance", o->inlier_distance_m, "RANSAC inlier distance [m]")->capture_default_str();
    app->add_option("--iterations", o->iterations, "RANSAC samples")->capture_default_str();
    app->add_option("--seed", o->seed, "Seed of the RANSAC sampling")->capture_default_str();
    app->add_option("--min-inlier-fraction", o->min_inlier_fraction, "Least fraction of inliers accepted")
        ->capture_default_str();
    app->add_flag("--json", o->json, "Print JSON {\"plane\", \"rms_m\", \"num_inliers\", ...}");
  }
}

}  // namespace presight::exe
