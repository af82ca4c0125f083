#include "presight/model/world_timeline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "presight/util/clock.h"
#include "presight/util/text.h"

namespace presight::model {
namespace {

using robot::TaskEventType;

constexpr double kMarkReach = 0.5;  // [m] how far along the beam a mark point may move onto the surface

struct RayHit {
  double t = 0.0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // facing the ray's origin
};

// The nearest hit with 0 <= t <= max_t of the ray origin + t direction (world) with the object's parts.
std::optional<RayHit> CastOnObject(const SceneSnapshot& snapshot, int object_index, const Eigen::Vector3d& origin,
                                   const Eigen::Vector3d& direction, double max_t) {
  std::optional<RayHit> best;
  for (const PosedPart& part : snapshot.parts) {
    if (part.object_index != object_index) continue;
    const Rigid3 part_from_world = part.world_from_part.Inverse();
    const Eigen::Vector3d o = part_from_world * origin;
    const Eigen::Vector3d d = part_from_world.RotateVector(direction);
    const TriangleMesh& mesh = *part.mesh;
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      const Eigen::Vector3d a = mesh.positions[tri[0]].cast<double>();
      const Eigen::Vector3d e1 = mesh.positions[tri[1]].cast<double>() - a;
      const Eigen::Vector3d e2 = mesh.positions[tri[2]].cast<double>() - a;
      const Eigen::Vector3d p = d.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-15) continue;
      const Eigen::Vector3d s = o - a;
      const double u = s.dot(p) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = d.dot(q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double t = e2.dot(q) / det;
      if (t < 0.0 || t > max_t || (best && t >= best->t)) continue;
      Eigen::Vector3d normal = part.world_from_part.RotateVector(e1.cross(e2).normalized());
      if (normal.dot(direction) > 0.0) normal = -normal;
      best = RayHit{t, origin + t * direction, normal};
    }
  }
  return best;
}

}  // namespace

WorldTimeline::WorldTimeline(const Scene& scene) : scene_(&scene) {}

Status WorldTimeline::AddRobotState(double time, const robot::JointVector& q) {
  if (!std::isfinite(time) || !q.allFinite()) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("robot state at %g s is not finite", time));
  }
  std::lock_guard lock(*mutex_);
  if (!robot_states_.empty() && time < robot_states_.back().first) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("robot state at %.6f s is older than the last one at %.6f s",
                                                           time, robot_states_.back().first));
  }
  // Events after the previous last sample were placed with the held last sample: recompute them.
  const double held_from =
      robot_states_.empty() ? -std::numeric_limits<double>::infinity() : robot_states_.back().first;
  std::size_t keep = 0;
  while (keep < after_event_.size() && Seconds(events_[keep].time) <= held_from) ++keep;
  after_event_.resize(keep);
  robot_states_.emplace_back(time, q);
  return OkStatus();
}

Status WorldTimeline::AddTaskEvent(const robot::TaskEvent& event) {
  if (scene_->FindObject(event.object) < 0) {
    return Error(ErrorCode::kInvalidArgument, "task event " + std::string(robot::TaskEventTypeName(event.type)) +
                                                  " names unknown object '" + event.object + "'");
  }
  if (event.type == TaskEventType::kTorchMark && event.points_in_world.size() < 2) {
    return Error(ErrorCode::kInvalidArgument, "torch_mark event on '" + event.object + "' needs two points");
  }
  for (const Eigen::Vector3d& p : event.points_in_world) {
    if (!p.allFinite()) return Error(ErrorCode::kInvalidArgument, "task event with a point that is not finite");
  }
  std::lock_guard lock(*mutex_);
  const auto at =
      std::upper_bound(events_.begin(), events_.end(), event,
                       [](const robot::TaskEvent& a, const robot::TaskEvent& b) { return a.time < b.time; });
  const std::size_t index = static_cast<std::size_t>(at - events_.begin());
  events_.insert(at, event);
  if (after_event_.size() > index) after_event_.resize(index);
  return OkStatus();
}

robot::JointVector WorldTimeline::RobotStateAt(double time) const {
  if (robot_states_.empty()) return scene_->robot.initial_q;
  if (time <= robot_states_.front().first) return robot_states_.front().second;
  if (time >= robot_states_.back().first) return robot_states_.back().second;
  const auto after = std::upper_bound(robot_states_.begin(), robot_states_.end(), time,
                                      [](double t, const auto& sample) { return t < sample.first; });
  const auto before = after - 1;
  const double span = after->first - before->first;
  const double s = span > 0.0 ? (time - before->first) / span : 1.0;
  return before->second + s * (after->second - before->second);
}

Status WorldTimeline::Apply(const robot::TaskEvent& event, SceneState& state) const {
  const std::string& name = event.object;
  const int index = scene_->FindObject(name);
  const auto parent_now = [&]() -> std::string {
    const auto it = state.attachments.find(name);
    return it != state.attachments.end() ? it->second.parent : scene_->objects[index].parent;
  };
  const auto hang_from = [&](const std::string& parent) -> Status {
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_object, scene_->WorldFrom(name, state));
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_parent, scene_->WorldFrom(parent, state));
    state.attachments[name] = Attachment{parent, world_from_parent.Inverse() * world_from_object};
    return OkStatus();
  };
  switch (event.type) {
    case TaskEventType::kToolPicked:
    case TaskEventType::kToolLocked:
      if (parent_now() != "robot.flange") PRESIGHT_TRY(hang_from("robot.flange"));
      break;
    case TaskEventType::kToolReleased:
    case TaskEventType::kToolReturned:
      if (parent_now() == "robot.flange") PRESIGHT_TRY(hang_from(""));
      break;
    case TaskEventType::kObjectGrasped:
      if (parent_now() != "robot.tool") PRESIGHT_TRY(hang_from("robot.tool"));
      break;
    case TaskEventType::kObjectReleased:
    case TaskEventType::kCapOnTable:
    case TaskEventType::kBoltDropped:
      if (parent_now() != "") PRESIGHT_TRY(hang_from(""));
      break;
    case TaskEventType::kTorchMark: {
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_object, scene_->WorldFrom(name, state));
      // The beam: the tool's +z when the torch is on the flange, else straight down.
      Eigen::Vector3d beam = -Eigen::Vector3d::UnitZ();
      const int torch = scene_->FindObject("torch");
      const auto torch_attachment = state.attachments.find("torch");
      if (torch >= 0 && torch_attachment != state.attachments.end() &&
          torch_attachment->second.parent == "robot.flange") {
        PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_tool, scene_->WorldFrom("robot.tool", state));
        beam = world_from_tool.RotateVector(Eigen::Vector3d::UnitZ());
      }
      PRESIGHT_ASSIGN_OR_RETURN(const SceneSnapshot snapshot, scene_->Snapshot(state));
      const std::optional<RayHit> start = CastOnObject(snapshot, index, event.points_in_world[0], beam, kMarkReach);
      const std::optional<RayHit> end = CastOnObject(snapshot, index, event.points_in_world[1], beam, kMarkReach);
      TorchMark mark;
      mark.object = name;
      const Rigid3 object_from_world = world_from_object.Inverse();
      if (start && end) {
        mark.start_in_object = object_from_world * start->point;
        mark.end_in_object = object_from_world * end->point;
        mark.normal_in_object = object_from_world.RotateVector((start->normal + end->normal).normalized());
      } else {
        mark.start_in_object = object_from_world * event.points_in_world[0];
        mark.end_in_object = object_from_world * event.points_in_world[1];
        mark.normal_in_object = object_from_world.RotateVector(-beam);
      }
      state.marks.push_back(std::move(mark));
      break;
    }
    case TaskEventType::kBoltOut:
    case TaskEventType::kCapLifted:
    case TaskEventType::kTorchOn:
    case TaskEventType::kTorchOff: break;
  }
  return OkStatus();
}

Result<SceneState> WorldTimeline::StateAt(double time) const {
  if (!std::isfinite(time)) return Error(ErrorCode::kInvalidArgument, "time is not finite");
  std::lock_guard lock(*mutex_);
  double applied_to = -std::numeric_limits<double>::infinity();
  SceneState state;
  std::size_t next = 0;
  // Start from the last cached state at or before `time`.
  while (next < after_event_.size() && Seconds(events_[next].time) <= time) ++next;
  if (next > 0) {
    state = after_event_[next - 1];
    applied_to = Seconds(events_[next - 1].time);
  } else {
    state = scene_->InitialState();
  }
  for (; next < events_.size() && Seconds(events_[next].time) <= time; ++next) {
    const double event_time = Seconds(events_[next].time);
    scene_->ApplyScript(applied_to, event_time, state);
    applied_to = event_time;
    state.time = event_time;
    state.robot_q = RobotStateAt(event_time);
    if (const Status applied = Apply(events_[next], state); !applied.ok()) {
      return applied.error().WithContext("applying " + robot::DescribeEvent(events_[next]));
    }
    if (after_event_.size() == next) after_event_.push_back(state);
  }
  scene_->ApplyScript(applied_to, time, state);
  state.time = time;
  state.robot_q = RobotStateAt(time);
  return state;
}

Result<SceneSnapshot> WorldTimeline::SnapshotAt(double time) const {
  PRESIGHT_ASSIGN_OR_RETURN(const SceneState state, StateAt(time));
  return scene_->Snapshot(state);
}

}  // namespace presight::model
