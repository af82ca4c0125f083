// The per-cycle path of the joint control (sensor read, controller update, torque write, plant
// integration, setpoint submission and safety checks) must not allocate. This test binary replaces the
// global allocation functions with counting ones (testing/allocation_counter.h) and counts what happens
// during many control cycles.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

#include "presight/robot/control_loop.h"
#include "presight/robot/simulation.h"
#include "presight/robot/trajectory.h"
#include "presight/testing/allocation_counter.h"

namespace presight::robot {
namespace {

using testing::AllocationsDuring;

TEST(NoAllocation, CountingWorks) {
  // Guards the test itself: an allocation in the window is seen.
  // The pointer escapes through a volatile, so that the compiler may not elide the new/delete pair.
  static int* volatile escaped = nullptr;
  const int64_t count = AllocationsDuring([] {
    auto p = std::make_unique<int>(3);
    escaped = p.get();
    ::testing::StaticAssertTypeEq<decltype(p), std::unique_ptr<int>>();
  });
  EXPECT_NE(escaped, nullptr);  // the body ran
  escaped = nullptr;
  EXPECT_EQ(count, 1);
}

TEST(NoAllocation, ControlCyclesWithStreamingDoNotAllocate) {
  const Puma560 robot;
  std::unique_ptr<Simulation> sim =
      std::move(Simulation::Create(robot, QNominal(), SimulationOptions::ForRobot(robot))).value();
  JointVector target = QNominal();
  target += (JointVector() << 0.4, -0.2, 0.3, 0.5, -0.3, 0.6).finished();
  const JointVector points[] = {QNominal(), target};
  TrajectorySequence motion;
  ASSERT_TRUE(motion
                  .Add(std::make_shared<BlendedJointPath>(
                           *BlendedJointPath::Plan(points, MotionLimits::ForRobot(robot.parameters()))),
                       "move")
                  .ok());
  sim->Step();
  ASSERT_TRUE(sim->controller().Arm().ok());
  SetpointStreamer streamer(motion, sim->now());
  // Warm up: first calls may set up lazily initialized state in libraries.
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(sim->controller().Submit(streamer.At(sim->now())).ok());
    sim->Step();
  }
  bool all_accepted = true;
  double fastest = 0.0;
  const int64_t allocations = AllocationsDuring([&] {
    for (int k = 0; k < 2000; ++k) {
      all_accepted = sim->controller().Submit(streamer.At(sim->now())).ok() && all_accepted;
      sim->Step();  // read sensors, Update, write torques, integrate 1 ms
      fastest = std::max(fastest, sim->plant().qd().cwiseAbs().maxCoeff());
    }
  });
  EXPECT_TRUE(all_accepted);
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(fastest, 0.3);  // the arm was moving: the tracking path was exercised
}

TEST(NoAllocation, StoppingHoldingZeroGravityAndEmergencyStopDoNotAllocate) {
  const Puma560 robot;
  std::unique_ptr<Simulation> sim =
      std::move(Simulation::Create(robot, QNominal(), SimulationOptions::ForRobot(robot))).value();
  Wrench push = Wrench::Zero();
  push[1] = 60.0;
  sim->Step();
  const int64_t allocations = AllocationsDuring([&] {
    for (int k = 0; k < 200; ++k) sim->Step();  // holding
    (void)sim->controller().SetZeroGravity(true);
    sim->plant().SetExternalWrench(push);
    for (int k = 0; k < 300; ++k) sim->Step();  // zero gravity, pushed
    (void)sim->controller().SetZeroGravity(false);
    (void)sim->controller().Arm();
    for (int k = 0; k < 150; ++k) sim->Step();  // armed, no stream: the watchdog trips and stops it
    sim->controller().EmergencyStop();
    for (int k = 0; k < 100; ++k) sim->Step();
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(sim->controller().control_state().mode, ControlMode::kEmergencyStop);
  EXPECT_EQ(sim->controller().control_state().watchdog_trips, 1);
}

TEST(NoAllocation, TheRealTimeLoopDoesNotAllocateOnceRunning) {
  const Puma560 robot;
  SimulatedPuma560 plant = *SimulatedPuma560::Create(robot, PlantOptions{}, QNominal());
  std::unique_ptr<JointController> controller =
      std::move(*JointController::Create(robot, plant.description(), ControllerOptions::ForRobot(robot)));
  std::unique_ptr<ControlLoop> loop = std::move(*ControlLoop::Create(*controller, plant, ControlLoopOptions{}));
  ASSERT_TRUE(loop->Start().ok());
  // Thread start-up (and a possible warning about real-time priority) happen before counting.
  while (loop->Statistics().cycles < 20) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  int64_t cycles = 0;
  const int64_t allocations = AllocationsDuring([&] {
    const int64_t before = loop->Statistics().cycles;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    cycles = loop->Statistics().cycles - before;
  });
  loop->Stop();
  EXPECT_GT(cycles, 50);
  EXPECT_EQ(allocations, 0);
}

TEST(NoAllocation, LoopStatisticsDoNotAllocate) {
  LatencyHistogram histogram(0.25, 20000);
  const int64_t allocations = AllocationsDuring([&] {
    for (int k = 0; k < 10000; ++k) histogram.Add(0.37 * k);
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(histogram.count(), 10000);
}

}  // namespace
}  // namespace presight::robot
