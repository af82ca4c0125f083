// A recorded session (the operator's recording, transport/recording.h) turned back into the inputs of
// the offline evaluation (eval::EvaluateReplay): `presight eval --replay FILE`.
#pragma once

#include <string>

#include "presight/eval/session.h"
#include "presight/geometry/camera_model.h"
#include "presight/util/status.h"

namespace presight::node {

// The session configuration and pre-roll as JSON text (the recording's metadata), and back. Parse
// errors name the key.
std::string SessionConfigJson(const eval::SessionConfig& config, double preroll);
Result<std::pair<eval::SessionConfig, double>> ParseSessionConfigJson(const std::string& text);

// The camera model of an image of `width` x `height` taken by `camera` (the site may send smaller
// images when the link is slow). Error kInvalidArgument for a size of another aspect ratio.
Result<CameraModel> CameraForImage(const CameraModel& camera, int width, int height);

// Reads the recording at `path`: the setpoints sent (commanded), the joint states received (the
// measured arm: the truth of a simulated site), the task events sent, the images with their camera
// poses and arrival times (usable one half round trip later, the round trip the operator measured)
// and the live frame times. Errors name the file and what is missing or malformed.
Result<eval::ReplayInput> ReadReplay(const std::string& path);

}  // namespace presight::node
