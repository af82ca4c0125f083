// A closed-loop session of site, link and operator in one process, compared frame by frame with the
// simulator's truth: the harness behind `presight demo` and `presight eval`.
//
// Time is the site's clock [s]. The operator's display predicts the instant t_p at which its current
// commands take effect at the site, so a command needs no correction for the uplink; the images come
// back through an emulated downlink (transport/link_emulator.h: delay = round trip / 2, jitter,
// bandwidth, JPEG-coded frames), and an image taken at t_r is usable for prediction from
// t_p = arrival + round trip / 2. Every image is therefore at least one round trip old when it is used.
//
// The session:
//   site      the simulated work cell (sim::Renderer, Embree) with the robot's control stack
//             (robot::SimulatedRobotArm) running one disassembly step ("remove bolt 1": the gator grip
//             from the rack, to the bolt, unscrew, lift off, back) after a still pre-roll; the sensor
//             head's pan follows a slow scripted sweep; the left camera sends images at image_rate.
//   operator  presight's PredictiveDisplay on the local model (the scene with pose errors injected),
//             fed the commanded joint trajectory and the task events of the operator's program, and
//             the images and joint states as they arrive; the operator's head moves the display
//             camera (head_motion) around the sensor head's left camera.
//   truth     for each evaluated frame, the simulator's image from the display camera at t_p with the
//             true robot state (no camera noise).
//   methods   D0, D1, D2 (predict/baselines.h) and presight, each scored against the truth (PSNR and
//             SSIM over all pixels; untextured fraction = pixels no image coloured; for presight, the
//             inferred fraction = pixels coloured from seen points next to surface points no image saw,
//             render::AtlasBakeOptions::infer_radius, counted apart from both).
// Several round trips can be evaluated in one run: the site, its images and the truth are shared, and
// each round trip has its own link and display.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/predict/accuracy_monitor.h"
#include "presight/predict/local_model.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/task_event.h"
#include "presight/util/status.h"

namespace presight::eval {

enum class Method { kD0 = 0, kD1 = 1, kD2 = 2, kPresight = 3 };
inline constexpr int kMethodCount = 4;
const char* MethodName(Method method);  // "D0", "D1", "D2", "presight"

// Pose errors on the motor (with its cap and bolts), the bolt container and the valve.
predict::PoseErrorOptions DefaultPoseErrors();

struct SessionConfig {
  std::string scene = "workcell";           // built-in name or YAML path
  double duration = 20.0;                   // [s] evaluated display time
  std::vector<double> round_trips = {1.0};  // [s]; the first is the main one (sample frames, frame times)
  double jitter = 0.0;                      // [s] one-way jitter (standard deviation)
  double bandwidth_bps = 20e6;              // downlink [bit/s]; 0 = unlimited
  double image_rate = 10.0;                 // [Hz] camera images sent by the site
  int jpeg_quality = 95;                    // about 11 Mbit/s at 10 Hz of 640x480 work-cell images
  // The images' colour at full resolution (JPEG 4:4:4) rather than half (4:2:0).
  bool jpeg_full_chroma = true;
  // [Hz] images of the stereo head's right camera sent as well (0 = none; at most image_rate): they
  // show surfaces the left camera does not see from where the operator's eye is (about 2 Mbit/s at 2 Hz).
  double right_image_rate = 2.0;
  double eval_rate = 5.0;  // [Hz] display frames compared with the truth
  int display_width = 1280;
  int display_height = 720;
  double head_motion = 1.0;  // scale of the operator's head motion (0 = still)
  // [s] the sensor head's survey sweep before the task (eval/session_script.h HeadPan); 0 = none. The
  // pre-roll grows by as much, so the task starts after its images have come back.
  double survey = 3.0;
  bool inject_pose_errors = true;
  // The objects the station located by virtualization carry the seeds' pose errors (1-3 cm, 1-2 deg);
  // the room, the table, the rack and the sensor head are surveyed fixtures and carry none.
  predict::PoseErrorOptions pose_errors = DefaultPoseErrors();
  // Samples per pixel of the site's camera images and of the truth: a camera's pixel integrates the
  // light over its area (4 stratified samples), it does not point-sample the scene.
  int camera_samples_per_pixel = 4;
  int truth_samples_per_pixel = 4;
  int sample_frames = 3;  // frames kept as images for the report (main round trip)
  uint64_t seed = 1;

  Status Validate() const;
};

struct MethodScore {
  double psnr_db = 0.0;
  double ssim = 0.0;
  double untextured_fraction = 0.0;
  double inferred_fraction = 0.0;  // presight only: textured, but not from what an image saw there
};

struct FrameRecord {
  double t_p = 0.0;         // [s] site time predicted
  double image_time = 0.0;  // [s] t_r of the newest usable image (NaN before the first)
  std::array<MethodScore, kMethodCount> scores;
  double presight_ms = 0.0;  // the display's draw time for this frame (GPU finished)
  double quad_ms = 0.0;      // a full-screen textured quad's, drawn as the frame is, right after it
  double submit_ms = 0.0;    // of presight_ms, the time until the draw's calls returned (the main thread's part)
};

struct SampleFrame {
  double t_p = 0.0;
  Image truth;
  std::array<Image, kMethodCount> methods;
  Mask presight_textured;  // the pixels of presight's frame that an image textured (or inferred)
  Mask presight_seen;      // of those, the ones an image saw (not inferred)
};

struct RoundTripResult {
  double round_trip = 0.0;
  std::vector<FrameRecord> frames;
  std::array<MethodScore, kMethodCount> mean;  // over frames
  double frame_ms_p50 = 0.0;
  double frame_ms_p99 = 0.0;
  // The display's work per arriving image (PredictiveDisplay::Receive: the monitor's prediction and the
  // bake), GPU finished; an operator's station does it between frames.
  double receive_ms_p50 = 0.0;
  double receive_ms_p99 = 0.0;
  std::vector<predict::AccuracyReport> accuracy;  // one per image the display received (after the first)
  int images_sent = 0;
  int images_received = 0;
  int images_lost = 0;
};

struct SessionResult {
  SessionConfig config;
  std::vector<RoundTripResult> round_trips;  // in config order
  std::vector<SampleFrame> samples;          // main round trip
  std::vector<predict::InjectedPoseError> pose_errors;
  std::vector<std::string> events;  // the site's task events, described
  // A full-screen textured quad at the display size, in the same context: timed beside each frame as the
  // frame is (after as many untimed draws, so both meet the same caches and machine), p50 over every
  // round trip's frames; and drawn 30 times in a row after the session.
  double quad_ms_p50 = 0.0;
  double quad_alone_ms_p50 = 0.0;
  std::string renderer;  // the OpenGL renderer string
  double wall_seconds = 0.0;
};

// Called with (frames done, frames total).
using SessionProgress = std::function<void(int, int)>;

// Runs the session. Errors: invalid configuration, an unknown scene, no OpenGL context, a robot task
// that fails.
Result<SessionResult> RunSession(const SessionConfig& config, const SessionProgress& progress = {});

// A session the distributed nodes ran (node/: site, link and operator as processes) and the operator
// recorded, for evaluation offline: the same frames, methods and truth as RunSession, but the images
// are those that really arrived, when they arrived, and the truth follows the arm the site measured.
struct ReplayImage {
  double usable_from = 0.0;  // [s] the t_p from which the operator could use it (arrival + round trip / 2)
  double time = 0.0;         // [s] t_r
  std::vector<uint8_t> jpeg;
  Rigid3 world_from_camera;                  // the camera at t_r, as the site reported it
  std::optional<robot::JointVector> joints;  // the arm at t_r, from the joint states received
};
struct ReplayInput {
  // scene, duration, eval_rate, display size, head_motion, survey, pose errors, seed, truth samples and sample
  // frames are used; round_trips holds the one round trip the operator measured.
  SessionConfig config;
  double preroll = 0.0;                                          // [s] session time 0 in site time
  std::vector<std::pair<double, robot::JointVector>> commanded;  // the setpoints sent, at their site times
  std::vector<std::pair<double, robot::JointVector>> measured;   // the site's joint states (the truth)
  std::vector<robot::TaskEvent> events;                          // task events the operator sent
  std::vector<ReplayImage> images;                               // in arrival order
  std::vector<double> frame_ms;  // the live display's frame times (replaces the offline ones when given)
  int images_sent = 0;           // as the site counted them (0: unknown)
};
// Errors: as RunSession, and kInvalidArgument for an input with no commanded or measured samples.
Result<SessionResult> EvaluateReplay(const ReplayInput& input, const SessionProgress& progress = {});

}  // namespace presight::eval
