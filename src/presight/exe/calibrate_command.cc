// `presight calibrate camera | stereo | hand-eye`: calibration from chessboard images and robot poses
// (calib/chessboard.h, calib/hand_eye.h), writing the files of calib/calibration_io.h. docs/calibration.md
// describes the commands and the files.
//
//   presight calibrate camera --images GLOB [--board 9x6] [--square 0.025] [--out cam.yaml] [--json]
//       [--drop-outliers] [--rational] [--fix-aspect-ratio] [--fix-k3] [--zero-tangent]
//       One camera; --out writes OpenCV FileStorage YAML. JSON: rms_px, per_view_px, views, fx, fy, cx, cy,
//       distortion, image_width, image_height, outliers, dropped, not_found, coverage.
//   presight calibrate stereo --left GLOB --right GLOB [--board 9x6] [--square 0.025] [--out rig.yaml]
//       [--json] [--fix-intrinsics]
//       A stereo pair, the i-th left image with the i-th right image; --out writes a presight rig file with
//       the rectification. JSON: rms_px, left, right (fx, fy, cx, cy, distortion, rms_px), baseline_m,
//       right_from_left, rectified_row_error_px, pairs, not_found.
//   presight calibrate hand-eye --robot-poses FILE (--camera-poses FILE | --images GLOB --intrinsics FILE
//       [--board 9x6] [--square 0.025]) [--mode ax=xb|ax=zb] [--keep-outliers] [--json]
//       Where the camera sits on the gripper. Pose files hold one row-major 4x4 matrix per line
//       (base_from_gripper, camera_from_target); with --images the camera poses come from the board in each
//       image (solvePnP) and the refinement minimises the corners' reprojection error. JSON:
//       gripper_from_camera, base_from_target (ax=zb), rotation_residual_deg, translation_residual_m,
//       method, methods, per_pose, rejected.
//
// GLOB: '*' and '?' in the file name part only ("data/left*.jpg"), matched files sorted by name.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "presight/calib/calibration_io.h"
#include "presight/calib/chessboard.h"
#include "presight/calib/hand_eye.h"
#include "presight/exe/command.h"
#include "presight/util/text.h"

namespace presight::exe {
namespace {

namespace fs = std::filesystem;

// Whether `name` matches `pattern` with '*' (any run of characters) and '?' (one character).
bool WildcardMatch(std::string_view pattern, std::string_view name) {
  std::size_t p = 0;
  std::size_t n = 0;
  std::size_t star = std::string_view::npos;
  std::size_t resume = 0;
  while (n < name.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

// The files a GLOB names, sorted. `option` names the argument in errors.
Result<std::vector<std::string>> ExpandGlob(const std::string& pattern, const std::string& option) {
  const fs::path path(pattern);
  const std::string name = path.filename().string();
  const fs::path dir = path.parent_path();
  if (dir.string().find_first_of("*?") != std::string::npos) {
    return Error(ErrorCode::kInvalidArgument,
                 option + ": '" + pattern + "': wildcards are allowed in the file name only, not in folders");
  }
  if (name.find_first_of("*?") == std::string::npos) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      return Error(ErrorCode::kNotFound, option + ": no such file '" + pattern + "'");
    }
    return std::vector<std::string>{pattern};
  }
  const fs::path folder = dir.empty() ? fs::path(".") : dir;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    return Error(ErrorCode::kNotFound, option + ": no such folder '" + folder.string() + "' (in '" + pattern + "')");
  }
  std::vector<std::string> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
    const std::string file = entry.path().filename().string();
    if (!WildcardMatch(name, file)) continue;
    std::error_code type_ec;
    if (!entry.is_regular_file(type_ec)) continue;
    files.push_back(dir.empty() ? file : (dir / file).string());
  }
  if (ec) return Error(ErrorCode::kIo, option + ": cannot list '" + folder.string() + "': " + ec.message());
  if (files.empty()) return Error(ErrorCode::kNotFound, option + ": no files match '" + pattern + "'");
  std::sort(files.begin(), files.end());
  return files;
}

nlohmann::json MatrixJson(const Eigen::Matrix4d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

std::vector<double> DistortionList(const Distortion& d) {
  const Distortion::Vector v = d.ToVector();
  return std::vector<double>(v.data(), v.data() + (d.IsRational() ? 8 : 5));
}

nlohmann::json CameraJson(const CameraModel& c) {
  return {{"fx", c.fx},
          {"fy", c.fy},
          {"cx", c.cx},
          {"cy", c.cy},
          {"distortion", DistortionList(c.distortion)},
          {"image_width", c.width},
          {"image_height", c.height}};
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void PrintCamera(const char* label, const CameraModel& c) {
  std::printf("%s: %dx%d  fx %.3f  fy %.3f  cx %.3f  cy %.3f px\n", label, c.width, c.height, c.fx, c.fy, c.cx, c.cy);
  std::string d;
  for (double v : DistortionList(c.distortion)) d += " " + StringPrintf("%.6g", v);
  std::printf("%s distortion (k1 k2 p1 p2 k3%s):%s\n", label, c.distortion.IsRational() ? " k4 k5 k6" : "", d.c_str());
}

// --- camera ---------------------------------------------------------------------------------------------

struct BoardOptions {
  std::string board = "9x6";
  double square_m = 0.025;
};

struct CameraOptions {
  std::string images;
  BoardOptions board;
  std::string out;
  bool json = false;
  bool drop_outliers = false;
  bool rational = false;
  bool fix_aspect_ratio = false;
  bool fix_k3 = false;
  bool zero_tangent = false;
};

calib::CameraCalibrationOptions CalibrationOptions(const CameraOptions& o) {
  calib::CameraCalibrationOptions options;
  options.drop_outliers = o.drop_outliers;
  options.rational_model = o.rational;
  options.fix_aspect_ratio = o.fix_aspect_ratio;
  options.fix_k3 = o.fix_k3;
  options.zero_tangential = o.zero_tangent;
  return options;
}

int RunCamera(const CameraOptions& o) {
  Result<calib::BoardSpec> board = calib::ParseBoardSpec(o.board.board, o.board.square_m);
  if (!board.ok()) {
    ReportError(board.error().WithContext("--board"));
    return 2;
  }
  Result<std::vector<std::string>> images = ExpandGlob(o.images, "--images");
  if (!images.ok()) return ReportError(images.error());
  Result<calib::CameraCalibration> calibration =
      calib::CalibrateCameraFromImages(*images, *board, CalibrationOptions(o));
  if (!calibration.ok()) return ReportError(calibration.error());
  const calib::CameraCalibration& c = *calibration;
  if (!o.out.empty()) {
    if (const Status s = calib::WriteOpenCvCameraFile(o.out, {c.camera, c.rms_px}); !s.ok())
      return ReportError(s.error());
  }
  if (o.json) {
    nlohmann::json cells = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      cells.push_back({c.coverage.corners_per_cell[static_cast<std::size_t>(3 * r)],
                       c.coverage.corners_per_cell[static_cast<std::size_t>(3 * r + 1)],
                       c.coverage.corners_per_cell[static_cast<std::size_t>(3 * r + 2)]});
    }
    nlohmann::json out = CameraJson(c.camera);
    out["rms_px"] = c.rms_px;
    out["per_view_px"] = c.per_view_rms_px;
    out["views"] = c.view_names;
    out["outliers"] = c.outlier_views;
    out["dropped"] = c.dropped_views;
    out["not_found"] = c.not_found;
    out["coverage"] = {{"corners_per_cell", cells},
                       {"empty_cells", c.coverage.empty_cells},
                       {"sparse_cells", c.coverage.sparse_cells},
                       {"min_tilt_deg", c.coverage.min_tilt_deg},
                       {"max_tilt_deg", c.coverage.max_tilt_deg},
                       {"advice", c.coverage.advice}};
    if (!o.out.empty()) out["out"] = o.out;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("calibrated from %zu views of the %dx%d board: RMS %.3f px\n", c.view_names.size(), board->columns,
              board->rows, c.rms_px);
  PrintCamera("camera", c.camera);
  for (std::size_t i = 0; i < c.view_names.size(); ++i) {
    std::printf("  %-40s %.3f px\n", c.view_names[i].c_str(), c.per_view_rms_px[i]);
  }
  if (!c.not_found.empty()) std::printf("board not found in: %s\n", Joined(c.not_found).c_str());
  if (!c.outlier_views.empty()) {
    std::printf("outlier views (error > 3x the median): %s%s\n", Joined(c.outlier_views).c_str(),
                c.dropped_views.empty() ? " (--drop-outliers calibrates without them)" : " (dropped)");
  }
  std::printf("tilt of the board: %.0f to %.0f deg\n", c.coverage.min_tilt_deg, c.coverage.max_tilt_deg);
  for (const std::string& advice : c.coverage.advice) std::printf("advice: %s\n", advice.c_str());
  if (!o.out.empty()) std::printf("wrote %s\n", o.out.c_str());
  return 0;
}

// --- stereo ---------------------------------------------------------------------------------------------

struct StereoOptions {
  std::string left;
  std::string right;
  BoardOptions board;
  std::string out;
  bool json = false;
  bool fix_intrinsics = false;
};

int RunStereo(const StereoOptions& o) {
  Result<calib::BoardSpec> board = calib::ParseBoardSpec(o.board.board, o.board.square_m);
  if (!board.ok()) {
    ReportError(board.error().WithContext("--board"));
    return 2;
  }
  Result<std::vector<std::string>> left = ExpandGlob(o.left, "--left");
  if (!left.ok()) return ReportError(left.error());
  Result<std::vector<std::string>> right = ExpandGlob(o.right, "--right");
  if (!right.ok()) return ReportError(right.error());
  calib::StereoCalibrationOptions options;
  options.fix_intrinsics = o.fix_intrinsics;
  Result<calib::StereoCalibration> stereo = calib::CalibrateStereoFromImages(*left, *right, *board, options);
  if (!stereo.ok()) return ReportError(stereo.error());
  const calib::StereoCalibration& s = *stereo;
  if (!o.out.empty()) {
    calib::RigFile rig;
    rig.left = s.left;
    rig.right = s.right;
    rig.right_from_left = s.right_from_left;
    rig.rms_px = s.rms_px;
    rig.rectification = calib::RectifyStereo(s.left, s.right, s.right_from_left);
    if (const Status w = calib::WriteRigFile(o.out, rig); !w.ok()) return ReportError(w.error());
  }
  if (o.json) {
    nlohmann::json out;
    out["rms_px"] = s.rms_px;
    out["left"] = CameraJson(s.left);
    out["left"]["rms_px"] = s.left_rms_px;
    out["right"] = CameraJson(s.right);
    out["right"]["rms_px"] = s.right_rms_px;
    out["baseline_m"] = s.baseline_m;
    out["right_from_left"] = MatrixJson(s.right_from_left.ToMatrix());
    out["rectified_row_error_px"] = s.rectified_row_error_px;
    out["pairs"] = s.pair_names;
    out["not_found"] = s.not_found;
    if (!o.out.empty()) out["out"] = o.out;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("calibrated from %zu pairs: stereo RMS %.3f px, rectified row error %.3f px\n", s.pair_names.size(),
              s.rms_px, s.rectified_row_error_px);
  PrintCamera("left", s.left);
  PrintCamera("right", s.right);
  const Eigen::Vector3d& t = s.right_from_left.translation();
  std::printf("right_from_left: translation (%.5f %.5f %.5f) m, baseline %.5f m\n", t.x(), t.y(), t.z(), s.baseline_m);
  if (!s.not_found.empty()) std::printf("board not found in: %s\n", Joined(s.not_found).c_str());
  if (!o.out.empty()) std::printf("wrote %s\n", o.out.c_str());
  return 0;
}

// --- hand-eye -------------------------------------------------------------------------------------------

struct HandEyeCommandOptions {
  std::string robot_poses;
  std::string camera_poses;
  std::string images;
  std::string intrinsics;
  BoardOptions board;
  std::string mode = "ax=xb";
  bool keep_outliers = false;
  bool json = false;
};

int RunHandEye(const HandEyeCommandOptions& o) {
  if (o.camera_poses.empty() == o.images.empty()) {
    std::fprintf(stderr, "presight: error: give either --camera-poses FILE or --images GLOB (with --intrinsics)\n");
    return 2;
  }
  if (!o.images.empty() && o.intrinsics.empty()) {
    std::fprintf(stderr, "presight: error: --images needs --intrinsics FILE (the camera's calibration)\n");
    return 2;
  }
  Result<calib::PoseList> robot = calib::ReadPoseListFile(o.robot_poses);
  if (!robot.ok()) return ReportError(robot.error().WithContext("--robot-poses"));
  std::vector<Rigid3> base_from_gripper = robot->poses;
  std::vector<Rigid3> camera_from_target;
  std::vector<std::string> names;
  std::vector<std::string> not_found;
  calib::HandEyeBoardObservations board_observations;
  bool with_board = false;
  if (!o.camera_poses.empty()) {
    Result<calib::PoseList> camera = calib::ReadPoseListFile(o.camera_poses);
    if (!camera.ok()) return ReportError(camera.error().WithContext("--camera-poses"));
    if (camera->poses.size() != robot->poses.size()) {
      return ReportError(
          Error(ErrorCode::kInvalidArgument,
                StringPrintf("%zu robot poses in %s and %zu camera poses in %s: they must pair up", robot->poses.size(),
                             o.robot_poses.c_str(), camera->poses.size(), o.camera_poses.c_str())));
    }
    camera_from_target = camera->poses;
    for (std::size_t i = 0; i < robot->poses.size(); ++i) {
      names.push_back(StringPrintf("pose %zu (%s:%d, %s:%d)", i + 1, o.robot_poses.c_str(), robot->lines[i],
                                   o.camera_poses.c_str(), camera->lines[i]));
    }
  } else {
    Result<calib::BoardSpec> board = calib::ParseBoardSpec(o.board.board, o.board.square_m);
    if (!board.ok()) {
      ReportError(board.error().WithContext("--board"));
      return 2;
    }
    Result<CameraModel> camera = calib::ReadCameraModelFile(o.intrinsics);
    if (!camera.ok()) return ReportError(camera.error().WithContext("--intrinsics"));
    Result<std::vector<std::string>> images = ExpandGlob(o.images, "--images");
    if (!images.ok()) return ReportError(images.error());
    if (images->size() != robot->poses.size()) {
      return ReportError(Error(ErrorCode::kInvalidArgument,
                               StringPrintf("%zu robot poses in %s and %zu images: they must pair up (sorted by name)",
                                            robot->poses.size(), o.robot_poses.c_str(), images->size())));
    }
    Result<calib::BoardDetections> detections = calib::DetectChessboardInImages(*images, *board);
    if (!detections.ok()) return ReportError(detections.error());
    if (detections->width != camera->width || detections->height != camera->height) {
      return ReportError(Error(ErrorCode::kInvalidArgument,
                               StringPrintf("the images are %dx%d, the camera in %s %dx%d", detections->width,
                                            detections->height, o.intrinsics.c_str(), camera->width, camera->height)));
    }
    board_observations.camera = *camera;
    board_observations.corners_in_target = board->CornersInBoard();
    std::vector<Rigid3> kept_robot;
    std::size_t found_index = 0;
    for (std::size_t i = 0; i < images->size(); ++i) {
      if (!detections->found_mask[i]) {
        not_found.push_back((*images)[i]);
        continue;
      }
      const calib::BoardView& view = detections->found[found_index++];
      Result<Rigid3> pose = calib::EstimateBoardPose(view.corners_px, *board, *camera);
      if (!pose.ok()) return ReportError(pose.error().WithContext((*images)[i]));
      kept_robot.push_back(base_from_gripper[i]);
      camera_from_target.push_back(*pose);
      board_observations.corners_px.push_back(view.corners_px);
      names.push_back((*images)[i]);
    }
    base_from_gripper = kept_robot;
    with_board = true;
    if (!not_found.empty()) {
      std::fprintf(stderr, "presight: warning: board not found in %s; their poses are left out\n",
                   Joined(not_found).c_str());
    }
  }

  calib::HandEyeOptions options;
  options.reject_outliers = !o.keep_outliers;
  const calib::HandEyeBoardObservations* board = with_board ? &board_observations : nullptr;
  const bool robot_world = o.mode == "ax=zb";
  Result<calib::HandEyeResult> result =
      robot_world ? calib::CalibrateRobotWorldHandEye(base_from_gripper, camera_from_target, options, names, board)
                  : calib::CalibrateHandEye(base_from_gripper, camera_from_target, options, names, board);
  if (!result.ok()) return ReportError(result.error());
  const calib::HandEyeResult& r = *result;
  if (o.json) {
    nlohmann::json out;
    out["mode"] = o.mode;
    out["method"] = calib::HandEyeMethodName(r.method);
    out["gripper_from_camera"] = MatrixJson(r.gripper_from_camera.ToMatrix());
    if (robot_world) out["base_from_target"] = MatrixJson(r.base_from_target.ToMatrix());
    out["rotation_residual_deg"] = r.rotation_residual_deg;
    out["translation_residual_m"] = r.translation_residual_m;
    if (with_board) out["reprojection_rms_px"] = r.reprojection_rms_px;
    nlohmann::json methods = nlohmann::json::array();
    for (const calib::HandEyeMethodResult& m : r.methods) {
      nlohmann::json entry = {{"method", calib::HandEyeMethodName(m.method)}, {"solved", m.solved}};
      if (m.solved) {
        entry["initial_rotation_residual_deg"] = m.initial_rotation_residual_deg;
        entry["initial_translation_residual_m"] = m.initial_translation_residual_m;
        entry["rotation_residual_deg"] = m.rotation_residual_deg;
        entry["translation_residual_m"] = m.translation_residual_m;
      } else {
        entry["error"] = m.error;
      }
      methods.push_back(entry);
    }
    out["methods"] = methods;
    nlohmann::json per_pose = nlohmann::json::array();
    for (std::size_t i = 0; i < r.per_pose.size(); ++i) {
      const bool rejected = std::find(r.rejected.begin(), r.rejected.end(), static_cast<int>(i)) != r.rejected.end();
      per_pose.push_back({{"pose", names[i]},
                          {"rotation_residual_deg", r.per_pose[i].rotation_residual_deg},
                          {"translation_residual_m", r.per_pose[i].translation_residual_m},
                          {"rejected", rejected}});
    }
    out["per_pose"] = per_pose;
    out["rejected"] = r.rejected_names;
    out["not_found"] = not_found;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("hand-eye (%s, %zu poses): best method %s, residual RMS %.4f deg, %.3f mm\n", o.mode.c_str(),
              base_from_gripper.size() - r.rejected.size(), calib::HandEyeMethodName(r.method).c_str(),
              r.rotation_residual_deg, 1e3 * r.translation_residual_m);
  auto print_pose = [](const char* label, const Rigid3& pose) {
    const Eigen::Matrix4d m = pose.ToMatrix();
    std::printf("%s:\n", label);
    for (int i = 0; i < 4; ++i) std::printf("  %10.6f %10.6f %10.6f %10.6f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
  };
  print_pose("gripper_from_camera", r.gripper_from_camera);
  if (robot_world) print_pose("base_from_target", r.base_from_target);
  for (const calib::HandEyeMethodResult& m : r.methods) {
    if (m.solved) {
      std::printf("  %-10s %.4f deg %.3f mm (closed form %.4f deg %.3f mm)\n",
                  calib::HandEyeMethodName(m.method).c_str(), m.rotation_residual_deg, 1e3 * m.translation_residual_m,
                  m.initial_rotation_residual_deg, 1e3 * m.initial_translation_residual_m);
    } else {
      std::printf("  %-10s failed: %s\n", calib::HandEyeMethodName(m.method).c_str(), m.error.c_str());
    }
  }
  if (!r.rejected_names.empty()) std::printf("rejected outlier poses: %s\n", Joined(r.rejected_names).c_str());
  return 0;
}

void AddBoardOptions(CLI::App* app, BoardOptions& o) {
  app->add_option("--board", o.board, "Inner corners of the chessboard, WxH")->capture_default_str();
  app->add_option("--square", o.square_m, "Side of a chessboard square [m]")->capture_default_str();
}

}  // namespace

void RegisterCalibrateCommands(CommandRegistry& registry) {
  CLI::App* group = registry.AddGroup(nullptr, "calibrate", "Calibration of cameras, stereo rigs and hand-eye");
  {
    auto o = std::make_shared<CameraOptions>();
    CLI::App* app =
        registry.AddCommand(group, "camera", "One camera's intrinsics and distortion from chessboard images",
                            [o] { return RunCamera(*o); });
    app->add_option("--images", o->images, "Chessboard images, a file or a GLOB such as \"data/left*.jpg\"")
        ->required();
    AddBoardOptions(app, o->board);
    app->add_option("--out", o->out, "Write the camera as OpenCV FileStorage YAML");
    app->add_flag("--json", o->json, "Print JSON {\"rms_px\", \"per_view_px\", \"fx\", \"fy\", \"cx\", \"cy\", ...}");
    app->add_flag("--drop-outliers", o->drop_outliers,
                  "Calibrate again without views whose error exceeds 3x the median");
    app->add_flag("--rational", o->rational, "Estimate k4, k5, k6 as well (OpenCV's rational model)");
    app->add_flag("--fix-aspect-ratio", o->fix_aspect_ratio, "Keep fx = fy");
    app->add_flag("--fix-k3", o->fix_k3, "Keep k3 = 0");
    app->add_flag("--zero-tangent", o->zero_tangent, "Keep p1 = p2 = 0");
  }
  {
    auto o = std::make_shared<StereoOptions>();
    CLI::App* app = registry.AddCommand(group, "stereo", "A stereo pair from chessboard image pairs",
                                        [o] { return RunStereo(*o); });
    app->add_option("--left", o->left, "Left images, a GLOB (pairs by sorted name)")->required();
    app->add_option("--right", o->right, "Right images, a GLOB")->required();
    AddBoardOptions(app, o->board);
    app->add_option("--out", o->out, "Write a presight rig file (docs/calibration.md)");
    app->add_flag("--json", o->json, "Print JSON {\"rms_px\", \"left\", \"right\", \"baseline_m\", ...}");
    app->add_flag("--fix-intrinsics", o->fix_intrinsics, "Keep each camera's single-camera calibration fixed");
  }
  {
    auto o = std::make_shared<HandEyeCommandOptions>();
    CLI::App* app = registry.AddCommand(group, "hand-eye", "Where the camera sits on the gripper (AX = XB or AX = ZB)",
                                        [o] { return RunHandEye(*o); });
    app->add_option("--robot-poses", o->robot_poses,
                    "base_from_gripper per pose: one row-major 4x4 matrix [m] per line, '#' comments")
        ->required();
    app->add_option("--camera-poses", o->camera_poses, "camera_from_target per pose, same format");
    app->add_option("--images", o->images, "Instead of --camera-poses: board images, one per robot pose (GLOB)");
    app->add_option("--intrinsics", o->intrinsics, "With --images: the camera (OpenCV, camera_info or rig file)");
    AddBoardOptions(app, o->board);
    app->add_option("--mode", o->mode, "ax=xb (hand-eye) or ax=zb (robot-world-hand-eye)")
        ->check(CLI::IsMember({"ax=xb", "ax=zb"}))
        ->capture_default_str();
    app->add_flag("--keep-outliers", o->keep_outliers, "Do not reject poses with outlying residuals");
    app->add_flag("--json", o->json, "Print JSON {\"gripper_from_camera\", \"rotation_residual_deg\", ...}");
  }
}

}  // namespace presight::exe
