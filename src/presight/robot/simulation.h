// Simulation: the joint controller and the simulated PUMA 560 stepped together in simulated time.
//
// ControlLoop (control_loop.h) runs the controller in real time; Simulation runs the very same
// controller and plant synchronously, one control period per Step, on a ManualSiteClock that follows
// the plant's time. Nothing in it depends on the wall clock or on thread scheduling, so a run is
// reproducible bit for bit (the plant's noise is seeded): tests and `presight robot simulate` use it.
//
// One Step at site time t_k: the plant's sensors are read (stamped t_k), the controller computes the
// torques, the plant takes them and integrates to t_{k+1} = t_k + period, and the clock moves to t_{k+1}.
// Execute streams a planned motion the way the trajectory generator does: before each Step it submits
// the setpoint for t_k (numbered on from the previous Execute), so the controller applies it at once.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/robot/joint_controller.h"
#include "presight/robot/plant.h"
#include "presight/robot/trajectory.h"
#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::robot {

struct SimulationOptions {
  PlantOptions plant;
  ControllerOptions controller;  // its period is the simulation's control period
  // Called after every Step with the site time reached, the controller's reference position and the
  // plant's true position [rad], for recording (it must not block). Empty: nothing is called.
  std::function<void(SiteTime time, const JointVector& q_reference, const JointVector& q_true)> observer;

  // The default plant and ControllerOptions::ForRobot(robot).
  static SimulationOptions ForRobot(const Puma560& robot);
  Status Validate() const;
};

// How a motion was followed. Errors are true plant positions against the setpoints, sampled when each
// setpoint is applied (what the arm really did, not what its encoders say).
struct TrackingReport {
  double duration_s = 0.0;  // simulated time of the run, settling included [s]
  int64_t cycles = 0;
  uint64_t setpoints_sent = 0;
  uint64_t refusals = 0;                            // setpoints the controller refused in this run
  std::vector<std::string> refusal_messages;        // the latest ones (at most 16)
  bool aborted = false;                             // the controller stopped accepting setpoints mid-run
  JointVector max_abs_error = JointVector::Zero();  // per joint [rad]
  JointVector rms_error = JointVector::Zero();      // per joint [rad]
  double max_error = 0.0;                           // over all joints [rad]
  int64_t watchdog_trips = 0;
  int64_t safety_stops = 0;  // stops after an unsafe setpoint
  int64_t saturated_cycles = 0;
  ControlMode final_mode = ControlMode::kHolding;
  JointVector q_final = JointVector::Zero();  // true plant position at the end [rad]
  Rigid3 base_from_tool_final;                // the tool pose it gives, frame 0
};

class Simulation {
 public:
  // A plant at rest at q_start [rad] and a controller holding it there (after the first Step).
  static Result<std::unique_ptr<Simulation>> Create(const Puma560& robot, const JointVector& q_start,
                                                    const SimulationOptions& options);
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  SiteTime now() const { return clock_.Now(); }
  const SiteClockSource& clock() const { return clock_; }
  Duration period() const { return options_.controller.period; }
  SimulatedPuma560& plant() { return plant_; }
  const SimulatedPuma560& plant() const { return plant_; }
  JointController& controller() { return *controller_; }
  const JointController& controller() const { return *controller_; }

  // One control period.
  void Step();
  // Steps until at least `duration` of simulated time has passed.
  void Run(Duration duration);

  // Arms the controller, streams `motion` from now on, then streams its end point for `settle`, then
  // disarms and lets the controller come to hold. Stops streaming early (aborted) when the controller
  // stops accepting setpoints. Errors: the controller refused to arm; the motion is empty.
  Result<TrackingReport> Execute(const TrajectorySequence& motion, Duration settle = std::chrono::milliseconds(500));

  // The next sequence number Execute will use.
  uint64_t next_sequence() const { return next_sequence_; }

 private:
  Simulation(SimulatedPuma560 plant, std::unique_ptr<JointController> controller, const SimulationOptions& options);

  SimulatedPuma560 plant_;
  std::unique_ptr<JointController> controller_;
  SimulationOptions options_;
  ManualSiteClock clock_;
  SensorReading reading_;
  uint64_t next_sequence_ = 1;
};

}  // namespace presight::robot
