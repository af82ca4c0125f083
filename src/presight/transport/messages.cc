#include "presight/transport/messages.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace presight::transport {
namespace {

constexpr int64_t kNanosecondsPerSecond = 1'000'000'000;

Error Invalid(std::string_view type, const std::string& what) {
  return Error(ErrorCode::kInvalidArgument, fmt::format("invalid {}: {}", type, what));
}

// The first non-finite entry of `values`, as an error naming `type`.`field`[i], or OK.
Status CheckFinite(std::string_view type, std::string_view field, const double* values, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) {
      return Invalid(type, fmt::format("{}[{}] is {}; it must be finite", field, i, values[i]));
    }
  }
  return OkStatus();
}

Status CheckFinite(std::string_view type, std::string_view field, const std::vector<double>& values) {
  return CheckFinite(type, field, values.data(), values.size());
}

// An array that is either empty or as long as `expected` (the joint names).
Status CheckEmptyOrSize(std::string_view type, std::string_view field, std::size_t size, std::size_t expected) {
  if (size != 0 && size != expected) {
    return Invalid(type, fmt::format("{} has {} values for {} joint names; it must have 0 or {}", field, size, expected,
                                     expected));
  }
  return OkStatus();
}

Status CheckExactSize(std::string_view type, std::string_view field, std::size_t size, std::size_t expected) {
  if (size != expected) {
    return Invalid(type, fmt::format("{} has {} values; it must have {} (one per joint)", field, size, expected));
  }
  return OkStatus();
}

}  // namespace

Result<RosTime> ToRosTime(SiteTime t) {
  const int64_t ns = t.time_since_epoch().count();
  int64_t sec = ns / kNanosecondsPerSecond;
  int64_t nanosec = ns % kNanosecondsPerSecond;
  if (nanosec < 0) {
    nanosec += kNanosecondsPerSecond;
    sec -= 1;
  }
  if (sec < std::numeric_limits<int32_t>::min() || sec > std::numeric_limits<int32_t>::max()) {
    return Error(ErrorCode::kOutOfRange,
                 fmt::format("site time {} s does not fit a ROS time (int32 seconds)", Seconds(t)));
  }
  return RosTime{static_cast<int32_t>(sec), static_cast<uint32_t>(nanosec)};
}

Result<SiteTime> FromRosTime(RosTime t) {
  if (t.nanosec >= kNanosecondsPerSecond) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("ROS time has nanosec {}; it must be below 1000000000", t.nanosec));
  }
  return SiteTime(Duration(static_cast<int64_t>(t.sec) * kNanosecondsPerSecond + static_cast<int64_t>(t.nanosec)));
}

Status Validate(const JointStateMessage& message) {
  constexpr std::string_view kType = "JointState";
  const std::size_t n = message.names.size();
  PRESIGHT_TRY(CheckEmptyOrSize(kType, "position", message.positions.size(), n));
  PRESIGHT_TRY(CheckEmptyOrSize(kType, "velocity", message.velocities.size(), n));
  PRESIGHT_TRY(CheckEmptyOrSize(kType, "effort", message.efforts.size(), n));
  PRESIGHT_TRY(CheckFinite(kType, "position", message.positions));
  PRESIGHT_TRY(CheckFinite(kType, "velocity", message.velocities));
  PRESIGHT_TRY(CheckFinite(kType, "effort", message.efforts));
  return OkStatus();
}

int BytesPerPixel(const std::string& encoding) {
  if (encoding == "mono8") return 1;
  if (encoding == "rgb8" || encoding == "bgr8") return 3;
  if (encoding == "rgba8" || encoding == "bgra8" || encoding == "32FC1") return 4;
  if (encoding == "mono16" || encoding == "16UC1") return 2;
  return 0;
}

Status Validate(const ImageMessage& message) {
  constexpr std::string_view kType = "Image";
  const int bytes_per_pixel = BytesPerPixel(message.encoding);
  if (bytes_per_pixel == 0) {
    return Invalid(kType, fmt::format("unknown encoding '{}' (known: mono8, rgb8, bgr8, rgba8, bgra8, mono16, "
                                      "16UC1, 32FC1)",
                                      message.encoding));
  }
  const uint64_t row_bytes = static_cast<uint64_t>(message.width) * static_cast<uint64_t>(bytes_per_pixel);
  if (message.step < row_bytes) {
    return Invalid(kType, fmt::format("step {} is less than width {} x {} bytes per pixel ({})", message.step,
                                      message.width, bytes_per_pixel, message.encoding));
  }
  const uint64_t expected = static_cast<uint64_t>(message.step) * message.height;
  if (message.data.size() != expected) {
    return Invalid(kType, fmt::format("data has {} bytes; step {} x height {} needs {}", message.data.size(),
                                      message.step, message.height, expected));
  }
  return OkStatus();
}

Status Validate(const CompressedImageMessage& message) {
  constexpr std::string_view kType = "CompressedImage";
  if (message.format.empty()) return Invalid(kType, "format is empty (expected e.g. \"jpeg\" or \"png\")");
  if (message.data.empty()) return Invalid(kType, fmt::format("data is empty (format '{}')", message.format));
  return OkStatus();
}

Status Validate(const CameraInfoMessage& message) {
  constexpr std::string_view kType = "CameraInfo";
  PRESIGHT_TRY(CheckFinite(kType, "d", message.d));
  PRESIGHT_TRY(CheckFinite(kType, "k", message.k.data(), message.k.size()));
  PRESIGHT_TRY(CheckFinite(kType, "r", message.r.data(), message.r.size()));
  PRESIGHT_TRY(CheckFinite(kType, "p", message.p.data(), message.p.size()));
  return OkStatus();
}

Status Validate(const PoseStampedMessage& message) {
  constexpr std::string_view kType = "PoseStamped";
  PRESIGHT_TRY(CheckFinite(kType, "pose.position", message.position.data(), message.position.size()));
  PRESIGHT_TRY(
      CheckFinite(kType, "pose.orientation", message.orientation_xyzw.data(), message.orientation_xyzw.size()));
  double norm2 = 0.0;
  for (double q : message.orientation_xyzw) norm2 += q * q;
  const double norm = std::sqrt(norm2);
  if (std::abs(norm - 1.0) > 1e-3) {
    return Invalid(kType, fmt::format("pose.orientation has norm {}; it must be a unit quaternion", norm));
  }
  return OkStatus();
}

Status Validate(const SetpointMessage& message) {
  constexpr std::string_view kType = "Setpoint";
  PRESIGHT_TRY(CheckExactSize(kType, "position", message.positions.size(), kSetpointJointCount));
  PRESIGHT_TRY(CheckExactSize(kType, "velocity", message.velocities.size(), kSetpointJointCount));
  PRESIGHT_TRY(CheckExactSize(kType, "acceleration", message.accelerations.size(), kSetpointJointCount));
  PRESIGHT_TRY(CheckFinite(kType, "position", message.positions));
  PRESIGHT_TRY(CheckFinite(kType, "velocity", message.velocities));
  PRESIGHT_TRY(CheckFinite(kType, "acceleration", message.accelerations));
  return OkStatus();
}

Status Validate(const TaskRequestMessage& message) {
  if (message.name.empty()) {
    return Invalid("TaskRequest", fmt::format("name is empty (sequence number {})", message.sequence_number));
  }
  return OkStatus();
}

std::string_view TaskStateName(TaskState state) {
  switch (state) {
    case TaskState::kAccepted: return "accepted";
    case TaskState::kRunning: return "running";
    case TaskState::kSucceeded: return "succeeded";
    case TaskState::kFailed: return "failed";
    case TaskState::kRefused: return "refused";
  }
  return "unknown";
}

Status Validate(const TaskStatusMessage& message) {
  if (static_cast<uint8_t>(message.state) > static_cast<uint8_t>(TaskState::kRefused)) {
    return Invalid("TaskStatus", fmt::format("state is {}; it must be 0..4 (accepted, running, succeeded, failed, "
                                             "refused)",
                                             static_cast<int>(message.state)));
  }
  return OkStatus();
}

Status Validate(const ClockSyncMessage& message) {
  if (message.t0_ns < 0 || message.t1_ns < 0 || message.t2_ns < 0 || message.t3_ns < 0) {
    return Invalid("ClockSync", fmt::format("negative time stamp (t0 {} t1 {} t2 {} t3 {} ns)", message.t0_ns,
                                            message.t1_ns, message.t2_ns, message.t3_ns));
  }
  if (message.t2_ns < message.t1_ns) {
    return Invalid("ClockSync", fmt::format("server send time t2 {} ns is before its receive time t1 {} ns",
                                            message.t2_ns, message.t1_ns));
  }
  return OkStatus();
}

Status Validate(const AccuracyMessage& message) {
  constexpr std::string_view kType = "Accuracy";
  if (std::isnan(message.psnr) || message.psnr == -std::numeric_limits<double>::infinity()) {
    return Invalid(kType, fmt::format("psnr is {}; it must be a number or +infinity", message.psnr));
  }
  if (!std::isfinite(message.ssim) || message.ssim < -1.0 || message.ssim > 1.0) {
    return Invalid(kType, fmt::format("ssim is {}; it must be in [-1, 1]", message.ssim));
  }
  return OkStatus();
}

Status Validate(const ImageReceiptMessage& message) {
  if (message.received_time < message.image_time) {
    return Invalid("ImageReceipt", fmt::format("received at {} ns, before the image was taken ({} ns)",
                                               message.received_time.time_since_epoch().count(),
                                               message.image_time.time_since_epoch().count()));
  }
  return OkStatus();
}

Status Validate(const SiteStatusMessage& message) {
  if (message.mode.empty()) return Invalid("SiteStatus", "mode is empty");
  return OkStatus();
}

Status Validate(const ModelUpdateMessage& message) {
  constexpr std::string_view kType = "ModelUpdate";
  if (message.object.empty() || message.parent.empty()) {
    return Invalid(kType, fmt::format("object '{}' and parent '{}' must be named", message.object, message.parent));
  }
  for (double v : message.position) {
    if (!std::isfinite(v)) return Invalid(kType, fmt::format("position of '{}' is not finite", message.object));
  }
  double norm2 = 0.0;
  for (double v : message.orientation_xyzw) {
    if (!std::isfinite(v)) return Invalid(kType, fmt::format("orientation of '{}' is not finite", message.object));
    norm2 += v * v;
  }
  if (std::abs(std::sqrt(norm2) - 1.0) > 1e-3) {
    return Invalid(kType, fmt::format("orientation of '{}' has norm {}; it must be a unit quaternion", message.object,
                                      std::sqrt(norm2)));
  }
  if (!std::isfinite(message.position_sigma) || message.position_sigma < 0.0 || !std::isfinite(message.angle_sigma) ||
      message.angle_sigma < 0.0) {
    return Invalid(kType, fmt::format("standard deviations of '{}' must be finite and >= 0 (got {} m, {} rad)",
                                      message.object, message.position_sigma, message.angle_sigma));
  }
  return OkStatus();
}

Status Validate(const TexturePatchMessage& message) {
  constexpr std::string_view kType = "TexturePatch";
  if (message.width == 0 || message.height == 0) {
    return Invalid(kType, fmt::format("patch of part {} is {}x{}; it must be at least 1x1", message.part_id,
                                      message.width, message.height));
  }
  if (message.format != "jpeg" && message.format != "png") {
    return Invalid(kType,
                   fmt::format("format '{}' of part {}'s patch must be jpeg or png", message.format, message.part_id));
  }
  if (message.data.empty()) return Invalid(kType, fmt::format("patch of part {} has no data", message.part_id));
  return OkStatus();
}

}  // namespace presight::transport
