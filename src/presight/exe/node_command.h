// What node_command.cc gives demo_command.cc: the distributed demo and the replay evaluation.
#pragma once

#include <cstdint>
#include <string>

#include "presight/eval/session.h"
#include "presight/util/status.h"

namespace presight::exe {

// `presight demo --processes`: the session with site, link and operator as three processes; the
// operator's recording (OUT/session.sqlite) is evaluated offline as `presight eval --replay` does.
struct ProcessesDemoOptions {
  double time_scale = 0.1;       // site seconds per wall second (the simulated site renders slower than real time)
  double startup_seconds = 8.0;  // wall time for the processes to start and discover each other
  uint32_t domain = 40;          // the site's domain; the operator's is the next one
  std::string security;          // a `presight security init` folder, or empty
  std::string outages;           // link outages, start,end pairs [s]
};
Result<eval::SessionResult> RunProcessesDemo(const eval::SessionConfig& config, const std::string& out,
                                             const ProcessesDemoOptions& options,
                                             const eval::SessionProgress& progress);
// `presight eval --replay FILE`.
Result<eval::SessionResult> EvaluateRecording(const std::string& path, const eval::SessionProgress& progress);

}  // namespace presight::exe
