#include "presight/model/world_timeline.h"

#include <gtest/gtest.h>

#include <chrono>

#include "presight/model/workcell.h"
#include "presight/robot/disassembly.h"
#include "presight/robot/puma560.h"
#include "presight/robot/robot_arm.h"
#include "presight/robot/taught_positions.h"
#include "presight/robot/tool.h"
#include "presight/testing/testing.h"

namespace presight::model {
namespace {

using robot::TaskEvent;
using robot::TaskEventType;

class WorldTimelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<Scene> loaded = LoadBuiltinScene("workcell");
    ASSERT_TRUE(loaded.ok());
    scene_ = std::move(loaded).value();
    ScriptedChange lamp;
    lamp.time = 5.0;
    lamp.kind = ScriptedChange::Kind::kLight;
    lamp.target = "spot";
    lamp.on = false;
    scene_.script.push_back(lamp);
    ASSERT_TRUE(scene_.Validate().ok());
    puma_ = robot::Puma560(scene_.robot.parameters);
    puma_.set_world_from_base(scene_.robot.parent_from_base);
    const Result<robot::TaughtPositions> vias =
        robot::LoadPositionsFile(std::string(PRESIGHT_SOURCE_DIR) + "/data/robot/disassembly_vias.txt", puma_);
    ASSERT_TRUE(vias.ok()) << vias.error().message();
    vias_ = *vias;
  }

  robot::JointVector Q(const std::string& name) const { return *vias_.Find(name)->q; }

  Rigid3 Tcp(const std::string& name, const robot::Tool& tool) {
    EXPECT_TRUE(puma_.SetTool(tool).ok());
    return puma_.WorldFromTool(Q(name));
  }

  static TaskEvent Event(double time, TaskEventType type, const std::string& object,
                         std::vector<Eigen::Vector3d> points = {}) {
    TaskEvent event;
    event.time = SiteTimeFromSeconds(time);
    event.type = type;
    event.object = object;
    event.points_in_world = std::move(points);
    return event;
  }

  Scene scene_;
  robot::Puma560 puma_;
  robot::TaughtPositions vias_;
};

TEST_F(WorldTimelineTest, InterpolatesTheJointAngles) {
  WorldTimeline timeline(scene_);
  EXPECT_MATRIX_NEAR(timeline.StateAt(3.0)->robot_q, scene_.robot.initial_q, 0.0);
  const robot::JointVector a = Q("home"), b = Q("bolt1");
  ASSERT_TRUE(timeline.AddRobotState(1.0, a).ok());
  ASSERT_TRUE(timeline.AddRobotState(3.0, b).ok());
  EXPECT_MATRIX_NEAR(timeline.StateAt(0.0)->robot_q, a, 1e-12);
  EXPECT_MATRIX_NEAR(timeline.StateAt(2.0)->robot_q, 0.5 * (a + b), 1e-12);
  EXPECT_MATRIX_NEAR(timeline.StateAt(2.5)->robot_q, 0.25 * a + 0.75 * b, 1e-12);
  EXPECT_MATRIX_NEAR(timeline.StateAt(9.0)->robot_q, b, 1e-12);
  EXPECT_DOUBLE_EQ(timeline.StateAt(2.5)->time, 2.5);
  // Older samples are refused; equal times are accepted.
  EXPECT_FALSE(timeline.AddRobotState(2.0, a).ok());
  EXPECT_TRUE(timeline.AddRobotState(3.0, b).ok());
  // The snapshot places the arm where forward kinematics puts it.
  const Result<SceneSnapshot> snapshot = timeline.SnapshotAt(3.0);
  ASSERT_TRUE(snapshot.ok());
  EXPECT_MATRIX_NEAR(scene_.WorldFrom("robot.flange", *timeline.StateAt(3.0))->ToMatrix(),
                     puma_.WorldFromFlange(b).ToMatrix(), 1e-9);
}

TEST_F(WorldTimelineTest, ToolsAndObjectsFollowTheEvents) {
  WorldTimeline timeline(scene_);
  const robot::Tool gator = robot::GatorGripTool(), gripper = robot::GripperTool();
  // Gator grip: docked at its slot, locked, picked; to bolt 1 and back; released and returned.
  ASSERT_TRUE(timeline.AddRobotState(0.0, Q("rack_gator_grip")).ok());
  ASSERT_TRUE(timeline.AddRobotState(2.0, Q("rack_gator_grip")).ok());
  ASSERT_TRUE(timeline.AddRobotState(3.0, Q("bolt1")).ok());
  ASSERT_TRUE(timeline.AddRobotState(4.0, Q("bolt1_above")).ok());
  ASSERT_TRUE(timeline.AddRobotState(6.0, Q("rack_gator_grip")).ok());
  ASSERT_TRUE(timeline.AddRobotState(7.0, Q("home")).ok());
  // Events in any order.
  ASSERT_TRUE(timeline.AddTaskEvent(Event(6.5, TaskEventType::kToolReturned, "gator_grip")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(1.0, TaskEventType::kToolLocked, "gator_grip")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(6.0, TaskEventType::kToolReleased, "gator_grip")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(1.5, TaskEventType::kToolPicked, "gator_grip")).ok());
  ASSERT_EQ(timeline.events().size(), 4u);
  EXPECT_EQ(timeline.events()[0].type, TaskEventType::kToolLocked);

  const Rigid3 in_rack = *scene_.WorldFrom("gator_grip", scene_.InitialState());
  const Result<SceneState> at_bolt = timeline.StateAt(3.0);
  ASSERT_TRUE(at_bolt.ok()) << at_bolt.error().message();
  EXPECT_EQ(at_bolt->attachments.at("gator_grip").parent, "robot.flange");
  // The tool hangs from the flange (where it was when picked: the slot and the taught joint angles agree
  // to a few micrometres) and the tool frame is its TCP.
  EXPECT_LT(TranslationDistance(*scene_.WorldFrom("robot.tool", *at_bolt), Tcp("bolt1", gator)), 2e-5);
  EXPECT_LT(TranslationDistance(*scene_.WorldFrom("gator_grip", *at_bolt), puma_.WorldFromFlange(Q("bolt1"))), 2e-5);
  // After the return it stays in the rack while the arm goes home.
  const Result<SceneState> home = timeline.StateAt(7.0);
  ASSERT_TRUE(home.ok());
  EXPECT_EQ(home->attachments.at("gator_grip").parent, "");
  EXPECT_LT(TranslationDistance(*scene_.WorldFrom("gator_grip", *home), in_rack), 1e-6);
  EXPECT_LT(RotationDistance(*scene_.WorldFrom("gator_grip", *home), in_rack), 1e-6);

  // Gripper: picked at its slot, grasps bolt 1, lifts it, lets it go over the container.
  ASSERT_TRUE(timeline.AddRobotState(8.0, Q("rack_gripper")).ok());
  ASSERT_TRUE(timeline.AddRobotState(9.0, Q("bolt1_grasp")).ok());
  ASSERT_TRUE(timeline.AddRobotState(10.0, Q("bolt1_grasp_above")).ok());
  ASSERT_TRUE(timeline.AddRobotState(11.0, Q("container_above")).ok());
  ASSERT_TRUE(timeline.AddRobotState(12.0, Q("home")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(8.0, TaskEventType::kToolLocked, "gripper")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(9.0, TaskEventType::kObjectGrasped, "bolt_1")).ok());
  ASSERT_TRUE(timeline.AddTaskEvent(Event(11.0, TaskEventType::kObjectReleased, "bolt_1")).ok());
  const Rigid3 bolt_at_start = *scene_.WorldFrom("bolt_1", scene_.InitialState());
  const Result<SceneState> lifted = timeline.StateAt(10.0);
  ASSERT_TRUE(lifted.ok());
  EXPECT_EQ(lifted->attachments.at("bolt_1").parent, "robot.tool");
  // The bolt keeps its place relative to the tool point: it rose with it.
  const Rigid3 tool_from_bolt = Tcp("bolt1_grasp", gripper).Inverse() * bolt_at_start;
  const Rigid3 bolt_lifted = *scene_.WorldFrom("bolt_1", *lifted);
  EXPECT_LT(TranslationDistance(bolt_lifted, Tcp("bolt1_grasp_above", gripper) * tool_from_bolt), 1e-6);
  EXPECT_NEAR(bolt_lifted.translation().z() - bolt_at_start.translation().z(), 0.1, 1e-4);
  // Released over the container: it stays there as the arm leaves.
  const Result<SceneState> dropped = timeline.StateAt(12.0);
  const Rigid3 bolt_dropped = *scene_.WorldFrom("bolt_1", *dropped);
  EXPECT_LT(TranslationDistance(bolt_dropped, Tcp("container_above", gripper) * tool_from_bolt), 1e-6);
  // The other bolt never moved; the snapshot draws bolt 1 where the state puts it.
  EXPECT_LT(
      TranslationDistance(*scene_.WorldFrom("bolt_2", *dropped), *scene_.WorldFrom("bolt_2", scene_.InitialState())),
      1e-12);
  const Result<SceneSnapshot> snapshot = timeline.SnapshotAt(12.0);
  ASSERT_TRUE(snapshot.ok());
  for (const PosedPart& part : snapshot->parts) {
    if (part.name == "bolt_1/head") {
      EXPECT_LT((part.world_from_part.translation() - bolt_dropped * Eigen::Vector3d(0, 0, -0.0025)).norm(), 1e-9);
    }
  }
  // Asking again (from the cached states) gives the same.
  EXPECT_EQ(timeline.SnapshotAt(12.0)->lighting_key, snapshot->lighting_key);
  EXPECT_EQ(timeline.SnapshotAt(10.0)->lighting_key, scene_.Snapshot(*lifted)->lighting_key);
}

TEST_F(WorldTimelineTest, TorchMarkAndScriptedLamp) {
  WorldTimeline timeline(scene_);
  ASSERT_TRUE(timeline.AddRobotState(0.0, Q("home")).ok());
  const Eigen::Vector3d start = Tcp("cut_start", robot::TorchTool()).translation();
  const Eigen::Vector3d end = Tcp("cut_end", robot::TorchTool()).translation();
  ASSERT_TRUE(timeline.AddTaskEvent(Event(2.0, TaskEventType::kTorchMark, "cap", {start, end})).ok());
  EXPECT_TRUE(timeline.StateAt(1.9)->marks.empty());
  const Result<SceneState> marked = timeline.StateAt(2.0);
  ASSERT_TRUE(marked.ok()) << marked.error().message();
  ASSERT_EQ(marked->marks.size(), 1u);
  const TorchMark& mark = marked->marks[0];
  EXPECT_EQ(mark.object, "cap");
  // Moved down the beam onto the cap's top (z = 0 in the cap's frame), facing up.
  EXPECT_NEAR(mark.start_in_object.z(), 0.0, 1e-6);
  EXPECT_NEAR(mark.end_in_object.z(), 0.0, 1e-6);
  EXPECT_NEAR((mark.end_in_object - mark.start_in_object).norm(), (end - start).norm(), 1e-6);
  EXPECT_MATRIX_NEAR(mark.normal_in_object, Eigen::Vector3d::UnitZ(), 1e-6);
  const Result<SceneSnapshot> with_mark = timeline.SnapshotAt(2.0);
  const Result<SceneSnapshot> without = timeline.SnapshotAt(1.9);
  EXPECT_NE(with_mark->lighting_key, without->lighting_key);
  EXPECT_EQ(with_mark->parts.size(), without->parts.size() + 1);
  EXPECT_EQ(with_mark->parts.back().name, "marks/0");
  // The scripted lamp switch at 5 s.
  const Result<SceneState> before = timeline.StateAt(4.9);
  const Result<SceneState> after = timeline.StateAt(5.1);
  EXPECT_TRUE(before->lights_on.at("spot"));
  EXPECT_FALSE(after->lights_on.at("spot"));
  const std::uint64_t key_before = scene_.Snapshot(*before)->lighting_key;
  const std::uint64_t key_after = scene_.Snapshot(*after)->lighting_key;
  EXPECT_NE(key_before, key_after);
  SceneState after_lamp_on = *after;
  after_lamp_on.lights_on["spot"] = true;
  after_lamp_on.time = 4.9;
  EXPECT_EQ(scene_.Snapshot(after_lamp_on)->lighting_key, key_before);  // nothing else changed
  // Events naming unknown objects are refused and not stored.
  EXPECT_FALSE(timeline.AddTaskEvent(Event(3.0, TaskEventType::kObjectGrasped, "bolt_9")).ok());
  EXPECT_FALSE(timeline.AddTaskEvent(Event(3.0, TaskEventType::kTorchMark, "cap", {start})).ok());
  EXPECT_EQ(timeline.events().size(), 1u);
}

// The motor disassembly run by the robot's task program in simulation, its joint states and events fed
// to the timeline: the scene ends with the cap on the table, a torch mark on it, the bolts with the cap
// and every tool back in its slot.
TEST_F(WorldTimelineTest, FollowsTheSimulatedDisassembly) {
  robot::Puma560 robot(scene_.robot.parameters);
  robot.set_world_from_base(scene_.robot.parent_from_base);  // events in the scene's world frame
  robot::SimulatedArmOptions options = robot::SimulatedArmOptions::ForRobot(robot);
  options.simulation.plant.substep = std::chrono::milliseconds(1);
  options.settle = std::chrono::milliseconds(150);
  Result<std::unique_ptr<robot::SimulatedRobotArm>> arm = robot::SimulatedRobotArm::Create(robot, Q("home"), options);
  ASSERT_TRUE(arm.ok()) << arm.error().message();
  WorldTimeline timeline(scene_);
  ASSERT_TRUE(timeline.AddRobotState(Seconds((*arm)->now()), (*arm)->MeasuredPosition()).ok());
  std::vector<std::string> refused;
  auto sink = [&](const TaskEvent& event) {
    // A joint state at every event, so that "where it was" is where the arm really was.
    (void)timeline.AddRobotState(Seconds(event.time), (*arm)->MeasuredPosition());
    if (!timeline.AddTaskEvent(event).ok()) refused.push_back(event.object);
  };
  robot::DisassemblyOptions task_options;
  task_options.moves.joint_speed = 1.0;
  task_options.moves.line_speed = 1.0;
  task_options.moves.acceleration = 1.0;
  Result<std::unique_ptr<robot::DisassemblyTask>> task =
      robot::DisassemblyTask::Create(**arm, vias_, task_options, {sink, {}, {}});
  ASSERT_TRUE(task.ok()) << task.error().message();
  ASSERT_TRUE((*task)->Run().ok());
  ASSERT_TRUE(timeline.AddRobotState(Seconds((*arm)->now()), (*arm)->MeasuredPosition()).ok());
  EXPECT_TRUE(refused.empty());
  EXPECT_EQ(timeline.events().size(), (*task)->events().size());

  const double end = Seconds((*arm)->now());
  const Result<SceneState> final_state = timeline.StateAt(end);
  ASSERT_TRUE(final_state.ok()) << final_state.error().message();
  const SceneState initial = scene_.InitialState();
  // The cap lies on the table where table_place puts the gripper, 20 mm under the TCP; its bolts with it.
  const Rigid3 cap = *scene_.WorldFrom("cap", *final_state);
  const Eigen::Vector3d place = Tcp("table_place", robot::GripperTool()).translation();
  EXPECT_LT(std::hypot(cap.translation().x() - place.x(), cap.translation().y() - place.y()), 0.003);
  const double cap_bottom = cap.translation().z() - 0.03;
  EXPECT_NEAR(cap_bottom, scene_.WorldFrom("cap_place", initial)->translation().z(), 0.003);
  const Rigid3 cap_from_bolt = scene_.WorldFrom("cap", initial)->Inverse() * *scene_.WorldFrom("bolt_1", initial);
  EXPECT_LT(TranslationDistance(*scene_.WorldFrom("bolt_1", *final_state), cap * cap_from_bolt), 1e-9);
  // The torch mark on the cap's top.
  ASSERT_EQ(final_state->marks.size(), 1u);
  EXPECT_EQ(final_state->marks[0].object, "cap");
  EXPECT_NEAR(final_state->marks[0].start_in_object.z(), 0.0, 1e-3);
  EXPECT_NEAR((final_state->marks[0].end_in_object - final_state->marks[0].start_in_object).norm(), 0.1, 0.005);
  // Every tool is back in its slot (within the controller's tracking error).
  for (const robot::Tool& tool : robot::StandardTools()) {
    EXPECT_LT(TranslationDistance(*scene_.WorldFrom(tool.name, *final_state), *scene_.WorldFrom(tool.name, initial)),
              0.003)
        << tool.name;
    EXPECT_EQ(final_state->attachments.at(tool.name).parent, "") << tool.name;
  }
  // Half-way through the torch cut the torch hangs from the flange.
  const robot::TaskEvent* mark = nullptr;
  for (const robot::TaskEvent& e : timeline.events()) {
    if (e.type == TaskEventType::kTorchMark) mark = &e;
  }
  ASSERT_NE(mark, nullptr);
  const Result<SceneState> cutting = timeline.StateAt(Seconds(mark->time) - 0.01);
  EXPECT_EQ(cutting->attachments.at("torch").parent, "robot.flange");
  ASSERT_TRUE(timeline.SnapshotAt(end).ok());
}

}  // namespace
}  // namespace presight::model
