#include "presight/eval/session_script.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "presight/geometry/rotation.h"
#include "presight/robot/disassembly.h"
#include "presight/robot/robot_arm.h"

namespace presight::eval {
namespace {

constexpr double kPi = std::numbers::pi;
// The simulator's view-independent lighting (sim/lighting_cache.h) costs seconds to rebuild, and every
// move of the arm changes it. While things move, the session refreshes it every kLightingRefresh
// seconds of scene time (and at every task event and lamp change): the arm's own shading is always
// current, only the soft shadows and interreflections it causes lag by at most this much. The real
// images and the truth come from the same renderer, so they agree with each other.
constexpr double kLightingRefresh = 1.0;

}  // namespace

sim::LightingOptions SessionLighting() {
  sim::LightingOptions lighting;
  lighting.texel_size = 0.08;
  lighting.direct_samples = 4;
  lighting.indirect_samples = 6;
  return lighting;
}

uint64_t SessionLightingKey(double t, const model::SceneState& state, std::size_t events_so_far) {
  uint64_t key = 1469598103934665603ull;
  auto mix = [&key](uint64_t v) { key = (key ^ v) * 1099511628211ull; };
  mix(static_cast<uint64_t>(std::floor(t / kLightingRefresh)));
  mix(events_so_far);
  mix(state.marks.size());
  for (const auto& [name, on] : state.lights_on) {
    mix(std::hash<std::string>{}(name));
    mix(on ? 1 : 2);
  }
  return key;
}

Result<ProgramRun> RunDisassemblyProgram(const model::Scene& scene, double preroll, double until) {
  const model::SceneState initial = scene.InitialState();
  PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_base, scene.WorldFrom("robot.base", initial));
  robot::Puma560 puma(scene.robot.parameters);
  puma.set_world_from_base(world_from_base);

  ProgramRun run;
  robot::SimulatedArmOptions options = robot::SimulatedArmOptions::ForRobot(puma);
  double next_sample = 0.0;
  options.simulation.observer = [&](SiteTime time, const robot::JointVector& reference,
                                    const robot::JointVector& truth) {
    const double t = Seconds(time);
    if (t + 1e-9 < next_sample) return;
    run.reference.emplace_back(t, reference);
    run.truth.emplace_back(t, truth);
    next_sample = t + kProgramSamplePeriod;
  };
  PRESIGHT_ASSIGN_OR_RETURN(auto arm, robot::SimulatedRobotArm::Create(puma, scene.robot.initial_q, options));
  arm->Wait(FromSeconds(preroll));

  PRESIGHT_ASSIGN_OR_RETURN(const robot::TaughtPositions vias, robot::DefaultDisassemblyVias(puma));
  robot::DisassemblyOptions task_options;
  task_options.moves.joint_speed = 0.9;
  task_options.moves.line_speed = 0.6;
  task_options.moves.acceleration = 0.9;
  robot::DisassemblyTask::Callbacks callbacks;
  callbacks.events = [&](const robot::TaskEvent& event) { run.events.push_back(event); };
  PRESIGHT_ASSIGN_OR_RETURN(auto task, robot::DisassemblyTask::Create(*arm, vias, task_options, callbacks));
  PRESIGHT_TRY(task->RunStep());
  const double end = Seconds(arm->now());
  if (end < until) arm->Wait(FromSeconds(until - end));
  return run;
}

double HeadPan(double initial, double t, double survey) {
  if (t < survey) return initial + DegToRad(kSurveyPanDegrees) * std::sin(2.0 * kPi * t / survey);
  return initial + DegToRad(4.0) * std::sin(2.0 * kPi * (t - survey) / 12.0);
}

Rigid3 HeadOffset(double t, double scale) {
  // Forward and back between 4 and 9 cm in front of the optical centre, never behind it or beside
  // it: the camera's body and lens, the pan-tilt unit's arms and its plate are there (the plate and
  // the arms reach 2 cm in front of it), and an eye inside a solid sees nothing.
  const Eigen::Vector3d shift(0.05 * std::sin(2.0 * kPi * t / 6.0), 0.025 * std::sin(2.0 * kPi * t / 4.3),
                              0.04 + 0.025 * (1.0 - std::cos(2.0 * kPi * t / 7.0)));
  const double yaw = DegToRad(2.5) * std::sin(2.0 * kPi * t / 5.0);
  const double pitch = DegToRad(1.5) * std::sin(2.0 * kPi * t / 6.5);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()));
  return Rigid3(Eigen::Quaterniond::Identity().slerp(std::min(scale, 1.0), turn), scale * shift);
}

CameraModel DisplayCamera(const CameraModel& camera, int width, int height) {
  const double s = static_cast<double>(width) / camera.width;
  CameraModel display;
  display.width = width;
  display.height = height;
  display.fx = camera.fx * s;
  display.fy = camera.fy * s;
  display.cx = (camera.cx + 0.5) * s - 0.5;
  display.cy = (camera.cy + 0.5) * s - 0.5 - (camera.height * s - height) / 2.0;
  return display;
}

Result<SensorHead> FindSensorHead(const model::Scene& scene, const char* who) {
  SensorHead head;
  const model::SceneState initial = scene.InitialState();
  const auto pan = initial.variables.find("head.pan");
  head.has_pan = pan != initial.variables.end();
  head.pan0 = head.has_pan ? pan->second : 0.0;
  for (const model::CameraSpec& c : scene.cameras) {
    if (c.name == "left") head.left = &c;
  }
  if (head.left == nullptr && !scene.cameras.empty()) head.left = &scene.cameras.front();
  if (head.left == nullptr) return Error(ErrorCode::kInvalidArgument, std::string(who) + ": the scene has no camera");
  return head;
}

void SensorHead::Apply(double t, model::SceneState& state) const {
  if (has_pan) state.variables["head.pan"] = HeadPan(pan0, t, survey);
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double at = p * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (at - lo) * (values[hi] - values[lo]);
}

double SessionPreroll(double max_round_trip, double image_rate, double survey) {
  return survey + max_round_trip + 2.0 / image_rate + 0.3;
}

}  // namespace presight::eval
