// The site node (`presight site`): the robot's controller and the sensor head, here on the simulated
// work cell (the Embree renderer and the PUMA's control stack). The commands go to a
// robot::JointController, the same one robot/control_loop.h runs against a real arm's hardware
// interface; this node steps it with the simulated plant in site time. Hardware drivers (that control
// loop on the arm's interface, a camera driver in place of the renderer) are not wired in yet.
//
// On its DDS domain it
//   takes   setpoints (rt/presight/setpoints) and gives each to the joint controller, which applies it
//           at its site time, refuses stale and unsafe ones, and stops the arm when the stream stops
//           (its watchdog; the deadman): 20 ms after the last setpoint the reference decelerates, after
//           100 ms the controller holds and refuses setpoints until the operator asks to "arm" again;
//           the setpoint writer's liveliness lost stops the arm at once;
//           task requests (rt/presight/task_request): "arm", "stop", "event" (node_messages.h), each
//           run exactly once (by sequence number) and answered with a task status;
//           image receipts (rt/presight/image_receipts) that drive the adaptive image coding;
//           clock-sync pings (answered on the session clock);
//   sends   joint states at `joint_state_rate`, the left camera's images (JPEG) with the camera's pose
//           at `image_rate`, and its site status at 10 Hz.
// The sensor head's pan follows the session's scripted sweep (eval/session_script.h).
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "presight/node/session_clock.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/util/status.h"

namespace presight::node {

struct SiteOptions {
  std::string scene = "workcell";  // built-in name or YAML path
  uint32_t domain = 0;
  std::string dds_config;  // Cyclone XML (transport::LoopbackConfiguration() or a secure one)
  SessionClock clock;
  double duration = 30.0;           // [s] site time to run, from site time 0
  double image_rate = 10.0;         // [Hz]
  double joint_state_rate = 100.0;  // [Hz]
  int jpeg_quality = 85;            // the starting quality (adaptive coding changes it)
  bool adaptive_coding = true;
  // The images' colour at full resolution (JPEG 4:4:4) rather than half (4:2:0), as the in-process
  // session sends them (eval::SessionConfig::jpeg_full_chroma).
  bool jpeg_full_chroma = true;
  int image_width = 0;  // 0: the camera's own size
  uint64_t seed = 1;
  double survey = 0.0;        // [s] the sensor head's survey sweep at the start (eval::HeadPan)
  int samples_per_pixel = 1;  // of the camera images (sim::RenderOptions)

  Status Validate() const;
};

// A deadman stop: the command stream was lost while the arm was tracking.
struct DeadmanStop {
  double last_setpoint_time = 0.0;  // [s] site time of the last setpoint applied
  // [s] site time from which the arm was at rest (all measured and reference |qd| < 0.01 rad/s) and
  // stayed so until the controller held (the watchdog trips 100 ms after the last setpoint; the
  // reference decelerates from 20 ms on)
  double stopped_time = 0.0;
  double wall_seconds = 0.0;  // wall time from the last setpoint's arrival to rest
  robot::JointVector q_at_rest = robot::JointVector::Zero();
  // [s] the stamp of the first setpoint applied after the stop (NaN: none), always after the operator
  // armed again: commands of the lost stream are never replayed.
  double first_setpoint_after = std::nan("");
};

struct SiteReport {
  double site_seconds = 0.0;  // site time run
  int64_t setpoints_received = 0;
  int64_t setpoints_applied = 0;
  int64_t setpoints_refused = 0;
  int64_t setpoints_rejected = 0;  // malformed samples
  // Setpoints received after a deadman stop, stamped before it: the outage's stale commands. None of
  // them is ever applied.
  int64_t stale_after_outage = 0;
  int64_t task_requests = 0;
  int64_t duplicate_requests = 0;
  int images_sent = 0;
  int images_skipped = 0;  // image times passed while the site was busy
  std::vector<DeadmanStop> deadman_stops;
  std::vector<std::string> events;  // task events applied, described
  std::vector<int> jpeg_qualities;  // per image sent
  std::vector<double> image_scales;
  std::string final_mode;
  robot::JointVector final_q = robot::JointVector::Zero();
};

// Runs the site until `duration` of site time has passed or `stop` becomes true. Errors: a bad
// configuration, an unknown scene, DDS failures at start.
Result<SiteReport> RunSite(const SiteOptions& options, const std::atomic<bool>& stop);

// The report as JSON text.
std::string SiteReportJson(const SiteReport& report);

}  // namespace presight::node
