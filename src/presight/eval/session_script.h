// The scripted teleoperation session shared by the in-process harness (session.h) and the distributed
// nodes (node/): the operator's program, the sensor head's sweep, the operator's head motion, the
// display camera and the simulator's lighting refresh. Both run the same script, so their reports
// compare.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/model/scene.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/task_event.h"
#include "presight/sim/lighting_cache.h"
#include "presight/util/status.h"

namespace presight::eval {

// Joint samples of the program every kProgramSamplePeriod seconds [s].
inline constexpr double kProgramSamplePeriod = 0.01;

// The operator's program on a simulated arm: still for `preroll` seconds, then the first disassembly
// step ("remove bolt 1": the gator grip from the rack, to the bolt, unscrew, lift off, back), then
// still until `until`. `reference` is what the program commanded (the operator's commanded
// trajectory), `truth` what that simulated arm did, `events` the task events it caused.
struct ProgramRun {
  std::vector<std::pair<double, robot::JointVector>> reference;
  std::vector<std::pair<double, robot::JointVector>> truth;
  std::vector<robot::TaskEvent> events;
};
Result<ProgramRun> RunDisassemblyProgram(const model::Scene& scene, double preroll, double until);

// The still time before the program moves: the survey sweep, then enough for the survey's last images
// (and the first after it) to have come back.
double SessionPreroll(double max_round_trip, double image_rate, double survey);

// The sensor head's scripted pan [rad] around its initial value `initial` at site time t [s]: for the
// first `survey` seconds (0: none) one survey sweep of +-kSurveyPan, which shows the station the work
// area the operator will look at before the task starts (the texture memory keeps it), then a slow
// sweep of +-4 deg (period 12 s) during the task.
inline constexpr double kSurveyPanDegrees = 10.0;
double HeadPan(double initial, double t, double survey);

// The operator's head around the sensor head's left camera at session time t [s] (camera frame: x
// right, y down, z forward): +-5 cm sideways, +-2.5 cm up and down, 4-9 cm forward, +-2.5 deg of yaw and
// +-1.5 deg of pitch; `scale` 0 keeps it still.
Rigid3 HeadOffset(double t, double scale);

// The display camera: the source camera's view at the display's size (same field of view across,
// centred crop or extension vertically), pinhole.
CameraModel DisplayCamera(const CameraModel& camera, int width, int height);

// The sensor head of a session's scene: its left camera (the one named "left", else the first) and
// the initial pan of its pan-tilt unit (scene variable "head.pan"), if it has one. `scene` must outlive
// it. Error kInvalidArgument (prefixed with `who`) for a scene without a camera.
struct SensorHead {
  const model::CameraSpec* left = nullptr;
  bool has_pan = false;
  double pan0 = 0.0;    // [rad]
  double survey = 0.0;  // [s] the survey sweep at the start (HeadPan)
  // The scene state at t with the head's pan on its scripted sweep.
  void Apply(double t, model::SceneState& state) const;
};
Result<SensorHead> FindSensorHead(const model::Scene& scene, const char* who);

// The p-quantile (0..1) of `values`, linear between order statistics; 0 for none.
double Percentile(std::vector<double> values, double p);

// The simulator's lighting for sessions, and its key at scene time t: the view-independent lighting
// costs seconds to rebuild, so while things move it is refreshed every second of scene time (and at
// every task event and lamp change).
sim::LightingOptions SessionLighting();
uint64_t SessionLightingKey(double t, const model::SceneState& state, std::size_t events_so_far);

}  // namespace presight::eval
