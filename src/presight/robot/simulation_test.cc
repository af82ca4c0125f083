#include "presight/robot/simulation.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "presight/robot/program.h"
#include "presight/testing/testing.h"

namespace presight::robot {
namespace {

constexpr const char* kProgram = R"(# joint moves with a via point, Cartesian lines, a wait
speed 0.8
move_joints 20 30 -160 10 50 20
via_joints 0 40 -170 0 40 0
move_to nominal
move_line 0.55 -0.10 0.05 0 90 0
move_rel_line tool 0 0 0.05
wait 0.2
move_to nominal
)";

TrajectorySequence PlanDemo(const Puma560& robot) {
  Result<Program> program = Program::Parse(kProgram, "demo.prog");
  EXPECT_TRUE(program.ok()) << program.error().message();
  Result<TrajectorySequence> plan =
      PlanProgram(*program, robot, QNominal(), StandardPositions(), PlanOptions::ForRobot(robot));
  EXPECT_TRUE(plan.ok()) << plan.error().message();
  return std::move(plan).value();
}

TrackingReport RunDemo() {
  const Puma560 robot;
  const TrajectorySequence plan = PlanDemo(robot);
  Result<std::unique_ptr<Simulation>> sim = Simulation::Create(robot, QNominal(), SimulationOptions::ForRobot(robot));
  EXPECT_TRUE(sim.ok());
  Result<TrackingReport> report = (*sim)->Execute(plan);
  EXPECT_TRUE(report.ok()) << report.error().message();
  return std::move(report).value();
}

TEST(Simulation, RunsAProgramAndTracksIt) {
  const TrackingReport report = RunDemo();
  EXPECT_FALSE(report.aborted);
  EXPECT_EQ(report.refusals, 0u);
  EXPECT_EQ(report.watchdog_trips, 0);
  EXPECT_EQ(report.final_mode, ControlMode::kHolding);
  EXPECT_GT(report.duration_s, 5.0);
  // One setpoint per millisecond over the motion and the 0.5 s of settling.
  const double planned = PlanDemo(Puma560()).duration();
  EXPECT_NEAR(static_cast<double>(report.setpoints_sent), std::ceil((planned + 0.5) * 1000.0 - 1e-9) + 1.0, 1.0);
  EXPECT_LT(report.max_error, 3e-3) << report.max_abs_error.transpose();
  EXPECT_LT(report.rms_error.maxCoeff(), 1e-3);
  // The program ends at the nominal pose.
  EXPECT_MATRIX_NEAR(report.q_final, QNominal(), 2e-3);
  const Rigid3 nominal = Puma560().BaseFromTool(QNominal());
  EXPECT_LT(TranslationDistance(report.base_from_tool_final, nominal), 2e-3);
}

TEST(Simulation, IsDeterministic) {
  const TrackingReport a = RunDemo();
  const TrackingReport b = RunDemo();
  EXPECT_EQ(a.cycles, b.cycles);
  EXPECT_MATRIX_NEAR(a.q_final, b.q_final, 0.0);
  EXPECT_MATRIX_NEAR(a.max_abs_error, b.max_abs_error, 0.0);
  EXPECT_MATRIX_NEAR(a.rms_error, b.rms_error, 0.0);
}

TEST(Simulation, ClockFollowsThePlant) {
  const Puma560 robot;
  Result<std::unique_ptr<Simulation>> sim = Simulation::Create(robot, QNominal(), SimulationOptions::ForRobot(robot));
  ASSERT_TRUE(sim.ok());
  (*sim)->Run(std::chrono::milliseconds(250));
  EXPECT_EQ((*sim)->now(), SiteTime{} + std::chrono::milliseconds(250));
  EXPECT_EQ((*sim)->plant().time(), (*sim)->now());
  EXPECT_EQ((*sim)->controller().control_state().cycles, 250);
  EXPECT_EQ((*sim)->controller().control_state().time, SiteTime{} + std::chrono::milliseconds(249));
}

TEST(Simulation, ObserverSeesEveryStepWithReferenceAndTruePositions) {
  const Puma560 robot;
  SimulationOptions options = SimulationOptions::ForRobot(robot);
  int steps = 0;
  SiteTime last{};
  double max_gap = 0.0;
  options.observer = [&](SiteTime time, const JointVector& q_reference, const JointVector& q_true) {
    ++steps;
    last = time;
    max_gap = std::max(max_gap, (q_reference - q_true).cwiseAbs().maxCoeff());
  };
  Result<std::unique_ptr<Simulation>> sim = Simulation::Create(robot, QNominal(), options);
  ASSERT_TRUE(sim.ok());
  Result<TrackingReport> report = (*sim)->Execute(PlanDemo(robot));
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(steps, report->cycles + 1);  // and the one Step before arming a fresh controller
  EXPECT_EQ(last, (*sim)->now());
  EXPECT_GT(max_gap, 0.0);  // the arm lags its reference a little
  EXPECT_LT(max_gap, 3e-3);
}

TEST(Simulation, ReportsRefusedSetpointsAndAborts) {
  // A controller whose workspace excludes part of the planned motion (the plan itself was not checked
  // against it): the first setpoint outside is refused, the controller stops the arm at once, the run
  // is aborted.
  const Puma560 robot;
  SimulationOptions options = SimulationOptions::ForRobot(robot);
  options.controller.safety.workspace = WorkspaceBound::Box(Eigen::Vector3d(-1, -1, -0.5), Eigen::Vector3d(1, 1, 0.2));
  Result<std::unique_ptr<Simulation>> sim = Simulation::Create(robot, QNominal(), options);
  ASSERT_TRUE(sim.ok());
  JointVector up = QNominal();
  up[1] += 0.6;  // lifts the wrist centre to z = 0.29 m
  const JointVector points[] = {QNominal(), up};
  TrajectorySequence motion;
  ASSERT_TRUE(motion
                  .Add(std::make_shared<BlendedJointPath>(
                           *BlendedJointPath::Plan(points, MotionLimits::ForRobot(robot.parameters()))),
                       "lift")
                  .ok());
  Result<TrackingReport> report = (*sim)->Execute(motion);
  ASSERT_TRUE(report.ok());
  EXPECT_TRUE(report->aborted);
  EXPECT_EQ(report->safety_stops, 1);
  EXPECT_EQ(report->watchdog_trips, 0);
  EXPECT_EQ(report->refusals, 1u);
  ASSERT_EQ(report->refusal_messages.size(), 1u);
  EXPECT_NE(report->refusal_messages.front().find("is outside the workspace box"), std::string::npos)
      << report->refusal_messages.front();
  EXPECT_EQ(report->final_mode, ControlMode::kHolding);
  // The arm stopped within a centimetre of the bound and holds still.
  const double z = robot.BaseFromFlange(report->q_final).translation().z();
  EXPECT_LT(z, 0.21);
  EXPECT_GT(z, 0.15);
  EXPECT_LT((*sim)->plant().qd().cwiseAbs().maxCoeff(), 0.01);
}

TEST(SimulationOptions, ValidateReportsTheWrongPart) {
  const Puma560 robot;
  SimulationOptions options = SimulationOptions::ForRobot(robot);
  options.plant.stiction_velocity = 0.0;
  EXPECT_EQ(options.Validate().error().message(),
            "PlantOptions: stiction_velocity [rad/s] is 0; it must be finite and > 0");
  EXPECT_FALSE(Simulation::Create(robot, QNominal(), options).ok());
}

}  // namespace
}  // namespace presight::robot
