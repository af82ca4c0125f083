#include "presight/node/node_messages.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "presight/util/text.h"

namespace presight::node {
namespace {

constexpr robot::TaskEventType kAllEventTypes[] = {
    robot::TaskEventType::kToolLocked,     robot::TaskEventType::kToolPicked,  robot::TaskEventType::kToolReleased,
    robot::TaskEventType::kToolReturned,   robot::TaskEventType::kBoltOut,     robot::TaskEventType::kObjectGrasped,
    robot::TaskEventType::kObjectReleased, robot::TaskEventType::kBoltDropped, robot::TaskEventType::kTorchOn,
    robot::TaskEventType::kTorchOff,       robot::TaskEventType::kTorchMark,   robot::TaskEventType::kCapLifted,
    robot::TaskEventType::kCapOnTable,
};

Error BadEvent(const std::string& what) {
  return Error(ErrorCode::kInvalidArgument, "event request: " + what);
}

Result<double> ParseNumber(const std::string& text, const char* field) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    return BadEvent(StringPrintf("%s '%s' is not a finite number", field, text.c_str()));
  }
  return value;
}

}  // namespace

const std::vector<std::string>& JointNames() {
  static const std::vector<std::string> names = {"joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"};
  return names;
}

std::vector<std::string> EncodeTaskEvent(const robot::TaskEvent& event) {
  std::vector<std::string> args = {std::string(robot::TaskEventTypeName(event.type)), event.object,
                                   std::to_string(event.time.time_since_epoch().count()), event.detail};
  for (const Eigen::Vector3d& p : event.points_in_world) {
    for (int i = 0; i < 3; ++i) args.push_back(FormatShortest(p[i]));
  }
  return args;
}

Result<robot::TaskEvent> DecodeTaskEvent(const std::vector<std::string>& arguments) {
  if (arguments.size() < 4 || (arguments.size() - 4) % 3 != 0) {
    return BadEvent(
        StringPrintf("%zu arguments; expected type, object, time [ns], detail and x y z per point", arguments.size()));
  }
  robot::TaskEvent event;
  bool known = false;
  for (const robot::TaskEventType type : kAllEventTypes) {
    if (robot::TaskEventTypeName(type) == arguments[0]) {
      event.type = type;
      known = true;
    }
  }
  if (!known) return BadEvent("unknown event type '" + arguments[0] + "'");
  event.object = arguments[1];
  int64_t ns = 0;
  const std::string& t = arguments[2];
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), ns);
  if (ec != std::errc() || end != t.data() + t.size()) return BadEvent("time '" + t + "' is not an integer [ns]");
  event.time = SiteTime(Duration(ns));
  event.detail = arguments[3];
  for (std::size_t i = 4; i < arguments.size(); i += 3) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      PRESIGHT_ASSIGN_OR_RETURN(p[k], ParseNumber(arguments[i + k], "point coordinate"));
    }
    event.points_in_world.push_back(p);
  }
  return event;
}

transport::PoseStampedMessage ToPoseMessage(const Rigid3& pose, double time, const std::string& frame_id) {
  transport::PoseStampedMessage message;
  message.header.stamp = SiteTimeFromSeconds(time);
  message.header.frame_id = frame_id;
  for (int i = 0; i < 3; ++i) message.position[i] = pose.translation()[i];
  const Eigen::Quaterniond& q = pose.rotation();
  message.orientation_xyzw = {q.x(), q.y(), q.z(), q.w()};
  return message;
}

Rigid3 FromPoseMessage(const transport::PoseStampedMessage& message) {
  const auto& o = message.orientation_xyzw;
  const Eigen::Quaterniond q(o[3], o[0], o[1], o[2]);
  return Rigid3(q.normalized(), Eigen::Vector3d(message.position[0], message.position[1], message.position[2]));
}

transport::JointStateMessage ToJointState(double time, const robot::JointVector& q, const robot::JointVector& qd) {
  transport::JointStateMessage message;
  message.header.stamp = SiteTimeFromSeconds(time);
  message.header.frame_id = "robot.base";
  message.names = JointNames();
  message.positions.assign(q.data(), q.data() + q.size());
  message.velocities.assign(qd.data(), qd.data() + qd.size());
  return message;
}

Result<robot::JointVector> JointPositions(const transport::JointStateMessage& message) {
  if (message.positions.size() != 6) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("joint state: %zu positions, the PUMA 560 has 6", message.positions.size()));
  }
  robot::JointVector q;
  if (message.names.empty()) {
    for (int i = 0; i < 6; ++i) q[i] = message.positions[i];
    return q;
  }
  const auto& names = JointNames();
  unsigned seen = 0;
  for (std::size_t i = 0; i < message.names.size(); ++i) {
    const auto it = std::find(names.begin(), names.end(), message.names[i]);
    if (it == names.end())
      return Error(ErrorCode::kInvalidArgument, "joint state: unknown joint '" + message.names[i] + "'");
    q[it - names.begin()] = message.positions[i];
    seen |= 1u << (it - names.begin());
  }
  if (seen != 0x3fu) return Error(ErrorCode::kInvalidArgument, "joint state: a joint is named twice");
  return q;
}

}  // namespace presight::node
