#include "presight/calib/calibration_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>
#include <vector>

#include "presight/util/config.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

constexpr double kRotationTolerance = 1e-4;

Status WriteTextAtomically(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error(ErrorCode::kIo, "cannot write '" + path + "': " + std::strerror(errno));
    }
    out << text;
    out.flush();
    if (!out) return Error(ErrorCode::kIo, "writing '" + path + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) {
    std::filesystem::remove(partial, ec);
    return Error(ErrorCode::kIo, "cannot write '" + path + "': " + ec.message());
  }
  return OkStatus();
}

// Loads YAML, hiding OpenCV's "%YAML:1.0" directive (which YAML parsers reject) behind a comment so
// that line numbers stay those of the file.
Result<ConfigNode> LoadYaml(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) return Error(ErrorCode::kNotFound, "cannot read '" + path + "': no such file");
    return Error(ErrorCode::kIo, "cannot read '" + path + "': " + std::strerror(errno));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  if (text.rfind("<?xml", 0) == 0) {
    return Error(ErrorCode::kParse, path + ": OpenCV XML storage is not supported; write the file as YAML");
  }
  if (text.rfind("%YAML:", 0) == 0) text.insert(0, "#");
  return ConfigNode::LoadString(text, path);
}

Result<Eigen::MatrixXd> ReadMatrix(const ConfigNode& parent, std::string_view key, int rows, int cols) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode node, parent.Child(key));
  if (!node.IsMap()) return node.ErrorHere("expected a matrix with rows, cols and data");
  PRESIGHT_ASSIGN_OR_RETURN(const long long r, node.GetInt("rows"));
  PRESIGHT_ASSIGN_OR_RETURN(const long long c, node.GetInt("cols"));
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> data, node.GetDoubleList("data"));
  if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols)) {
    return node.ErrorHere(StringPrintf("expected a %dx%d matrix, got %lldx%lld", rows, cols, r, c));
  }
  if (r <= 0 || c <= 0 || static_cast<long long>(data.size()) != r * c) {
    return node.ErrorHere(
        StringPrintf("a %lldx%lld matrix needs %lld values in data, got %zu", r, c, r * c, data.size()));
  }
  Eigen::MatrixXd m(r, c);
  for (long long i = 0; i < r; ++i) {
    for (long long j = 0; j < c; ++j) m(i, j) = data[static_cast<std::size_t>(i * c + j)];
  }
  return m;
}

Result<Distortion> DistortionFrom(const ConfigNode& node, const std::vector<double>& coefficients) {
  Result<Distortion> d = Distortion::FromCoefficients(coefficients);
  if (!d.ok()) return node.ErrorHere(d.error().message());
  return d;
}

Result<CameraModel> CameraFrom(const ConfigNode& node, const Eigen::Matrix3d& k, const Distortion& distortion,
                               long long width, long long height) {
  if (width <= 0 || height <= 0 || width > 1000000 || height > 1000000) {
    return node.ErrorHere(StringPrintf("image size %lldx%lld must be positive", width, height));
  }
  Result<CameraModel> camera =
      CameraModel::FromIntrinsicMatrix(k, distortion, static_cast<int>(width), static_cast<int>(height));
  if (!camera.ok()) return node.ErrorHere(camera.error().message());
  return camera;
}

std::vector<double> Coefficients(const Distortion& d) {
  const Distortion::Vector v = d.ToVector();
  const int n = d.IsRational() ? 8 : 5;
  return std::vector<double>(v.data(), v.data() + n);
}

std::string List(const double* values, int count) {
  std::string out = "[";
  for (int i = 0; i < count; ++i) out += (i == 0 ? "" : ", ") + FormatShortest(values[i]);
  return out + "]";
}

std::string List(const std::vector<double>& values) {
  return List(values.data(), static_cast<int>(values.size()));
}

template <int R, int C>
std::string RowMajor(const Eigen::Matrix<double, R, C>& m) {
  const Eigen::Matrix<double, R, C, (C == 1 ? Eigen::ColMajor : Eigen::RowMajor)> row_major = m;
  return List(row_major.data(), R * C);
}

std::string RosMatrix(const std::string& indent, int rows, int cols, const std::string& data) {
  return indent + "rows: " + std::to_string(rows) + "\n" + indent + "cols: " + std::to_string(cols) + "\n" + indent +
         "data: " + data + "\n";
}

// --- rig file -------------------------------------------------------------------------------------------

std::string RigCamera(const std::string& name, const CameraModel& c) {
  const Distortion::Vector d = c.distortion.ToVector();
  return name + ":\n  image_width: " + std::to_string(c.width) + "\n  image_height: " + std::to_string(c.height) +
         "\n  fx: " + FormatShortest(c.fx) + "\n  fy: " + FormatShortest(c.fy) + "\n  cx: " + FormatShortest(c.cx) +
         "\n  cy: " + FormatShortest(c.cy) + "\n  distortion: " + List(d.data(), 8) + "  # k1 k2 p1 p2 k3 k4 k5 k6\n";
}

std::string RigPose(const std::string& name, const Rigid3& pose) {
  return name + ":\n  rotation: " + RowMajor<3, 3>(pose.RotationMatrix()) +
         "  # row-major\n  translation_m: " + RowMajor<3, 1>(pose.translation()) + "\n";
}

Result<CameraModel> ReadRigCamera(const ConfigNode& root, std::string_view key) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode node, root.Child(key));
  if (!node.IsMap()) return node.ErrorHere("expected a camera (image_width, image_height, fx, fy, cx, cy, distortion)");
  PRESIGHT_TRY(node.CheckKeys({"image_width", "image_height", "fx", "fy", "cx", "cy", "distortion"}));
  CameraModel c;
  PRESIGHT_ASSIGN_OR_RETURN(const long long width, node.GetInt("image_width"));
  PRESIGHT_ASSIGN_OR_RETURN(const long long height, node.GetInt("image_height"));
  PRESIGHT_ASSIGN_OR_RETURN(c.fx, node.GetDouble("fx"));
  PRESIGHT_ASSIGN_OR_RETURN(c.fy, node.GetDouble("fy"));
  PRESIGHT_ASSIGN_OR_RETURN(c.cx, node.GetDouble("cx"));
  PRESIGHT_ASSIGN_OR_RETURN(c.cy, node.GetDouble("cy"));
  std::vector<double> coefficients(5, 0.0);
  if (node.Has("distortion")) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode d, node.Child("distortion"));
    PRESIGHT_ASSIGN_OR_RETURN(coefficients, d.AsDoubleList());
    PRESIGHT_ASSIGN_OR_RETURN(c.distortion, DistortionFrom(d, coefficients));
  }
  return CameraFrom(node, c.IntrinsicMatrix(), c.distortion, width, height);
}

Result<Eigen::Matrix3d> ReadRotation(const ConfigNode& node, std::string_view key) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode r, node.Child(key));
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, r.AsDoubleList(9));
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = v[static_cast<std::size_t>(i)];
  const double orthogonality = (m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > kRotationTolerance || m.determinant() < 0.0) {
    return r.ErrorHere(
        StringPrintf("not a rotation matrix (|R R^T - I| = %.3g, det = %.6g)", orthogonality, m.determinant()));
  }
  return m;
}

Result<Rigid3> ReadRigPose(const ConfigNode& root, std::string_view key) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode node, root.Child(key));
  if (!node.IsMap()) return node.ErrorHere("expected a pose (rotation, translation_m)");
  PRESIGHT_TRY(node.CheckKeys({"rotation", "translation_m"}));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Matrix3d r, ReadRotation(node, "rotation"));
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> t, node.GetDoubleList("translation_m", 3));
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.block<3, 1>(0, 3) = Eigen::Vector3d(t[0], t[1], t[2]);
  Result<Rigid3> pose = Rigid3::FromMatrix(m, kRotationTolerance);
  if (!pose.ok()) return node.ErrorHere(pose.error().message());
  return pose;
}

template <int R, int C>
Result<Eigen::Matrix<double, R, C>> ReadRowMajor(const ConfigNode& node, std::string_view key) {
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, node.GetDoubleList(key, R * C));
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R * C; ++i) m(i / C, i % C) = v[static_cast<std::size_t>(i)];
  return m;
}

}  // namespace

// --- OpenCV FileStorage ---------------------------------------------------------------------------------

Status WriteOpenCvCameraFile(const std::string& path, const OpenCvCameraFile& file) {
  PRESIGHT_TRY(file.camera.Validate());
  std::string text;
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    cv::Mat k;
    cv::eigen2cv(file.camera.IntrinsicMatrix(), k);
    const std::vector<double> coefficients = Coefficients(file.camera.distortion);
    const cv::Mat d = cv::Mat(coefficients, true).reshape(1, static_cast<int>(coefficients.size()));
    fs << "image_width" << file.camera.width;
    fs << "image_height" << file.camera.height;
    fs << "camera_matrix" << k;
    fs << "distortion_coefficients" << d;
    if (file.avg_reprojection_error_px) fs << "avg_reprojection_error" << *file.avg_reprojection_error_px;
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kInternal, "cannot write '" + path + "': " + e.what());
  }
  return WriteTextAtomically(path, text);
}

Result<OpenCvCameraFile> ReadOpenCvCameraFile(const std::string& path) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, LoadYaml(path));
  if (!root.IsMap()) return root.ErrorHere("expected an OpenCV FileStorage map", ErrorCode::kParse);
  PRESIGHT_ASSIGN_OR_RETURN(const long long width, root.GetInt("image_width"));
  PRESIGHT_ASSIGN_OR_RETURN(const long long height, root.GetInt("image_height"));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd k, ReadMatrix(root, "camera_matrix", 3, 3));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd d, ReadMatrix(root, "distortion_coefficients", -1, -1));
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode d_node, root.Child("distortion_coefficients"));
  if (d.rows() != 1 && d.cols() != 1) return d_node.ErrorHere("expected a row or column of coefficients");
  const std::vector<double> coefficients(d.data(), d.data() + d.size());
  PRESIGHT_ASSIGN_OR_RETURN(const Distortion distortion, DistortionFrom(d_node, coefficients));
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode k_node, root.Child("camera_matrix"));
  OpenCvCameraFile file;
  PRESIGHT_ASSIGN_OR_RETURN(file.camera, CameraFrom(k_node, k, distortion, width, height));
  if (root.Has("avg_reprojection_error")) {
    PRESIGHT_ASSIGN_OR_RETURN(file.avg_reprojection_error_px, root.GetDouble("avg_reprojection_error"));
  }
  return file;
}

// --- ROS camera_info ------------------------------------------------------------------------------------

CameraInfoFile MakeCameraInfo(const CameraModel& camera, const std::string& camera_name) {
  CameraInfoFile info;
  info.camera_name = camera_name;
  info.camera = camera;
  info.projection.leftCols<3>() = camera.IntrinsicMatrix();
  return info;
}

Status WriteCameraInfoFile(const std::string& path, const CameraInfoFile& file) {
  PRESIGHT_TRY(file.camera.Validate());
  const std::vector<double> coefficients = Coefficients(file.camera.distortion);
  const int n = static_cast<int>(coefficients.size());
  std::string text;
  text += "image_width: " + std::to_string(file.camera.width) + "\n";
  text += "image_height: " + std::to_string(file.camera.height) + "\n";
  text += "camera_name: " + file.camera_name + "\n";
  text += "camera_matrix:\n" + RosMatrix("  ", 3, 3, RowMajor<3, 3>(file.camera.IntrinsicMatrix()));
  text += std::string("distortion_model: ") + (n == 8 ? "rational_polynomial" : "plumb_bob") + "\n";
  text += "distortion_coefficients:\n" + RosMatrix("  ", 1, n, List(coefficients));
  text += "rectification_matrix:\n" + RosMatrix("  ", 3, 3, RowMajor<3, 3>(file.rectification));
  text += "projection_matrix:\n" + RosMatrix("  ", 3, 4, RowMajor<3, 4>(file.projection));
  return WriteTextAtomically(path, text);
}

Result<CameraInfoFile> ReadCameraInfoFile(const std::string& path) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, LoadYaml(path));
  if (!root.IsMap()) return root.ErrorHere("expected a camera_info map", ErrorCode::kParse);
  CameraInfoFile info;
  PRESIGHT_ASSIGN_OR_RETURN(const long long width, root.GetInt("image_width"));
  PRESIGHT_ASSIGN_OR_RETURN(const long long height, root.GetInt("image_height"));
  PRESIGHT_ASSIGN_OR_RETURN(info.camera_name, root.GetStringOr("camera_name", "camera"));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd k, ReadMatrix(root, "camera_matrix", 3, 3));
  PRESIGHT_ASSIGN_OR_RETURN(const std::string model, root.GetString("distortion_model"));
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode model_node, root.Child("distortion_model"));
  if (model != "plumb_bob" && model != "rational_polynomial") {
    return model_node.ErrorHere("distortion_model '" + model + "' is not supported (plumb_bob or rational_polynomial)");
  }
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd d, ReadMatrix(root, "distortion_coefficients", -1, -1));
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode d_node, root.Child("distortion_coefficients"));
  const std::vector<double> coefficients(d.data(), d.data() + d.size());
  const std::size_t expected = model == "plumb_bob" ? 5 : 8;
  if (coefficients.size() != expected) {
    return d_node.ErrorHere(
        StringPrintf("%s needs %zu coefficients, got %zu", model.c_str(), expected, coefficients.size()));
  }
  PRESIGHT_ASSIGN_OR_RETURN(const Distortion distortion, DistortionFrom(d_node, coefficients));
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode k_node, root.Child("camera_matrix"));
  PRESIGHT_ASSIGN_OR_RETURN(info.camera, CameraFrom(k_node, k, distortion, width, height));
  if (root.Has("rectification_matrix")) {
    PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd r, ReadMatrix(root, "rectification_matrix", 3, 3));
    info.rectification = r;
  }
  if (root.Has("projection_matrix")) {
    PRESIGHT_ASSIGN_OR_RETURN(const Eigen::MatrixXd p, ReadMatrix(root, "projection_matrix", 3, 4));
    info.projection = p;
  } else {
    info.projection.leftCols<3>() = info.camera.IntrinsicMatrix();
  }
  return info;
}

// --- presight rig ---------------------------------------------------------------------------------------

Status WriteRigFile(const std::string& path, const RigFile& rig) {
  PRESIGHT_TRY(rig.left.Validate());
  PRESIGHT_TRY(rig.right.Validate());
  std::string text = "# presight rig: a calibrated stereo camera pair (format: docs/calibration.md)\n";
  text += "format: presight-rig\nversion: 1\n";
  text += RigCamera("left", rig.left);
  text += RigCamera("right", rig.right);
  text += RigPose("right_from_left", rig.right_from_left);
  if (rig.rms_px) text += "rms_px: " + FormatShortest(*rig.rms_px) + "\n";
  if (rig.rectification) {
    const StereoRectification& r = *rig.rectification;
    text += "rectification:\n";
    text += "  left_rectified_from_left: " + RowMajor<3, 3>(r.left_rectified_from_left) + "\n";
    text += "  right_rectified_from_right: " + RowMajor<3, 3>(r.right_rectified_from_right) + "\n";
    text += "  left_projection: " + RowMajor<3, 4>(r.left_projection) + "\n";
    text += "  right_projection: " + RowMajor<3, 4>(r.right_projection) + "\n";
    text += "  disparity_to_depth: " + RowMajor<4, 4>(r.disparity_to_depth) + "\n";
  }
  if (rig.laser_plane_in_left) {
    text += "laser_plane_in_left: " + RowMajor<4, 1>(*rig.laser_plane_in_left) + "  # p1 x + p2 y + p3 z + p4 = 0\n";
  }
  if (rig.gripper_from_camera) text += RigPose("gripper_from_camera", *rig.gripper_from_camera);
  return WriteTextAtomically(path, text);
}

Result<RigFile> ReadRigFile(const std::string& path) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, LoadYaml(path));
  if (!root.IsMap()) return root.ErrorHere("expected a presight rig map", ErrorCode::kParse);
  PRESIGHT_TRY(root.CheckKeys({"format", "version", "left", "right", "right_from_left", "rms_px", "rectification",
                               "laser_plane_in_left", "gripper_from_camera"}));
  PRESIGHT_ASSIGN_OR_RETURN(const std::string format, root.GetString("format"));
  if (format != "presight-rig") {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode f, root.Child("format"));
    return f.ErrorHere("expected 'presight-rig', got '" + format + "'");
  }
  PRESIGHT_ASSIGN_OR_RETURN(const long long version, root.GetIntOr("version", 1));
  if (version != 1) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode v, root.Child("version"));
    return v.ErrorHere(StringPrintf("version %lld is not supported (1)", version));
  }
  RigFile rig;
  PRESIGHT_ASSIGN_OR_RETURN(rig.left, ReadRigCamera(root, "left"));
  PRESIGHT_ASSIGN_OR_RETURN(rig.right, ReadRigCamera(root, "right"));
  PRESIGHT_ASSIGN_OR_RETURN(rig.right_from_left, ReadRigPose(root, "right_from_left"));
  if (root.Has("rms_px")) {
    PRESIGHT_ASSIGN_OR_RETURN(rig.rms_px, root.GetDouble("rms_px"));
  }
  if (root.Has("rectification")) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode r, root.Child("rectification"));
    PRESIGHT_TRY(r.CheckKeys({"left_rectified_from_left", "right_rectified_from_right", "left_projection",
                              "right_projection", "disparity_to_depth"}));
    StereoRectification rect;
    PRESIGHT_ASSIGN_OR_RETURN(rect.left_rectified_from_left, ReadRotation(r, "left_rectified_from_left"));
    PRESIGHT_ASSIGN_OR_RETURN(rect.right_rectified_from_right, ReadRotation(r, "right_rectified_from_right"));
    PRESIGHT_ASSIGN_OR_RETURN(rect.left_projection, (ReadRowMajor<3, 4>(r, "left_projection")));
    PRESIGHT_ASSIGN_OR_RETURN(rect.right_projection, (ReadRowMajor<3, 4>(r, "right_projection")));
    PRESIGHT_ASSIGN_OR_RETURN(rect.disparity_to_depth, (ReadRowMajor<4, 4>(r, "disparity_to_depth")));
    rig.rectification = rect;
  }
  if (root.Has("laser_plane_in_left")) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode p, root.Child("laser_plane_in_left"));
    PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, p.AsDoubleList(4));
    const Eigen::Vector4d plane(v[0], v[1], v[2], v[3]);
    if (plane.head<3>().norm() == 0.0) return p.ErrorHere("the plane normal (p1, p2, p3) must not be zero");
    rig.laser_plane_in_left = plane;
  }
  if (root.Has("gripper_from_camera")) {
    PRESIGHT_ASSIGN_OR_RETURN(rig.gripper_from_camera, ReadRigPose(root, "gripper_from_camera"));
  }
  return rig;
}

Result<CameraModel> ReadCameraModelFile(const std::string& path) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, LoadYaml(path));
  if (root.IsMap() && root.Has("format")) {
    PRESIGHT_ASSIGN_OR_RETURN(const RigFile rig, ReadRigFile(path));
    return rig.left;
  }
  if (root.IsMap() && root.Has("distortion_model")) {
    PRESIGHT_ASSIGN_OR_RETURN(const CameraInfoFile info, ReadCameraInfoFile(path));
    return info.camera;
  }
  PRESIGHT_ASSIGN_OR_RETURN(const OpenCvCameraFile file, ReadOpenCvCameraFile(path));
  return file.camera;
}

// --- pose lists -----------------------------------------------------------------------------------------

Result<PoseList> ReadPoseListFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    if (!std::filesystem::exists(path)) return Error(ErrorCode::kNotFound, "cannot read '" + path + "': no such file");
    return Error(ErrorCode::kIo, "cannot read '" + path + "': " + std::strerror(errno));
  }
  PoseList list;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::vector<std::string_view> tokens = SplitWhitespace(line);
    if (tokens.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    if (tokens.size() != 16) {
      return Error(ErrorCode::kParse,
                   where + StringPrintf("expected 16 numbers (a row-major 4x4 matrix), got %zu", tokens.size()));
    }
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) {
      const std::optional<double> v = ParseFiniteDouble(tokens[static_cast<std::size_t>(i)]);
      if (!v) {
        return Error(ErrorCode::kParse, where + StringPrintf("value %d '%s' is not a number", i + 1,
                                                             std::string(tokens[static_cast<std::size_t>(i)]).c_str()));
      }
      m(i / 4, i % 4) = *v;
    }
    Result<Rigid3> pose = Rigid3::FromMatrix(m, kRotationTolerance);
    if (!pose.ok())
      return Error(ErrorCode::kInvalidArgument, where + "not a rigid transform: " + pose.error().message());
    list.poses.push_back(*pose);
    list.lines.push_back(line_number);
  }
  if (in.bad()) return Error(ErrorCode::kIo, "reading '" + path + "' failed");
  return list;
}

Status WritePoseListFile(const std::string& path, const std::vector<Rigid3>& poses, const std::string& comment) {
  std::string text;
  if (!comment.empty()) text += "# " + comment + "\n";
  for (const Rigid3& pose : poses) {
    const Eigen::Matrix4d m = pose.ToMatrix();
    for (int i = 0; i < 16; ++i) text += (i == 0 ? "" : " ") + FormatShortest(m(i / 4, i % 4));
    text += "\n";
  }
  return WriteTextAtomically(path, text);
}

}  // namespace presight::calib
