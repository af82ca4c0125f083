// The operator node (`presight operator`): presight's predictive display on the operator's station.
//
// It runs the operator's program (eval/session_script.h: the first disassembly step after a still
// pre-roll) and streams it to the site as setpoints, each stamped with the site time t_p at which it
// is to take effect (t_p = site time now + round trip / 2, the round trip measured by the clock-sync
// exchange through the link), with the program's task events as "event" requests; it arms the site
// at the start. It takes the site's images with their camera poses and joint states as they arrive
// and shows, at `frame_rate` in wall time, the display's prediction for t_p from the operator's head
// (the sensor head's camera moved by the session's head motion), headless. When the site reports a
// deadman stop, the program is abandoned (its commands are stale): with `rearm` the operator arms
// again and holds the arm where it stopped. It records every sample it sends and receives, with the
// session's configuration and its frame times, to an SQLite recording (transport/recording.h) that
// `presight eval --replay` evaluates.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "presight/eval/session.h"
#include "presight/node/session_clock.h"
#include "presight/util/status.h"

namespace presight::node {

struct OperatorOptions {
  // scene, duration, display size, head motion, pose errors, seed, eval rate, truth samples and
  // sample frames (the last ones for the replay); round_trips[0] is the round trip assumed until one
  // is measured.
  eval::SessionConfig session;
  uint32_t domain = 1;
  std::string dds_config;
  SessionClock clock;
  double preroll = 1.5;          // [s] site time at which the program starts moving
  double frame_rate = 30.0;      // [Hz] display frames (wall time)
  double setpoint_rate = 100.0;  // [Hz] site time
  // An arriving image's bake goes on between frames in slices of about this many atlas texels
  // (predict::PredictiveDisplay::ContinueReceive).
  int64_t bake_slice_texels = int64_t{1} << 18;
  std::string record_path;  // the recording; empty: none
  bool overwrite_recording = false;
  bool rearm = true;

  Status Validate() const;
};

struct OperatorReport {
  int frames = 0;
  double frame_ms_p50 = 0.0;
  double frame_ms_p99 = 0.0;
  // Display frames that were due while the loop was busy and never drawn (an arriving image's bake and
  // the monitor's prediction run on the display's thread).
  int frames_missed = 0;
  // Wall time between two frames drawn (p99 and the longest: how long the screen stood still).
  double frame_gap_ms_p99 = 0.0;
  double frame_gap_ms_max = 0.0;
  // The display's work per arriving image (PredictiveDisplay::BeginReceive and the bake's slices), GPU
  // finished, and in one turn of the loop while an image is received (the begin or one slice: how long
  // the display stops drawing).
  double receive_ms_p50 = 0.0;
  double receive_ms_p99 = 0.0;
  double receive_step_ms_p50 = 0.0;
  double receive_step_ms_p99 = 0.0;
  int images_received = 0;
  // Images dropped unbaked because a newer one had arrived by the time the display was free.
  int images_skipped = 0;
  double round_trip = 0.0;     // [s] measured (0 when never measured)
  double max_staleness = 0.0;  // [s] largest t_p - t_r of the newest image shown, after the first image
  int64_t setpoints_sent = 0;
  int rearms = 0;
  int deadman_stops_seen = 0;
  std::vector<std::string> refusals;  // task requests the site refused, with its reasons
};

// Runs until site time preroll + session.duration + 0.5 s, or `stop`. Errors: configuration, scene,
// OpenGL, DDS and recording failures at start; the site refusing "arm".
Result<OperatorReport> RunOperator(const OperatorOptions& options, const std::atomic<bool>& stop);
std::string OperatorReportJson(const OperatorReport& report);

// The configuration keys the operator writes into the recording's metadata.
inline constexpr const char* kRecordingSessionKey = "presight.session";       // JSON of the session
inline constexpr const char* kRecordingFrameTimesKey = "presight.frame_ms";   // JSON array
inline constexpr const char* kRecordingRoundTripKey = "presight.round_trip";  // measured [s]

}  // namespace presight::node
