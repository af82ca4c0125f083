// Conversions between presight's own types and the DDS messages the nodes exchange.
//
// Task requests the site understands (TaskRequestMessage.name, arguments):
//   "arm"    start accepting setpoints (the first must be near the held position); needed at the start
//            and again after every stop (deadman, refusal, "stop").
//   "stop"   decelerate and hold; setpoints are refused until the next "arm".
//   "event"  a task event of the operator's program at its site time (EncodeTaskEvent): the site's
//            world changes as the event says (a tool picked, a bolt out, ...).
#pragma once

#include <string>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/task_event.h"
#include "presight/transport/messages.h"
#include "presight/util/status.h"

namespace presight::node {

inline constexpr const char* kArmRequest = "arm";
inline constexpr const char* kStopRequest = "stop";
inline constexpr const char* kEventRequest = "event";

// The PUMA's joint names on the wire ("joint_1" .. "joint_6", as its URDF names them).
const std::vector<std::string>& JointNames();

// A task event as the arguments of an "event" request: type name, object, time [ns], detail, then
// x y z of each point (shortest round-trip decimal text).
std::vector<std::string> EncodeTaskEvent(const robot::TaskEvent& event);
// The inverse; errors name the argument that is wrong.
Result<robot::TaskEvent> DecodeTaskEvent(const std::vector<std::string>& arguments);

transport::PoseStampedMessage ToPoseMessage(const Rigid3& pose, double time, const std::string& frame_id);
Rigid3 FromPoseMessage(const transport::PoseStampedMessage& message);

transport::JointStateMessage ToJointState(double time, const robot::JointVector& q, const robot::JointVector& qd);
// The six positions of a joint state (in JointNames() order when named). Error kInvalidArgument when
// there are not six positions or a name is unknown.
Result<robot::JointVector> JointPositions(const transport::JointStateMessage& message);

}  // namespace presight::node
