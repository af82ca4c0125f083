// The messages presight sends over DDS, as plain C++ structs.
//
// Each struct mirrors one IDL type of src/presight/transport/idl/ (the ROS 2 standard messages, with
// the ROS 2 type names on the wire, and presight's own presight_msgs package). Writer<T> and Reader<T>
// (dds.h) convert between these structs and the generated C types, so no other module ever sees a
// Cyclone DDS header.
//
// Every struct has a Validate function: a Writer refuses to send a message that fails it, and a
// Reader rejects a received sample that fails it (it comes from another process, maybe another
// implementation, so it is outside input) with an Error naming the type, the field and the value.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::transport {

// The PUMA 560 has six joints; a setpoint carries exactly this many values per quantity.
inline constexpr std::size_t kSetpointJointCount = 6;

// builtin_interfaces/Time: whole seconds and nanoseconds in [0, 1e9).
struct RosTime {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};

// Site time -> ROS time (floor of the seconds, so nanosec stays in [0, 1e9)). Error kOutOfRange when
// the seconds do not fit ROS's int32 (before 1901 or after 2038 on the Unix epoch).
Result<RosTime> ToRosTime(SiteTime t);
// ROS time -> site time. Error kInvalidArgument when nanosec >= 1e9.
Result<SiteTime> FromRosTime(RosTime t);

// std_msgs/Header.
struct Header {
  SiteTime stamp;        // when the data was taken, on the site clock
  std::string frame_id;  // the coordinate frame of the data
};

// sensor_msgs/JointState: names with positions [rad], velocities [rad/s] and efforts [N m]. Each
// array is either empty (not known) or as long as `names`; every value finite.
struct JointStateMessage {
  Header header;
  std::vector<std::string> names;
  std::vector<double> positions;
  std::vector<double> velocities;
  std::vector<double> efforts;
};
Status Validate(const JointStateMessage& message);

// sensor_msgs/Image: raw pixels in rows of `step` bytes. Encodings understood: "mono8", "rgb8",
// "bgr8", "rgba8", "bgra8", "mono16", "16UC1", "32FC1"; data holds exactly step * height bytes,
// step >= width * bytes per pixel.
struct ImageMessage {
  Header header;
  uint32_t height = 0;
  uint32_t width = 0;
  std::string encoding;
  bool is_bigendian = false;
  uint32_t step = 0;
  std::vector<uint8_t> data;
};
Status Validate(const ImageMessage& message);
// Bytes per pixel of a ROS image encoding, or 0 for an encoding not listed above.
int BytesPerPixel(const std::string& encoding);

// sensor_msgs/CompressedImage: coded bytes, format "jpeg" or "png" (non-empty data).
struct CompressedImageMessage {
  Header header;
  std::string format;
  std::vector<uint8_t> data;
};
Status Validate(const CompressedImageMessage& message);

// sensor_msgs/RegionOfInterest.
struct RegionOfInterest {
  uint32_t x_offset = 0;
  uint32_t y_offset = 0;
  uint32_t height = 0;
  uint32_t width = 0;
  bool do_rectify = false;
};

// sensor_msgs/CameraInfo: intrinsics k (3x3), rectification r (3x3), projection p (3x4), all row-major
// in pixels, distortion d in `distortion_model` ("plumb_bob": k1 k2 p1 p2 k3; "rational_polynomial":
// 8 values). Every value finite.
struct CameraInfoMessage {
  Header header;
  uint32_t height = 0;
  uint32_t width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};
  std::array<double, 9> r{};
  std::array<double, 12> p{};
  uint32_t binning_x = 0;
  uint32_t binning_y = 0;
  RegionOfInterest roi;
};
Status Validate(const CameraInfoMessage& message);

// geometry_msgs/PoseStamped: the pose of a frame in header.frame_id, position [m] and unit
// quaternion (x, y, z, w); finite, quaternion norm within 1e-3 of 1.
struct PoseStampedMessage {
  Header header;
  std::array<double, 3> position{};
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
};
Status Validate(const PoseStampedMessage& message);

// presight_msgs/Setpoint: one joint-space setpoint for site time `site_time`: six positions [rad],
// velocities [rad/s], accelerations [rad/s^2], all finite. sequence_number rises by one per setpoint,
// so a receiver sees gaps (lost samples on a best-effort link).
struct SetpointMessage {
  uint64_t sequence_number = 0;
  SiteTime site_time;
  std::vector<double> positions;
  std::vector<double> velocities;
  std::vector<double> accelerations;
};
Status Validate(const SetpointMessage& message);

// presight_msgs/TaskRequest: a task for the site to run, by name (non-empty) with arguments.
struct TaskRequestMessage {
  uint64_t sequence_number = 0;
  std::string name;
  std::vector<std::string> arguments;
};
Status Validate(const TaskRequestMessage& message);

// What the site says about a task request.
enum class TaskState : uint8_t { kAccepted = 0, kRunning = 1, kSucceeded = 2, kFailed = 3, kRefused = 4 };
// "accepted", "running", ...
std::string_view TaskStateName(TaskState state);

// presight_msgs/TaskStatus: the state of the request numbered acknowledged_sequence, with a message.
struct TaskStatusMessage {
  uint64_t acknowledged_sequence = 0;
  TaskState state = TaskState::kAccepted;
  std::string message;
};
Status Validate(const TaskStatusMessage& message);

// presight_msgs/ClockSync: one NTP-like exchange, nanoseconds: t0 client send and t3 client receive on
// the client's clock, t1 server receive and t2 server send on the server's clock. A ping carries t0,
// the pong adds t1 and t2; t3 is 0 on the wire (the client stamps it on receipt).
struct ClockSyncMessage {
  uint64_t client_id = 0;
  uint64_t sequence_number = 0;
  int64_t t0_ns = 0;
  int64_t t1_ns = 0;
  int64_t t2_ns = 0;
  int64_t t3_ns = 0;
};
Status Validate(const ClockSyncMessage& message);

// presight_msgs/Accuracy: how well the prediction matched the real image taken at `site_time`: PSNR
// [dB] (not NaN; +infinity for identical images), SSIM in [-1, 1], and the ids of parts found changed.
struct AccuracyMessage {
  SiteTime site_time;
  double psnr = 0.0;
  double ssim = 0.0;
  std::vector<uint32_t> changed_part_ids;
};
Status Validate(const AccuracyMessage& message);

// presight_msgs/ImageReceipt: the operator received the image taken at `image_time` at `received_time`
// (both site time; the receipt time as the operator's clock estimate of the site clock), `bytes` coded.
struct ImageReceiptMessage {
  SiteTime image_time;
  SiteTime received_time;
  uint32_t bytes = 0;
};
Status Validate(const ImageReceiptMessage& message);

// presight_msgs/SiteStatus: the site's state of command at `site_time`: the controller's mode name
// (robot::ControlModeName), whether setpoints are accepted (armed), the sequence number of the last
// setpoint applied, the number refused, the number of deadman stops (command stream lost), a message.
struct SiteStatusMessage {
  SiteTime site_time;
  std::string mode;
  bool armed = false;
  uint64_t last_setpoint = 0;
  uint64_t setpoints_refused = 0;
  uint32_t deadman_stops = 0;
  std::string message;
};
Status Validate(const SiteStatusMessage& message);

// presight_msgs/ModelUpdate: the pose of `object` in `parent` (scene frame names, non-empty) measured
// at `site_time`: position [m], unit quaternion (x, y, z, w; norm within 1e-3 of 1), standard
// deviations of position [m] and angle [rad] (finite, >= 0), and the measuring method.
struct ModelUpdateMessage {
  SiteTime site_time;
  std::string object;
  std::string parent;
  std::array<double, 3> position{};
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
  double position_sigma = 0.0;
  double angle_sigma = 0.0;
  std::string source;
};
Status Validate(const ModelUpdateMessage& message);

// presight_msgs/TexturePatch: texels [x, x + width) x [y, y + height) of part `part_id`'s texture
// (width, height >= 1), coded as `format` ("jpeg" or "png", non-empty data), from the image taken at
// `site_time`.
struct TexturePatchMessage {
  SiteTime site_time;
  uint32_t part_id = 0;
  uint32_t x = 0;
  uint32_t y = 0;
  uint32_t width = 0;
  uint32_t height = 0;
  std::string format;
  std::vector<uint8_t> data;
};
Status Validate(const TexturePatchMessage& message);

}  // namespace presight::transport
