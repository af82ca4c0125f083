// WorldTimeline: the state of a scene at any time, from robot joint states, task events and the script.
//
// The simulated site feeds it the true joint states and the task events of robot/task_event.h; the
// operator's local model feeds it the commanded trajectory. StateAt(t) interpolates the joint angles
// linearly between samples (holding the first before and the last after), applies the scene's script up
// to t and every task event with time <= t:
//   tool_picked / tool_locked   the tool object hangs from "robot.flange" where it was
//   tool_released / tool_returned  the tool goes back to the world at its pose then
//   object_grasped              the object hangs from "robot.tool" where it was
//   object_released, cap_on_table, bolt_dropped  the object stays in the world where it is then
//   torch_mark                  a TorchMark on the object from points_in_world[0] to [1], each point
//                               moved along the torch's beam (the tool's +z) onto the object's surface
//                               when the beam meets it within 0.5 m
//   bolt_out, cap_lifted, torch_on/off  recorded; the geometry follows the attachments
// "Where it was" uses the robot state interpolated at the event's time. Event points are in the scene's
// world frame: the Puma560 of the arm that emits them must have world_from_base set to the scene's robot
// pose (scene.robot.parent_from_base for a robot in the world). Not copyable; StateAt may be called
// from several threads.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "presight/model/scene.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/task_event.h"
#include "presight/util/status.h"

namespace presight::model {

class WorldTimeline {
 public:
  explicit WorldTimeline(const Scene& scene);  // the scene must outlive the timeline

  // Joint states in increasing time [s]; a sample older than the last is refused (kInvalidArgument).
  Status AddRobotState(double time, const robot::JointVector& q);
  // Events in any order; they are applied in time order. An event naming an unknown object is
  // refused (kInvalidArgument) and nothing is stored.
  Status AddTaskEvent(const robot::TaskEvent& event);

  Result<SceneState> StateAt(double time) const;
  Result<SceneSnapshot> SnapshotAt(double time) const;

  // The joint angles at `time` [s]: linear between samples, the first before and the last after; the
  // scene's initial_q when there are no samples.
  robot::JointVector RobotStateAt(double time) const;

  const std::vector<robot::TaskEvent>& events() const { return events_; }

 private:
  Status Apply(const robot::TaskEvent& event, SceneState& state) const;

  const Scene* scene_;
  std::vector<std::pair<double, robot::JointVector>> robot_states_;
  std::vector<robot::TaskEvent> events_;
  // The state just after each of the first events (they do not change until an event is inserted
  // before them or a robot sample is added before their time); guarded by the mutex so that StateAt may
  // be called from several threads.
  mutable std::vector<SceneState> after_event_;
  std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();
};

}  // namespace presight::model
