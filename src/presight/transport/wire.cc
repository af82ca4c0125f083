#include "presight/transport/wire.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

namespace presight::transport::internal {
namespace {

// A sequence view of `values` for writing (not released by Cyclone).
template <typename Sequence, typename T>
Sequence View(const std::vector<T>& values) {
  Sequence sequence{};
  sequence._maximum = static_cast<uint32_t>(values.size());
  sequence._length = static_cast<uint32_t>(values.size());
  sequence._buffer = values.empty() ? nullptr : const_cast<T*>(values.data());
  sequence._release = false;
  return sequence;
}

dds_sequence_string ViewStrings(const std::vector<std::string>& values, Scratch& scratch) {
  std::vector<char*>& pointers = scratch.string_arrays.emplace_back();
  pointers.reserve(values.size());
  for (const std::string& value : values) pointers.push_back(const_cast<char*>(value.c_str()));
  dds_sequence_string sequence{};
  sequence._maximum = static_cast<uint32_t>(pointers.size());
  sequence._length = static_cast<uint32_t>(pointers.size());
  sequence._buffer = pointers.empty() ? nullptr : pointers.data();
  sequence._release = false;
  return sequence;
}

char* ViewString(const std::string& value) {
  return const_cast<char*>(value.c_str());
}

Error Malformed(std::string_view field, const std::string& what) {
  return Error(ErrorCode::kParse, fmt::format("malformed sample: {} {}", field, what));
}

// Copies a received sequence; a length with no buffer is malformed.
template <typename T, typename Sequence>
Result<std::vector<T>> Copy(const Sequence& sequence, std::string_view field) {
  if (sequence._length == 0) return std::vector<T>{};
  if (sequence._buffer == nullptr) return Malformed(field, fmt::format("has length {} and no data", sequence._length));
  return std::vector<T>(sequence._buffer, sequence._buffer + sequence._length);
}

std::string CopyString(const char* value) {
  return value == nullptr ? std::string() : std::string(value);
}

Result<std::vector<std::string>> CopyStrings(const dds_sequence_string& sequence, std::string_view field) {
  if (sequence._length == 0) return std::vector<std::string>{};
  if (sequence._buffer == nullptr) return Malformed(field, fmt::format("has length {} and no data", sequence._length));
  std::vector<std::string> values;
  values.reserve(sequence._length);
  for (uint32_t i = 0; i < sequence._length; ++i) values.push_back(CopyString(sequence._buffer[i]));
  return values;
}

Status HeaderToWire(const Header& header, std_msgs_msg_dds__Header_& wire) {
  PRESIGHT_ASSIGN_OR_RETURN(const RosTime stamp, ToRosTime(header.stamp));
  wire.stamp.sec = stamp.sec;
  wire.stamp.nanosec = stamp.nanosec;
  wire.frame_id = ViewString(header.frame_id);
  return OkStatus();
}

Result<Header> HeaderFromWire(const std_msgs_msg_dds__Header_& wire) {
  Header header;
  auto stamp = FromRosTime(RosTime{wire.stamp.sec, wire.stamp.nanosec});
  if (!stamp) return stamp.error().WithContext("header.stamp");
  header.stamp = *stamp;
  header.frame_id = CopyString(wire.frame_id);
  return header;
}

}  // namespace

// sensor_msgs/JointState

Status Wire<JointStateMessage>::ToWire(const JointStateMessage& message, Sample& sample, Scratch& scratch) {
  PRESIGHT_TRY(HeaderToWire(message.header, sample.header));
  sample.name = ViewStrings(message.names, scratch);
  sample.position = View<dds_sequence_double>(message.positions);
  sample.velocity = View<dds_sequence_double>(message.velocities);
  sample.effort = View<dds_sequence_double>(message.efforts);
  return OkStatus();
}

Result<JointStateMessage> Wire<JointStateMessage>::FromWire(const Sample& sample) {
  JointStateMessage message;
  PRESIGHT_ASSIGN_OR_RETURN(message.header, HeaderFromWire(sample.header));
  PRESIGHT_ASSIGN_OR_RETURN(message.names, CopyStrings(sample.name, "name"));
  PRESIGHT_ASSIGN_OR_RETURN(message.positions, Copy<double>(sample.position, "position"));
  PRESIGHT_ASSIGN_OR_RETURN(message.velocities, Copy<double>(sample.velocity, "velocity"));
  PRESIGHT_ASSIGN_OR_RETURN(message.efforts, Copy<double>(sample.effort, "effort"));
  return message;
}

// sensor_msgs/Image

Status Wire<ImageMessage>::ToWire(const ImageMessage& message, Sample& sample, Scratch& /*scratch*/) {
  PRESIGHT_TRY(HeaderToWire(message.header, sample.header));
  sample.height = message.height;
  sample.width = message.width;
  sample.encoding = ViewString(message.encoding);
  sample.is_bigendian = message.is_bigendian ? 1 : 0;
  sample.step = message.step;
  sample.data = View<dds_sequence_uint8>(message.data);
  return OkStatus();
}

Result<ImageMessage> Wire<ImageMessage>::FromWire(const Sample& sample) {
  ImageMessage message;
  PRESIGHT_ASSIGN_OR_RETURN(message.header, HeaderFromWire(sample.header));
  message.height = sample.height;
  message.width = sample.width;
  message.encoding = CopyString(sample.encoding);
  message.is_bigendian = sample.is_bigendian != 0;
  message.step = sample.step;
  PRESIGHT_ASSIGN_OR_RETURN(message.data, Copy<uint8_t>(sample.data, "data"));
  return message;
}

// sensor_msgs/CompressedImage

Status Wire<CompressedImageMessage>::ToWire(const CompressedImageMessage& message, Sample& sample,
                                            Scratch& /*scratch*/) {
  PRESIGHT_TRY(HeaderToWire(message.header, sample.header));
  sample.format = ViewString(message.format);
  sample.data = View<dds_sequence_uint8>(message.data);
  return OkStatus();
}

Result<CompressedImageMessage> Wire<CompressedImageMessage>::FromWire(const Sample& sample) {
  CompressedImageMessage message;
  PRESIGHT_ASSIGN_OR_RETURN(message.header, HeaderFromWire(sample.header));
  message.format = CopyString(sample.format);
  PRESIGHT_ASSIGN_OR_RETURN(message.data, Copy<uint8_t>(sample.data, "data"));
  return message;
}

// sensor_msgs/CameraInfo

Status Wire<CameraInfoMessage>::ToWire(const CameraInfoMessage& message, Sample& sample, Scratch& /*scratch*/) {
  PRESIGHT_TRY(HeaderToWire(message.header, sample.header));
  sample.height = message.height;
  sample.width = message.width;
  sample.distortion_model = ViewString(message.distortion_model);
  sample.d = View<dds_sequence_double>(message.d);
  std::copy(message.k.begin(), message.k.end(), sample.k);
  std::copy(message.r.begin(), message.r.end(), sample.r);
  std::copy(message.p.begin(), message.p.end(), sample.p);
  sample.binning_x = message.binning_x;
  sample.binning_y = message.binning_y;
  sample.roi.x_offset = message.roi.x_offset;
  sample.roi.y_offset = message.roi.y_offset;
  sample.roi.height = message.roi.height;
  sample.roi.width = message.roi.width;
  sample.roi.do_rectify = message.roi.do_rectify;
  return OkStatus();
}

Result<CameraInfoMessage> Wire<CameraInfoMessage>::FromWire(const Sample& sample) {
  CameraInfoMessage message;
  PRESIGHT_ASSIGN_OR_RETURN(message.header, HeaderFromWire(sample.header));
  message.height = sample.height;
  message.width = sample.width;
  message.distortion_model = CopyString(sample.distortion_model);
  PRESIGHT_ASSIGN_OR_RETURN(message.d, Copy<double>(sample.d, "d"));
  std::copy(sample.k, sample.k + 9, message.k.begin());
  std::copy(sample.r, sample.r + 9, message.r.begin());
  std::copy(sample.p, sample.p + 12, message.p.begin());
  message.binning_x = sample.binning_x;
  message.binning_y = sample.binning_y;
  message.roi = RegionOfInterest{sample.roi.x_offset, sample.roi.y_offset, sample.roi.height, sample.roi.width,
                                 sample.roi.do_rectify};
  return message;
}

// geometry_msgs/PoseStamped

Status Wire<PoseStampedMessage>::ToWire(const PoseStampedMessage& message, Sample& sample, Scratch& /*scratch*/) {
  PRESIGHT_TRY(HeaderToWire(message.header, sample.header));
  sample.pose.position = geometry_msgs_msg_dds__Point_{message.position[0], message.position[1], message.position[2]};
  sample.pose.orientation =
      geometry_msgs_msg_dds__Quaternion_{message.orientation_xyzw[0], message.orientation_xyzw[1],
                                         message.orientation_xyzw[2], message.orientation_xyzw[3]};
  return OkStatus();
}

Result<PoseStampedMessage> Wire<PoseStampedMessage>::FromWire(const Sample& sample) {
  PoseStampedMessage message;
  PRESIGHT_ASSIGN_OR_RETURN(message.header, HeaderFromWire(sample.header));
  message.position = {sample.pose.position.x, sample.pose.position.y, sample.pose.position.z};
  message.orientation_xyzw = {sample.pose.orientation.x, sample.pose.orientation.y, sample.pose.orientation.z,
                              sample.pose.orientation.w};
  return message;
}

// presight_msgs/Setpoint

Status Wire<SetpointMessage>::ToWire(const SetpointMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.sequence_number = message.sequence_number;
  sample.site_time_ns = message.site_time.time_since_epoch().count();
  sample.position = View<dds_sequence_double>(message.positions);
  sample.velocity = View<dds_sequence_double>(message.velocities);
  sample.acceleration = View<dds_sequence_double>(message.accelerations);
  return OkStatus();
}

Result<SetpointMessage> Wire<SetpointMessage>::FromWire(const Sample& sample) {
  SetpointMessage message;
  message.sequence_number = sample.sequence_number;
  message.site_time = SiteTime(Duration(sample.site_time_ns));
  PRESIGHT_ASSIGN_OR_RETURN(message.positions, Copy<double>(sample.position, "position"));
  PRESIGHT_ASSIGN_OR_RETURN(message.velocities, Copy<double>(sample.velocity, "velocity"));
  PRESIGHT_ASSIGN_OR_RETURN(message.accelerations, Copy<double>(sample.acceleration, "acceleration"));
  return message;
}

// presight_msgs/TaskRequest

Status Wire<TaskRequestMessage>::ToWire(const TaskRequestMessage& message, Sample& sample, Scratch& scratch) {
  sample.sequence_number = message.sequence_number;
  sample.name = ViewString(message.name);
  sample.arguments = ViewStrings(message.arguments, scratch);
  return OkStatus();
}

Result<TaskRequestMessage> Wire<TaskRequestMessage>::FromWire(const Sample& sample) {
  TaskRequestMessage message;
  message.sequence_number = sample.sequence_number;
  message.name = CopyString(sample.name);
  PRESIGHT_ASSIGN_OR_RETURN(message.arguments, CopyStrings(sample.arguments, "arguments"));
  return message;
}

// presight_msgs/TaskStatus

Status Wire<TaskStatusMessage>::ToWire(const TaskStatusMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.acknowledged_sequence = message.acknowledged_sequence;
  sample.state = static_cast<uint8_t>(message.state);
  sample.message = ViewString(message.message);
  return OkStatus();
}

Result<TaskStatusMessage> Wire<TaskStatusMessage>::FromWire(const Sample& sample) {
  TaskStatusMessage message;
  message.acknowledged_sequence = sample.acknowledged_sequence;
  message.state = static_cast<TaskState>(sample.state);
  message.message = CopyString(sample.message);
  return message;
}

// presight_msgs/ClockSync

Status Wire<ClockSyncMessage>::ToWire(const ClockSyncMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.client_id = message.client_id;
  sample.sequence_number = message.sequence_number;
  sample.t0_ns = message.t0_ns;
  sample.t1_ns = message.t1_ns;
  sample.t2_ns = message.t2_ns;
  sample.t3_ns = message.t3_ns;
  return OkStatus();
}

Result<ClockSyncMessage> Wire<ClockSyncMessage>::FromWire(const Sample& sample) {
  return ClockSyncMessage{sample.client_id, sample.sequence_number, sample.t0_ns,
                          sample.t1_ns,     sample.t2_ns,           sample.t3_ns};
}

// presight_msgs/Accuracy

Status Wire<AccuracyMessage>::ToWire(const AccuracyMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.site_time_ns = message.site_time.time_since_epoch().count();
  sample.psnr = message.psnr;
  sample.ssim = message.ssim;
  sample.changed_part_ids = View<dds_sequence_uint32>(message.changed_part_ids);
  return OkStatus();
}

Result<AccuracyMessage> Wire<AccuracyMessage>::FromWire(const Sample& sample) {
  AccuracyMessage message;
  message.site_time = SiteTime(Duration(sample.site_time_ns));
  message.psnr = sample.psnr;
  message.ssim = sample.ssim;
  PRESIGHT_ASSIGN_OR_RETURN(message.changed_part_ids, Copy<uint32_t>(sample.changed_part_ids, "changed_part_ids"));
  return message;
}

// presight_msgs/ImageReceipt

Status Wire<ImageReceiptMessage>::ToWire(const ImageReceiptMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.image_time_ns = message.image_time.time_since_epoch().count();
  sample.received_time_ns = message.received_time.time_since_epoch().count();
  sample.bytes = message.bytes;
  return OkStatus();
}

Result<ImageReceiptMessage> Wire<ImageReceiptMessage>::FromWire(const Sample& sample) {
  ImageReceiptMessage message;
  message.image_time = SiteTime(Duration(sample.image_time_ns));
  message.received_time = SiteTime(Duration(sample.received_time_ns));
  message.bytes = sample.bytes;
  return message;
}

// presight_msgs/SiteStatus

Status Wire<SiteStatusMessage>::ToWire(const SiteStatusMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.site_time_ns = message.site_time.time_since_epoch().count();
  sample.mode = ViewString(message.mode);
  sample.armed = message.armed;
  sample.last_setpoint = message.last_setpoint;
  sample.setpoints_refused = message.setpoints_refused;
  sample.deadman_stops = message.deadman_stops;
  sample.message = ViewString(message.message);
  return OkStatus();
}

Result<SiteStatusMessage> Wire<SiteStatusMessage>::FromWire(const Sample& sample) {
  SiteStatusMessage message;
  message.site_time = SiteTime(Duration(sample.site_time_ns));
  message.mode = CopyString(sample.mode);
  message.armed = sample.armed;
  message.last_setpoint = sample.last_setpoint;
  message.setpoints_refused = sample.setpoints_refused;
  message.deadman_stops = sample.deadman_stops;
  message.message = CopyString(sample.message);
  return message;
}

// presight_msgs/ModelUpdate

Status Wire<ModelUpdateMessage>::ToWire(const ModelUpdateMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.site_time_ns = message.site_time.time_since_epoch().count();
  sample.object = ViewString(message.object);
  sample.parent = ViewString(message.parent);
  sample.px = message.position[0];
  sample.py = message.position[1];
  sample.pz = message.position[2];
  sample.qx = message.orientation_xyzw[0];
  sample.qy = message.orientation_xyzw[1];
  sample.qz = message.orientation_xyzw[2];
  sample.qw = message.orientation_xyzw[3];
  sample.position_sigma = message.position_sigma;
  sample.angle_sigma = message.angle_sigma;
  sample.source = ViewString(message.source);
  return OkStatus();
}

Result<ModelUpdateMessage> Wire<ModelUpdateMessage>::FromWire(const Sample& sample) {
  ModelUpdateMessage message;
  message.site_time = SiteTime(Duration(sample.site_time_ns));
  message.object = CopyString(sample.object);
  message.parent = CopyString(sample.parent);
  message.position = {sample.px, sample.py, sample.pz};
  message.orientation_xyzw = {sample.qx, sample.qy, sample.qz, sample.qw};
  message.position_sigma = sample.position_sigma;
  message.angle_sigma = sample.angle_sigma;
  message.source = CopyString(sample.source);
  return message;
}

// presight_msgs/TexturePatch

Status Wire<TexturePatchMessage>::ToWire(const TexturePatchMessage& message, Sample& sample, Scratch& /*scratch*/) {
  sample.site_time_ns = message.site_time.time_since_epoch().count();
  sample.part_id = message.part_id;
  sample.x = message.x;
  sample.y = message.y;
  sample.width = message.width;
  sample.height = message.height;
  sample.format = ViewString(message.format);
  sample.data = View<dds_sequence_uint8>(message.data);
  return OkStatus();
}

Result<TexturePatchMessage> Wire<TexturePatchMessage>::FromWire(const Sample& sample) {
  TexturePatchMessage message;
  message.site_time = SiteTime(Duration(sample.site_time_ns));
  message.part_id = sample.part_id;
  message.x = sample.x;
  message.y = sample.y;
  message.width = sample.width;
  message.height = sample.height;
  message.format = CopyString(sample.format);
  PRESIGHT_ASSIGN_OR_RETURN(message.data, Copy<uint8_t>(sample.data, "data"));
  return message;
}

}  // namespace presight::transport::internal
