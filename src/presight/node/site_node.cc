#include "presight/node/site_node.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "presight/eval/session_script.h"
#include "presight/image/image_io.h"
#include "presight/model/workcell.h"
#include "presight/model/world_timeline.h"
#include "presight/node/node_messages.h"
#include "presight/robot/joint_controller.h"
#include "presight/robot/robot_arm.h"
#include "presight/sim/renderer.h"
#include "presight/transport/adaptive_coding.h"
#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/topics.h"
#include "presight/util/text.h"

namespace presight::node {
namespace {

using transport::Participant;
using transport::Reader;
using transport::Writer;

constexpr double kStatusPeriod = 0.1;     // [s] site status
constexpr double kTimelinePeriod = 0.01;  // [s] robot states kept for rendering
constexpr double kRestVelocity = 0.01;    // [rad/s] at rest
constexpr Duration kPoll = std::chrono::milliseconds(1);

// The site's world: robot states and task events for the renderer thread. WorldTimeline's StateAt is
// thread-safe; additions happen on the control thread.
struct SharedWorld {
  std::mutex mutex;
  std::condition_variable changed;
  double robot_time = 0.0;  // latest robot state added
  std::vector<double> event_times;
  bool done = false;

  std::size_t EventsUntil(double t) {
    std::lock_guard lock(mutex);
    return static_cast<std::size_t>(
        std::count_if(event_times.begin(), event_times.end(), [t](double e) { return e <= t; }));
  }
};

// The setpoint stream's QoS with a reader history of 5 s at 100 Hz: the control loop may fall behind
// for a moment (the machine is busy) without DDS overwriting setpoints it has not taken yet.
transport::QosProfile SiteSetpointQos() {
  transport::QosProfile qos = transport::SetpointQos();
  qos.history_depth = 512;
  return qos;
}

}  // namespace

Status SiteOptions::Validate() const {
  PRESIGHT_TRY(clock.Validate());
  auto positive = [](double v, const char* name) -> Status {
    if (!std::isfinite(v) || v <= 0.0) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("site: %s must be a positive number, got %s", name, FormatShortest(v).c_str()));
    }
    return OkStatus();
  };
  PRESIGHT_TRY(positive(duration, "duration"));
  PRESIGHT_TRY(positive(image_rate, "image rate"));
  PRESIGHT_TRY(positive(joint_state_rate, "joint state rate"));
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("site: JPEG quality %d must be in 1..100", jpeg_quality));
  }
  if (image_width < 0) return Error(ErrorCode::kInvalidArgument, "site: image width must be >= 0");
  if (samples_per_pixel < 1 || samples_per_pixel > 64) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("site: samples per pixel %d must be in 1..64", samples_per_pixel));
  }
  if (!std::isfinite(survey) || survey < 0.0) {
    return Error(ErrorCode::kInvalidArgument, "site: survey = " + FormatShortest(survey) + " must be >= 0 s");
  }
  return OkStatus();
}

Result<SiteReport> RunSite(const SiteOptions& options, const std::atomic<bool>& stop) {
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(const model::Scene scene, model::LoadSceneArgument(options.scene));
  const model::SceneState initial = scene.InitialState();
  PRESIGHT_ASSIGN_OR_RETURN(eval::SensorHead head, eval::FindSensorHead(scene, "site"));
  head.survey = options.survey;
  const model::CameraSpec* left = head.left;
  if (!scene.robot.present) return Error(ErrorCode::kInvalidArgument, "site: the scene has no robot");

  // The arm.
  PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_base, scene.WorldFrom("robot.base", initial));
  robot::Puma560 puma(scene.robot.parameters);
  puma.set_world_from_base(world_from_base);
  const robot::SimulatedArmOptions arm_options = robot::SimulatedArmOptions::ForRobot(puma);
  PRESIGHT_ASSIGN_OR_RETURN(auto arm, robot::SimulatedRobotArm::Create(puma, scene.robot.initial_q, arm_options));
  robot::Simulation& simulation = arm->simulation();
  robot::JointController& controller = simulation.controller();
  model::WorldTimeline timeline(scene);
  PRESIGHT_TRY(timeline.AddRobotState(0.0, scene.robot.initial_q));

  // DDS.
  PRESIGHT_ASSIGN_OR_RETURN(Participant participant, Participant::Create(options.domain, options.dds_config));
  PRESIGHT_ASSIGN_OR_RETURN(auto setpoints, Reader<transport::SetpointMessage>::Create(
                                                participant, transport::kSetpointTopic, SiteSetpointQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto requests, Reader<transport::TaskRequestMessage>::Create(
                                               participant, transport::kTaskRequestTopic, transport::CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto statuses, Writer<transport::TaskStatusMessage>::Create(
                                               participant, transport::kTaskStatusTopic, transport::CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto joint_states, Writer<transport::JointStateMessage>::Create(
                                                   participant, transport::kJointStateTopic, transport::StateQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto site_status, Writer<transport::SiteStatusMessage>::Create(
                                                  participant, transport::kSiteStatusTopic, transport::StateQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto images, Writer<transport::CompressedImageMessage>::Create(
                                             participant, transport::kCameraCompressedTopic, transport::ImageQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto camera_poses, Writer<transport::PoseStampedMessage>::Create(
                                                   participant, transport::kCameraPoseTopic, transport::ImageQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto receipts, Reader<transport::ImageReceiptMessage>::Create(
                                               participant, transport::kImageReceiptTopic, transport::CommandQos(32)));
  const SessionClockSource clock_source(options.clock);
  PRESIGHT_ASSIGN_OR_RETURN(auto clock_server, transport::ClockSyncServer::Create(participant, clock_source));

  SiteReport report;
  std::mutex report_mutex;  // images_* and jpeg_qualities from the render thread
  SharedWorld shared;

  // The sensor head: renders the left camera at image_rate on its own thread, so that the control loop
  // never waits for the renderer.
  std::thread camera_thread([&] {
    sim::RenderOptions render_options;
    render_options.seed = options.seed;
    render_options.samples_per_pixel = options.samples_per_pixel;
    render_options.lighting = eval::SessionLighting();
    sim::Renderer renderer(render_options);
    int next = 0;
    transport::AdaptiveCodingConfig coding;
    coding.max_quality = options.jpeg_quality;
    coding.min_quality = std::min(coding.min_quality, options.jpeg_quality);
    coding.downscale_quality = std::min(coding.downscale_quality, options.jpeg_quality);
    coding.upscale_quality = std::min(coding.upscale_quality, options.jpeg_quality);
    transport::AdaptiveImageCoder coder(coding);
    for (;;) {
      // Receipts from the operator tell the coder what the link carries.
      if (options.adaptive_coding) {
        if (auto got = receipts.Take(Duration::zero()); got.ok()) {
          for (const transport::ImageReceiptMessage& r : got->samples) {
            if (auto used = coder.OnReceipt(r); !used.ok()) spdlog::warn("site: {}", used.error().message());
          }
        }
      }
      double t_image = next / options.image_rate;
      {
        std::unique_lock lock(shared.mutex);
        shared.changed.wait(lock, [&] { return shared.done || shared.robot_time >= t_image; });
        if (shared.done) return;
        // Busy past several image times: take the newest, count the rest.
        const int newest = static_cast<int>(std::floor(shared.robot_time * options.image_rate + 1e-9));
        if (newest > next) {
          std::lock_guard report_lock(report_mutex);
          report.images_skipped += newest - next;
          next = newest;
          t_image = next / options.image_rate;
        }
      }
      ++next;
      transport::CodingChoice choice;
      choice.quality = options.jpeg_quality;
      if (options.adaptive_coding) {
        choice = coder.Choose(SiteTimeFromSeconds(t_image));
        if (!choice.send) {
          std::lock_guard report_lock(report_mutex);
          ++report.images_skipped;
          continue;
        }
      }
      auto state = timeline.StateAt(t_image);
      if (!state.ok()) {
        spdlog::warn("site: no world state at {:.3f} s: {}", t_image, state.error().message());
        continue;
      }
      head.Apply(t_image, *state);
      auto snapshot = scene.Snapshot(*state);
      if (!snapshot.ok()) {
        spdlog::warn("site: {}", snapshot.error().message());
        continue;
      }
      snapshot->lighting_key = eval::SessionLightingKey(t_image, *state, shared.EventsUntil(t_image));
      auto frame = renderer.RenderCamera(*snapshot, left->name);
      if (!frame.ok()) {
        spdlog::warn("site: rendering the {} camera failed: {}", left->name, frame.error().message());
        continue;
      }
      Image picture = std::move(frame->image);
      double scale = choice.scale;
      if (options.image_width > 0 && options.image_width < picture.width()) {
        scale *= static_cast<double>(options.image_width) / picture.width();
      }
      if (scale < 1.0) {
        auto scaled = transport::ScaleImageAndCamera(picture, frame->model, scale);
        if (!scaled.ok()) {
          spdlog::warn("site: {}", scaled.error().message());
          continue;
        }
        picture = std::move(scaled->image);
      }
      transport::Header header;
      header.stamp = SiteTimeFromSeconds(t_image);
      header.frame_id = left->name;
      auto message = transport::ToJpegMessage(picture, header, choice.quality,
                                              options.jpeg_full_chroma ? JpegChroma::kFull : JpegChroma::kSubsampled);
      if (!message.ok()) {
        spdlog::warn("site: JPEG coding failed: {}", message.error().message());
        continue;
      }
      const Status pose_sent = camera_poses.Write(ToPoseMessage(frame->world_from_camera, t_image, "world"));
      const Status image_sent = images.Write(*message);
      if (!pose_sent.ok() || !image_sent.ok()) {
        spdlog::warn("site: sending the image failed: {}", (pose_sent.ok() ? image_sent : pose_sent).error().message());
        continue;
      }
      if (options.adaptive_coding) coder.OnSent(header.stamp, static_cast<uint32_t>(message->data.size()), choice);
      std::lock_guard report_lock(report_mutex);
      ++report.images_sent;
      report.jpeg_qualities.push_back(choice.quality);
      report.image_scales.push_back(static_cast<double>(picture.width()) / left->model.width);
    }
  });
  auto stop_camera = [&] {
    {
      std::lock_guard lock(shared.mutex);
      shared.done = true;
    }
    shared.changed.notify_all();
    if (camera_thread.joinable()) camera_thread.join();
  };

  // The control loop.
  std::map<uint64_t, std::pair<double, double>> submitted;  // sequence -> (site time, wall arrival)
  std::set<uint64_t> requests_done;
  std::deque<robot::JointSetpoint> waiting;  // refused with back-pressure, to retry
  double next_timeline = kTimelinePeriod;
  double next_joint_state = 0.0;
  double next_status = 0.0;
  bool was_alive = false;
  int64_t watchdog_trips = 0;
  std::optional<DeadmanStop> stopping;                              // a deadman stop not yet at rest
  std::optional<double> last_deadman_at;                            // site time of the latest deadman stop's start
  std::optional<std::pair<double, robot::JointVector>> rest_since;  // the arm at rest from then, there
  uint64_t sequence_at_stop = 0;
  std::string last_message = "holding; waiting for arm";

  auto publish_status = [&](double t) {
    const robot::ControllerState& s = controller.control_state();
    transport::SiteStatusMessage status;
    status.site_time = SiteTimeFromSeconds(t);
    status.mode = std::string(robot::ControlModeName(s.mode));
    status.armed = controller.accepting();
    status.last_setpoint = s.last_sequence_applied;
    status.setpoints_refused = controller.refusal_count();
    status.deadman_stops = static_cast<uint32_t>(report.deadman_stops.size());  // stopped and at rest
    status.message = last_message;
    const Status sent = site_status.Write(status);
    if (!sent.ok()) spdlog::warn("site: status not sent: {}", sent.error().message());
  };
  auto answer = [&](uint64_t sequence, transport::TaskState state, const std::string& message) {
    const Status sent = statuses.Write({sequence, state, message});
    if (!sent.ok()) spdlog::warn("site: task status not sent: {}", sent.error().message());
  };

  Status failure = OkStatus();
  while (!stop.load()) {
    const double sim_now = Seconds(simulation.now().time_since_epoch());
    if (sim_now >= options.duration) break;
    const double target = std::min(options.clock.Now(), options.duration);

    // Setpoints.
    auto taken = setpoints.Take(Duration::zero());
    if (!taken.ok()) {
      failure = taken.error();
      break;
    }
    report.setpoints_rejected += static_cast<int64_t>(taken->rejected.size());
    for (const Error& e : taken->rejected) spdlog::warn("site: {}", e.message());
    const double wall = WallNow();
    for (const transport::SetpointMessage& m : taken->samples) {
      ++report.setpoints_received;
      const double t = Seconds(m.site_time.time_since_epoch());
      if (last_deadman_at && t < *last_deadman_at) {
        // Sent before the stream was lost and arriving after: never replayed.
        ++report.stale_after_outage;
        continue;
      }
      robot::JointSetpoint sp;
      sp.sequence = m.sequence_number;
      sp.time = m.site_time;
      for (int j = 0; j < 6; ++j) {
        sp.q[j] = m.positions[j];
        sp.qd[j] = m.velocities.empty() ? 0.0 : m.velocities[j];
        sp.qdd[j] = m.accelerations.empty() ? 0.0 : m.accelerations[j];
      }
      submitted[sp.sequence] = {t, wall};
      waiting.push_back(sp);
    }
    while (!waiting.empty()) {
      const Status s = controller.Submit(waiting.front());
      if (!s.ok() && s.error().code() == ErrorCode::kUnavailable) break;  // the queue is full: later
      if (!s.ok()) ++report.setpoints_refused;
      waiting.pop_front();
    }
    while (submitted.size() > 4096) submitted.erase(submitted.begin());

    // Task requests, each once.
    auto tasks = requests.Take(Duration::zero());
    if (!tasks.ok()) {
      failure = tasks.error();
      break;
    }
    for (const Error& e : tasks->rejected) spdlog::warn("site: {}", e.message());
    for (const transport::TaskRequestMessage& r : tasks->samples) {
      ++report.task_requests;
      if (!requests_done.insert(r.sequence_number).second) {
        ++report.duplicate_requests;
        answer(r.sequence_number, transport::TaskState::kSucceeded, "already done (duplicate request)");
        continue;
      }
      if (r.name == kArmRequest) {
        const Status armed = controller.Arm();
        last_message = armed.ok() ? "armed" : armed.error().message();
        answer(r.sequence_number, armed.ok() ? transport::TaskState::kSucceeded : transport::TaskState::kRefused,
               last_message);
      } else if (r.name == kStopRequest) {
        controller.Disarm();
        last_message = "stopped by the operator";
        answer(r.sequence_number, transport::TaskState::kSucceeded, last_message);
      } else if (r.name == kEventRequest) {
        auto event = DecodeTaskEvent(r.arguments);
        if (!event.ok()) {
          answer(r.sequence_number, transport::TaskState::kRefused, event.error().message());
          continue;
        }
        // An event that arrives after its time takes effect now.
        const double robot_time = Seconds(simulation.now().time_since_epoch());
        if (Seconds(event->time.time_since_epoch()) < robot_time) event->time = SiteTimeFromSeconds(robot_time);
        const Status added = timeline.AddTaskEvent(*event);
        if (added.ok()) {
          report.events.push_back(robot::DescribeEvent(*event));
          std::lock_guard lock(shared.mutex);
          shared.event_times.push_back(Seconds(event->time.time_since_epoch()));
        }
        answer(r.sequence_number, added.ok() ? transport::TaskState::kSucceeded : transport::TaskState::kRefused,
               added.ok() ? "applied" : added.error().message());
      } else {
        answer(r.sequence_number, transport::TaskState::kRefused,
               "unknown task '" + r.name + "' (the site knows arm, stop and event)");
      }
    }

    // Liveliness of the setpoint stream: a writer that is gone stops the arm at once.
    if (auto live = setpoints.Liveliness(); live.ok()) {
      const bool alive = live->alive_count > 0;
      if (was_alive && !alive && controller.accepting()) {
        controller.Disarm();
        last_message = "command stream lost (liveliness): stopped";
        spdlog::warn("site: {}", last_message);
      }
      was_alive = alive;
    }
    if (auto served = clock_server.Serve(Duration::zero()); !served.ok()) {
      spdlog::warn("site: clock sync: {}", served.error().message());
    }

    // The arm, up to now.
    while (Seconds(simulation.now().time_since_epoch()) + 1e-9 < target) {
      simulation.Step();
      const double t = Seconds(simulation.now().time_since_epoch());
      const robot::ControllerState& s = controller.control_state();
      if (s.watchdog_trips > watchdog_trips) {
        watchdog_trips = s.watchdog_trips;
        DeadmanStop stop_record;
        const auto it = submitted.find(s.last_sequence_applied);
        stop_record.last_setpoint_time = it != submitted.end() ? it->second.first : t;
        stop_record.wall_seconds = it != submitted.end() ? -it->second.second : -WallNow();
        stopping = stop_record;
        last_deadman_at = t;
        last_message = "command stream lost: stopping (deadman); arm again to resume";
        spdlog::warn("site: {} at {:.3f} s", last_message, t);
      }
      if (stopping && s.mode == robot::ControlMode::kHolding && rest_since) {
        // At rest since rest_since (or since the last setpoint, for an arm that was still).
        const double rest = std::max(rest_since->first, stopping->last_setpoint_time);
        stopping->stopped_time = rest;
        stopping->q_at_rest = rest_since->second;
        stopping->wall_seconds = std::max(0.0, stopping->wall_seconds + WallNow() - (t - rest) / options.clock.scale);
        sequence_at_stop = s.last_sequence_applied;
        report.deadman_stops.push_back(*stopping);
        stopping.reset();
        last_message = "stopped and holding (deadman); arm again to resume";
      }
      const bool at_rest =
          s.qd_measured.cwiseAbs().maxCoeff() < kRestVelocity && s.qd_reference.cwiseAbs().maxCoeff() < kRestVelocity;
      if (!at_rest) rest_since.reset();
      if (at_rest && !rest_since) rest_since = std::make_pair(t, s.q_measured);
      if (!report.deadman_stops.empty() && std::isnan(report.deadman_stops.back().first_setpoint_after) &&
          s.last_sequence_applied != sequence_at_stop) {
        const auto it = submitted.find(s.last_sequence_applied);
        report.deadman_stops.back().first_setpoint_after = it != submitted.end() ? it->second.first : t;
      }
      if (t + 1e-9 >= next_timeline) {
        const Status added = timeline.AddRobotState(t, s.q_measured);
        if (!added.ok()) spdlog::warn("site: {}", added.error().message());
        next_timeline += kTimelinePeriod;
        {
          std::lock_guard lock(shared.mutex);
          shared.robot_time = t;
        }
        shared.changed.notify_all();
      }
      if (t + 1e-9 >= next_joint_state) {
        const Status sent = joint_states.Write(ToJointState(t, s.q_measured, s.qd_measured));
        if (!sent.ok()) spdlog::warn("site: joint state not sent: {}", sent.error().message());
        next_joint_state += 1.0 / options.joint_state_rate;
      }
      if (t + 1e-9 >= next_status) {
        publish_status(t);
        next_status += kStatusPeriod;
      }
    }
    std::this_thread::sleep_for(kPoll);
  }
  stop_camera();
  if (!failure.ok()) return failure.error();
  report.site_seconds = Seconds(simulation.now().time_since_epoch());
  report.setpoints_applied = controller.control_state().setpoints_applied;
  report.final_mode = std::string(robot::ControlModeName(controller.control_state().mode));
  report.final_q = controller.control_state().q_measured;
  publish_status(report.site_seconds);
  (void)statuses.WaitForAcknowledgments(std::chrono::milliseconds(500));
  return report;
}

std::string SiteReportJson(const SiteReport& report) {
  nlohmann::json j;
  j["site_seconds"] = report.site_seconds;
  j["setpoints"] = {{"received", report.setpoints_received},
                    {"applied", report.setpoints_applied},
                    {"refused", report.setpoints_refused},
                    {"rejected", report.setpoints_rejected},
                    {"stale_after_outage", report.stale_after_outage}};
  j["task_requests"] = report.task_requests;
  j["duplicate_requests"] = report.duplicate_requests;
  j["images"] = {{"sent", report.images_sent}, {"skipped", report.images_skipped}};
  nlohmann::json stops = nlohmann::json::array();
  for (const DeadmanStop& s : report.deadman_stops) {
    stops.push_back(
        {{"last_setpoint_time", s.last_setpoint_time},
         {"stopped_time", s.stopped_time},
         {"stop_after_s", s.stopped_time - s.last_setpoint_time},
         {"wall_seconds", s.wall_seconds},
         {"q_at_rest", std::vector<double>(s.q_at_rest.data(), s.q_at_rest.data() + 6)},
         {"first_setpoint_after",
          std::isnan(s.first_setpoint_after) ? nlohmann::json(nullptr) : nlohmann::json(s.first_setpoint_after)}});
  }
  j["deadman_stops"] = stops;
  j["events"] = report.events;
  j["jpeg_qualities"] = report.jpeg_qualities;
  j["image_scales"] = report.image_scales;
  j["final_mode"] = report.final_mode;
  j["final_q"] = std::vector<double>(report.final_q.data(), report.final_q.data() + 6);
  return j.dump(2);
}

}  // namespace presight::node
