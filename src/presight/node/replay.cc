#include "presight/node/replay.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "presight/node/node_messages.h"
#include "presight/node/operator_node.h"
#include "presight/predict/joint_history.h"
#include "presight/transport/recording.h"
#include "presight/transport/topics.h"
#include "presight/util/text.h"

namespace presight::node {

std::string SessionConfigJson(const eval::SessionConfig& c, double preroll) {
  nlohmann::json j;
  j["scene"] = c.scene;
  j["duration"] = c.duration;
  j["round_trips"] = c.round_trips;
  j["image_rate"] = c.image_rate;
  j["eval_rate"] = c.eval_rate;
  j["display_width"] = c.display_width;
  j["display_height"] = c.display_height;
  j["head_motion"] = c.head_motion;
  j["survey"] = c.survey;
  j["inject_pose_errors"] = c.inject_pose_errors;
  j["pose_errors"] = {{"translation_min", c.pose_errors.translation_min},
                      {"translation_max", c.pose_errors.translation_max},
                      {"rotation_min", c.pose_errors.rotation_min},
                      {"rotation_max", c.pose_errors.rotation_max},
                      {"objects", c.pose_errors.objects},
                      {"seed", c.pose_errors.seed}};
  j["truth_samples_per_pixel"] = c.truth_samples_per_pixel;
  j["camera_samples_per_pixel"] = c.camera_samples_per_pixel;
  j["sample_frames"] = c.sample_frames;
  j["seed"] = c.seed;
  j["jpeg_quality"] = c.jpeg_quality;
  j["preroll"] = preroll;
  return j.dump();
}

Result<std::pair<eval::SessionConfig, double>> ParseSessionConfigJson(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    return Error(ErrorCode::kParse, "session configuration: not a JSON object");
  }
  eval::SessionConfig c;
  double preroll = 0.0;
  try {
    c.scene = j.at("scene").get<std::string>();
    c.duration = j.at("duration").get<double>();
    c.round_trips = j.at("round_trips").get<std::vector<double>>();
    c.image_rate = j.at("image_rate").get<double>();
    c.eval_rate = j.at("eval_rate").get<double>();
    c.display_width = j.at("display_width").get<int>();
    c.display_height = j.at("display_height").get<int>();
    c.head_motion = j.at("head_motion").get<double>();
    c.survey = j.value("survey", 0.0);  // recordings made before the survey had none
    c.inject_pose_errors = j.at("inject_pose_errors").get<bool>();
    const nlohmann::json& p = j.at("pose_errors");
    c.pose_errors.translation_min = p.at("translation_min").get<double>();
    c.pose_errors.translation_max = p.at("translation_max").get<double>();
    c.pose_errors.rotation_min = p.at("rotation_min").get<double>();
    c.pose_errors.rotation_max = p.at("rotation_max").get<double>();
    c.pose_errors.objects = p.at("objects").get<std::vector<std::string>>();
    c.pose_errors.seed = p.at("seed").get<uint64_t>();
    c.truth_samples_per_pixel = j.at("truth_samples_per_pixel").get<int>();
    c.camera_samples_per_pixel = j.value("camera_samples_per_pixel", 1);  // recordings before it: 1
    c.sample_frames = j.at("sample_frames").get<int>();
    c.seed = j.at("seed").get<uint64_t>();
    c.jpeg_quality = j.at("jpeg_quality").get<int>();
    preroll = j.at("preroll").get<double>();
  } catch (const nlohmann::json::exception& e) {
    return Error(ErrorCode::kParse, std::string("session configuration: ") + e.what());
  }
  PRESIGHT_TRY(c.Validate());
  return std::make_pair(c, preroll);
}

Result<CameraModel> CameraForImage(const CameraModel& camera, int width, int height) {
  if (width == camera.width && height == camera.height) return camera;
  const double sx = static_cast<double>(width) / camera.width;
  const double sy = static_cast<double>(height) / camera.height;
  if (width <= 0 || height <= 0 || std::abs(sx - sy) > 2.0 / std::min(width, height)) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("an image of %dx%d is not a scaled image of the %dx%d camera", width, height,
                              camera.width, camera.height));
  }
  return camera.Scaled(sx, sy);
}

Result<eval::ReplayInput> ReadReplay(const std::string& path) {
  auto context = [&path](const Error& e) { return e.WithContext("replay of " + path); };
  auto opened = transport::Recording::Open(path);
  if (!opened.ok()) return context(opened.error());
  const transport::Recording& recording = *opened;
  const auto& metadata = recording.metadata();
  const auto session = metadata.find(kRecordingSessionKey);
  if (session == metadata.end()) {
    return Error(ErrorCode::kParse, "replay of " + path + ": no session configuration (" +
                                        std::string(kRecordingSessionKey) + ") in the metadata");
  }
  auto parsed = ParseSessionConfigJson(session->second);
  if (!parsed.ok()) return context(parsed.error());
  eval::ReplayInput input;
  input.config = parsed->first;
  input.preroll = parsed->second;
  double round_trip = input.config.round_trips.front();
  if (const auto it = metadata.find(kRecordingRoundTripKey); it != metadata.end()) {
    round_trip = std::atof(it->second.c_str());
    if (!std::isfinite(round_trip) || round_trip <= 0.0) round_trip = input.config.round_trips.front();
  }
  input.config.round_trips = {round_trip};
  if (const auto it = metadata.find(kRecordingFrameTimesKey); it != metadata.end()) {
    const nlohmann::json j = nlohmann::json::parse(it->second, nullptr, false);
    if (j.is_array()) {
      for (const auto& v : j) {
        if (v.is_number()) input.frame_ms.push_back(v.get<double>());
      }
    }
  }

  auto setpoints = recording.Read<transport::SetpointMessage>(transport::kSetpointTopic);
  if (!setpoints.ok()) return context(setpoints.error());
  for (const auto& r : *setpoints) {
    robot::JointVector q;
    for (int i = 0; i < 6; ++i) q[i] = r.message.positions[i];
    const double t = Seconds(r.message.site_time.time_since_epoch());
    if (input.commanded.empty() || t > input.commanded.back().first) input.commanded.emplace_back(t, q);
  }
  auto joints = recording.Read<transport::JointStateMessage>(transport::kJointStateTopic);
  if (!joints.ok()) return context(joints.error());
  predict::JointHistory measured;
  for (const auto& r : *joints) {
    auto q = JointPositions(r.message);
    if (!q.ok()) return context(q.error());
    const double t = Seconds(r.message.header.stamp.time_since_epoch());
    if (input.measured.empty() || t > input.measured.back().first) {
      input.measured.emplace_back(t, *q);
      (void)measured.Add(t, *q);
    }
  }
  auto requests = recording.Read<transport::TaskRequestMessage>(transport::kTaskRequestTopic);
  if (!requests.ok()) return context(requests.error());
  for (const auto& r : *requests) {
    if (r.message.name != kEventRequest) continue;
    auto event = DecodeTaskEvent(r.message.arguments);
    if (!event.ok()) return context(event.error());
    input.events.push_back(std::move(*event));
  }
  auto poses = recording.Read<transport::PoseStampedMessage>(transport::kCameraPoseTopic);
  if (!poses.ok()) return context(poses.error());
  std::map<int64_t, Rigid3> pose_at;
  for (const auto& r : *poses) pose_at[r.message.header.stamp.time_since_epoch().count()] = FromPoseMessage(r.message);
  auto images = recording.Read<transport::CompressedImageMessage>(transport::kCameraCompressedTopic);
  if (!images.ok()) return context(images.error());
  for (auto& r : *images) {
    const auto pose = pose_at.find(r.message.header.stamp.time_since_epoch().count());
    if (pose == pose_at.end()) continue;  // its pose was lost on the way: the display could not use it
    eval::ReplayImage image;
    image.time = Seconds(r.message.header.stamp.time_since_epoch());
    image.usable_from = Seconds(r.received.time_since_epoch()) + round_trip / 2.0;
    image.jpeg = std::move(r.message.data);
    image.world_from_camera = pose->second;
    image.joints = measured.At(image.time);
    input.images.push_back(std::move(image));
  }
  return input;
}

}  // namespace presight::node
