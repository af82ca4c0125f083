// Calibration files: the formats other tools read and write, and presight's rig file.
//
//   OpenCV FileStorage YAML, with the keys of OpenCV's calibration samples: image_width, image_height,
//     camera_matrix (3x3 !!opencv-matrix), distortion_coefficients (4, 5 or 8 values, rows x cols
//     either way), avg_reprojection_error (optional). Other keys are ignored (the samples write more).
//   ROS camera_info YAML (camera_calibration_parsers): image_width, image_height, camera_name,
//     camera_matrix {rows: 3, cols: 3, data}, distortion_model (plumb_bob with 5 coefficients or
//     rational_polynomial with 8), distortion_coefficients {rows: 1, cols: N, data},
//     rectification_matrix (3x3), projection_matrix (3x4).
//   Pose lists (hand-eye input): text, one pose per line as 16 numbers, a row-major 4x4 homogeneous
//     matrix in metres; '#' starts a comment; blank lines are skipped.
//   The presight rig file (docs/calibration.md): both cameras of a stereo head, right_from_left, and
//     optionally the rectification, the laser plane in the left camera frame and the hand-eye
//     gripper_from_camera.
//
// Reading never aborts: every error names the file, the line and the key, as util/config.h does
// ("rig.yaml:7: key 'left.fx': expected a number, got 'fast'"). Writing replaces the file atomically
// (written to "<path>.partial", then renamed).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "presight/calib/chessboard.h"
#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::calib {

// A camera in OpenCV's FileStorage format.
struct OpenCvCameraFile {
  CameraModel camera;
  std::optional<double> avg_reprojection_error_px;
};

// Writes `file` as OpenCV FileStorage YAML (cv::FileStorage writes it; 5 distortion coefficients, or 8
// when the model is rational). Errors: kIo when the file cannot be written.
Status WriteOpenCvCameraFile(const std::string& path, const OpenCvCameraFile& file);
// Reads an OpenCV FileStorage YAML camera (as written by WriteOpenCvCameraFile or OpenCV's samples).
Result<OpenCvCameraFile> ReadOpenCvCameraFile(const std::string& path);

// A camera in ROS's camera_info format.
struct CameraInfoFile {
  std::string camera_name = "camera";
  CameraModel camera;
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();                   // rectified_from_camera (R)
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();  // P, pixels
};

// A camera_info for an unrectified camera: R = I, P = [K | 0].
CameraInfoFile MakeCameraInfo(const CameraModel& camera, const std::string& camera_name);
// Writes camera_info YAML: distortion_model plumb_bob (5 coefficients), or rational_polynomial (8)
// when the model is rational.
Status WriteCameraInfoFile(const std::string& path, const CameraInfoFile& file);
// Reads camera_info YAML. Errors name the key: an unknown distortion_model, a matrix of the wrong size.
Result<CameraInfoFile> ReadCameraInfoFile(const std::string& path);

// The presight rig file.
struct RigFile {
  CameraModel left;
  CameraModel right;
  Rigid3 right_from_left;        // points in the left camera frame to the right camera frame, metres
  std::optional<double> rms_px;  // stereo RMS reprojection error of the calibration
  std::optional<StereoRectification> rectification;
  // The laser plane p1 x + p2 y + p3 z + p4 = 0 in the left camera frame (x, y, z in metres).
  std::optional<Eigen::Vector4d> laser_plane_in_left;
  // The left camera on the robot's gripper (hand-eye).
  std::optional<Rigid3> gripper_from_camera;
};

Status WriteRigFile(const std::string& path, const RigFile& rig);
// Reads a rig file. Unknown keys are errors (misspellings), rotations must be orthonormal to 1e-4.
Result<RigFile> ReadRigFile(const std::string& path);

// Reads one camera from any of the three formats (for the rig file: the left camera). The format is
// recognised by its keys: `format: presight-rig`, `distortion_model` (camera_info), or else OpenCV.
Result<CameraModel> ReadCameraModelFile(const std::string& path);

// Poses read from a pose list file, with the line each came from.
struct PoseList {
  std::vector<Rigid3> poses;
  std::vector<int> lines;  // 1-based line numbers, one per pose
};

// Reads a pose list. Errors name the file and line: "poses.txt:4: expected 16 numbers (a row-major 4x4
// matrix), got 12", "poses.txt:5: value 3 'x' is not a number", "poses.txt:6: not a rigid transform:
// transform matrix rotation part is not a rotation (...)" (rotations must be orthonormal to 1e-4).
Result<PoseList> ReadPoseListFile(const std::string& path);
// Writes a pose list (full precision), with `comment` as a first line after '# ' when not empty.
Status WritePoseListFile(const std::string& path, const std::vector<Rigid3>& poses, const std::string& comment = "");

}  // namespace presight::calib
