#include "presight/robot/simulation.h"

#include <cmath>

namespace presight::robot {

SimulationOptions SimulationOptions::ForRobot(const Puma560& robot) {
  SimulationOptions options;
  options.controller = ControllerOptions::ForRobot(robot);
  return options;
}

Status SimulationOptions::Validate() const {
  PRESIGHT_TRY(plant.Validate());
  PRESIGHT_TRY(controller.Validate());
  return OkStatus();
}

Result<std::unique_ptr<Simulation>> Simulation::Create(const Puma560& robot, const JointVector& q_start,
                                                       const SimulationOptions& options) {
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(SimulatedPuma560 plant, SimulatedPuma560::Create(robot, options.plant, q_start));
  PRESIGHT_ASSIGN_OR_RETURN(std::unique_ptr<JointController> controller,
                            JointController::Create(robot, plant.description(), options.controller));
  return std::unique_ptr<Simulation>(new Simulation(std::move(plant), std::move(controller), options));
}

Simulation::Simulation(SimulatedPuma560 plant, std::unique_ptr<JointController> controller,
                       const SimulationOptions& options)
    : plant_(std::move(plant)), controller_(std::move(controller)), options_(options), clock_(plant_.time()) {}

void Simulation::Step() {
  // The simulated plant's sensors cannot fail.
  (void)plant_.ReadSensors(reading_);
  const JointVector& tau = controller_->Update(reading_);
  (void)plant_.WriteTorques(tau);
  plant_.Advance(options_.controller.period);
  clock_.Set(plant_.time());
  if (options_.observer) options_.observer(now(), controller_->control_state().q_reference, plant_.q());
}

void Simulation::Run(Duration duration) {
  const SiteTime end = now() + duration;
  while (now() < end) Step();
}

Result<TrackingReport> Simulation::Execute(const TrajectorySequence& motion, Duration settle) {
  if (motion.empty()) return Error(ErrorCode::kInvalidArgument, "simulation: the motion is empty");
  if (controller_->control_state().cycles == 0) Step();  // let the controller see the arm once
  PRESIGHT_TRY(controller_->Arm());

  TrackingReport report;
  const uint64_t refusals_before = controller_->refusal_count();
  const ControllerState before = controller_->control_state();
  const SiteTime start = now();
  SetpointStreamer streamer(motion, start, next_sequence_);
  const double total_s = motion.duration() + Seconds(settle);
  const int64_t cycles = static_cast<int64_t>(std::ceil(total_s / Seconds(period()) - 1e-9)) + 1;
  JointVector sum_squares = JointVector::Zero();
  int64_t samples = 0;
  for (int64_t k = 0; k < cycles; ++k) {
    if (!controller_->accepting()) {
      report.aborted = true;
      break;
    }
    const JointSetpoint setpoint = streamer.At(now());
    ++report.setpoints_sent;
    if (controller_->Submit(setpoint).ok()) {
      const JointVector error = setpoint.q - plant_.q();
      report.max_abs_error = report.max_abs_error.cwiseMax(error.cwiseAbs());
      sum_squares += error.cwiseAbs2();
      ++samples;
    }
    Step();
  }
  next_sequence_ = streamer.next_sequence();
  controller_->Disarm();
  // Let the stop finish (at most a few seconds of simulated time).
  for (int k = 0; k < 5000 && controller_->control_state().mode == ControlMode::kStopping; ++k) Step();
  Step();

  const ControllerState& after = controller_->control_state();
  report.duration_s = Seconds(now() - start);
  report.cycles = after.cycles - before.cycles;
  report.refusals = controller_->refusal_count() - refusals_before;
  const std::vector<std::string> recent = controller_->RecentRefusals();
  const std::size_t keep = std::min<std::size_t>(recent.size(), report.refusals);
  report.refusal_messages.assign(recent.end() - static_cast<std::ptrdiff_t>(keep), recent.end());
  if (samples > 0) report.rms_error = (sum_squares / static_cast<double>(samples)).cwiseSqrt();
  report.max_error = report.max_abs_error.maxCoeff();
  report.watchdog_trips = after.watchdog_trips - before.watchdog_trips;
  report.safety_stops = after.safety_stops - before.safety_stops;
  report.saturated_cycles = after.saturated_cycles - before.saturated_cycles;
  report.final_mode = after.mode;
  report.q_final = plant_.q();
  report.base_from_tool_final = plant_.robot().BaseFromTool(plant_.q());
  return report;
}

}  // namespace presight::robot
