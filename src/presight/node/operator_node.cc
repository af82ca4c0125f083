#include "presight/node/operator_node.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "presight/eval/session_script.h"
#include "presight/model/workcell.h"
#include "presight/node/node_messages.h"
#include "presight/node/replay.h"
#include "presight/predict/joint_history.h"
#include "presight/predict/local_model.h"
#include "presight/predict/predictive_display.h"
#include "presight/render/egl_context.h"
#include "presight/render/render_target.h"
#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/recording.h"
#include "presight/transport/topics.h"
#include "presight/util/text.h"

namespace presight::node {
namespace {

using transport::Participant;
using transport::Reader;
using transport::Writer;

// The program's reference at time t (linear between samples, held outside them).
robot::JointVector ReferenceAt(const std::vector<std::pair<double, robot::JointVector>>& reference, double t) {
  if (t <= reference.front().first) return reference.front().second;
  if (t >= reference.back().first) return reference.back().second;
  const auto it = std::lower_bound(reference.begin(), reference.end(), t,
                                   [](const auto& sample, double time) { return sample.first < time; });
  const auto& [t1, q1] = *it;
  const auto& [t0, q0] = *std::prev(it);
  const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
  return q0 + a * (q1 - q0);
}

// Records one sample; a failure is logged once per topic, the session goes on.
template <typename M>
void Record(transport::Recorder* recorder, const char* topic, double t, const M& message) {
  if (recorder == nullptr) return;
  const Status s = recorder->Append(topic, SiteTimeFromSeconds(t), message);
  if (!s.ok()) spdlog::warn("operator: recording {}: {}", topic, s.error().message());
}

}  // namespace

Status OperatorOptions::Validate() const {
  PRESIGHT_TRY(session.Validate());
  PRESIGHT_TRY(clock.Validate());
  if (!std::isfinite(preroll) || preroll < 0.0)
    return Error(ErrorCode::kInvalidArgument, "operator: preroll must be >= 0");
  if (!std::isfinite(frame_rate) || frame_rate <= 0.0 || frame_rate > 1000.0) {
    return Error(ErrorCode::kInvalidArgument, "operator: frame rate must be in (0, 1000] Hz");
  }
  if (bake_slice_texels < 1) return Error(ErrorCode::kInvalidArgument, "operator: bake slice must be >= 1 texel");
  if (!std::isfinite(setpoint_rate) || setpoint_rate < 20.0 || setpoint_rate > 2000.0) {
    return Error(ErrorCode::kInvalidArgument,
                 "operator: setpoint rate must be in [20, 2000] Hz (the site stops after 20 ms without one)");
  }
  return OkStatus();
}

Result<OperatorReport> RunOperator(const OperatorOptions& options, const std::atomic<bool>& stop) {
  PRESIGHT_TRY(options.Validate());
  const eval::SessionConfig& session = options.session;
  PRESIGHT_ASSIGN_OR_RETURN(const model::Scene scene, model::LoadSceneArgument(session.scene));
  const model::SceneState initial = scene.InitialState();
  PRESIGHT_ASSIGN_OR_RETURN(eval::SensorHead head, eval::FindSensorHead(scene, "operator"));
  head.survey = session.survey;
  const model::CameraSpec* left = head.left;
  const double end = options.preroll + session.duration + 0.5;

  // The program, planned on the station's model of the arm (the robot is surveyed: no pose error).
  PRESIGHT_ASSIGN_OR_RETURN(const eval::ProgramRun program,
                            eval::RunDisassemblyProgram(scene, options.preroll, end + 0.5));
  model::Scene local_scene = scene;
  if (session.inject_pose_errors) {
    PRESIGHT_ASSIGN_OR_RETURN(predict::LocalModel local, predict::MakeLocalModel(scene, session.pose_errors));
    local_scene = std::move(local.scene);
  }

  // The display.
  PRESIGHT_ASSIGN_OR_RETURN(auto context, render::EglContext::CreateHeadless());
  PRESIGHT_TRY(context->MakeCurrent());
  PRESIGHT_ASSIGN_OR_RETURN(auto display, predict::PredictiveDisplay::Create(local_scene));
  PRESIGHT_ASSIGN_OR_RETURN(auto target, render::RenderTarget::Create(session.display_width, session.display_height));
  const CameraModel display_camera = eval::DisplayCamera(left->model, session.display_width, session.display_height);
  {
    // The shaders an arriving image needs, compiled now rather than while the display must keep its rate.
    PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot at_start, local_scene.Snapshot(initial));
    const model::PosedCamera* camera = at_start.FindCamera(left->name);
    if (camera != nullptr) PRESIGHT_TRY(display->WarmUp(left->model, camera->world_from_camera));
    render::FinishGpu();
  }

  // The recording.
  std::optional<transport::Recorder> recorder;
  if (!options.record_path.empty()) {
    std::map<std::string, std::string> metadata = {{kRecordingSessionKey, SessionConfigJson(session, options.preroll)}};
    PRESIGHT_ASSIGN_OR_RETURN(auto created,
                              transport::Recorder::Create(options.record_path, metadata, options.overwrite_recording));
    recorder.emplace(std::move(created));
  }
  transport::Recorder* rec = recorder ? &*recorder : nullptr;

  // DDS.
  using namespace transport;
  PRESIGHT_ASSIGN_OR_RETURN(Participant participant, Participant::Create(options.domain, options.dds_config));
  PRESIGHT_ASSIGN_OR_RETURN(auto setpoints,
                            Writer<SetpointMessage>::Create(participant, kSetpointTopic, SetpointQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto requests,
                            Writer<TaskRequestMessage>::Create(participant, kTaskRequestTopic, CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto receipts,
                            Writer<ImageReceiptMessage>::Create(participant, kImageReceiptTopic, CommandQos(32)));
  PRESIGHT_ASSIGN_OR_RETURN(auto statuses,
                            Reader<TaskStatusMessage>::Create(participant, kTaskStatusTopic, CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto site_status,
                            Reader<SiteStatusMessage>::Create(participant, kSiteStatusTopic, StateQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto joint_states,
                            Reader<JointStateMessage>::Create(participant, kJointStateTopic, StateQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto images,
                            Reader<CompressedImageMessage>::Create(participant, kCameraCompressedTopic, ImageQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto poses, Reader<PoseStampedMessage>::Create(participant, kCameraPoseTopic, ImageQos()));
  const SessionClockSource clock_source(options.clock);
  PRESIGHT_ASSIGN_OR_RETURN(auto clock_client, ClockSyncClient::Create(participant, 1, clock_source));

  OperatorReport report;
  // The recorder and the request numbering are shared by the command thread and this one.
  std::mutex shared;
  uint64_t next_request = 1;
  auto request = [&](const std::string& name, std::vector<std::string> args, double t) -> Result<uint64_t> {
    std::lock_guard lock(shared);
    TaskRequestMessage message{next_request++, name, std::move(args)};
    PRESIGHT_TRY(requests.Write(message));
    Record(rec, kTaskRequestTopic, t, message);
    return message.sequence_number;
  };

  // Wait for the site (through the link) before the program starts.
  if (Status found = requests.WaitForReaders(1, std::chrono::seconds(20)); !found.ok()) {
    return found.error().WithContext("operator: no site on the task request topic");
  }
  if (Status found = setpoints.WaitForReaders(1, std::chrono::seconds(10)); !found.ok()) {
    return found.error().WithContext("operator: no site on the setpoint topic");
  }

  std::atomic<double> round_trip{session.round_trips.front()};
  bool measured_round_trip = false;
  uint64_t arm_sequence = 0;
  bool armed = false;  // the site acknowledged the first "arm" (setpoints flow from the start: the
                       // controller stops again if none comes for 100 ms after it arms)
  uint32_t deadman_seen = 0;
  double rearm_after = std::nan("");       // site time after which a joint state must have come to re-arm (NaN: none)
  std::optional<robot::JointVector> hold;  // after a deadman stop: hold here instead of the program (under `shared`)
  // What the command thread sent, for the display (which lives on this thread).
  std::vector<std::pair<double, robot::JointVector>> commanded;
  std::vector<robot::TaskEvent> events_sent;
  std::atomic<int64_t> setpoints_sent{0};
  predict::JointHistory measured;
  std::map<int64_t, PoseStampedMessage> pending_poses;  // by stamp [ns]
  std::map<int64_t, CompressedImageMessage> pending_images;
  double newest_image = -1.0;
  double next_stale_warning = 0.0;  // [wall s]
  std::vector<double> frame_ms;
  std::vector<double> receive_ms;       // the display's work per image, its bake's slices included
  std::vector<double> receive_step_ms;  // the display's work in one turn of the loop while receiving
  double receive_work_ms = 0.0;         // so far for the image being received
  double next_ping = 0.0;
  const double frame_period = 1.0 / options.frame_rate;
  double next_frame_wall = WallNow();
  double last_frame_wall = -1.0;     // [wall s] when the last frame was drawn
  std::vector<double> frame_gap_ms;  // wall time between two frames drawn

  // The command path, on its own thread so that nothing the display does can hold up the setpoint
  // stream (the site stops 20 ms after its last setpoint): arm at the start, then the program's
  // setpoints up to t_p, and its events.
  PRESIGHT_ASSIGN_OR_RETURN(arm_sequence, request(kArmRequest, {}, options.clock.Now()));
  std::atomic<bool> commands_done{false};
  Status command_failure = OkStatus();
  std::thread command_thread([&] {
    const double dt = 1.0 / options.setpoint_rate;
    uint64_t setpoint_sequence = 0;
    double last_setpoint_time = -1.0;
    std::size_t next_event = 0;
    while (!stop.load() && !commands_done.load()) {
      const double now = options.clock.Now();
      const double t_p = now + round_trip.load() / 2.0;
      if (last_setpoint_time < 0.0) last_setpoint_time = t_p - dt;
      std::optional<robot::JointVector> held;
      {
        std::lock_guard lock(shared);
        held = hold;
      }
      while (last_setpoint_time + dt <= t_p + 1e-9) {
        const double t = last_setpoint_time + dt;
        SetpointMessage m;
        m.sequence_number = ++setpoint_sequence;
        m.site_time = SiteTimeFromSeconds(t);
        const robot::JointVector q = held ? *held : ReferenceAt(program.reference, t);
        const robot::JointVector q_next = held ? *held : ReferenceAt(program.reference, t + dt);
        const robot::JointVector q_prev = held ? *held : ReferenceAt(program.reference, t - dt);
        const robot::JointVector qd = (q_next - q_prev) / (2.0 * dt);
        const robot::JointVector qdd = (q_next - 2.0 * q + q_prev) / (dt * dt);
        m.positions.assign(q.data(), q.data() + 6);
        m.velocities.assign(qd.data(), qd.data() + 6);
        m.accelerations.assign(qdd.data(), qdd.data() + 6);
        if (Status sent = setpoints.Write(m); !sent.ok()) {
          spdlog::warn("operator: setpoint: {}", sent.error().message());
        }
        ++setpoints_sent;
        std::lock_guard lock(shared);
        Record(rec, kSetpointTopic, now, m);
        if (!held) commanded.emplace_back(t, q);
        last_setpoint_time = t;
      }
      while (!held && next_event < program.events.size() && Seconds(program.events[next_event].time) <= t_p) {
        const robot::TaskEvent& e = program.events[next_event++];
        auto sent = request(kEventRequest, EncodeTaskEvent(e), now);
        if (!sent.ok()) {
          command_failure = sent.error();
          return;
        }
        std::lock_guard lock(shared);
        events_sent.push_back(e);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(1000));
    }
  });
  struct Joiner {
    std::atomic<bool>& done;
    std::thread& thread;
    ~Joiner() {
      done.store(true);
      if (thread.joinable()) thread.join();
    }
  } joiner{commands_done, command_thread};

  auto record = [&](const char* topic, double t, const auto& message) {
    std::lock_guard lock(shared);
    Record(rec, topic, t, message);
  };

  while (!stop.load()) {
    const double now = options.clock.Now();
    if (now >= end) break;
    if (!command_failure.ok()) return command_failure.error();

    // Round trip, by the clock-sync exchange through the link.
    if (now >= next_ping) {
      if (Status s = clock_client.Ping(); !s.ok()) spdlog::warn("operator: clock ping: {}", s.error().message());
      next_ping = now + 0.25;
    }
    if (auto got = clock_client.Receive(Duration::zero()); got.ok() && *got > 0) {
      if (const auto estimate = clock_client.Estimate()) {
        round_trip.store(Seconds(estimate->round_trip));
        if (!measured_round_trip) spdlog::info("operator: measured round trip {:.3f} s", round_trip.load());
        measured_round_trip = true;
      }
    }
    const double t_p = now + round_trip.load() / 2.0;

    {
      // The commands the thread sent, into the display's commanded timeline.
      std::lock_guard lock(shared);
      for (const auto& [t, q] : commanded) PRESIGHT_TRY(display->AddCommandedJoints(t, q));
      commanded.clear();
      for (const robot::TaskEvent& e : events_sent) {
        if (local_scene.FindObject(e.object) >= 0) PRESIGHT_TRY(display->AddTaskEvent(e));
      }
      events_sent.clear();
    }

    // What came back.
    if (auto taken = statuses.Take(Duration::zero()); taken.ok()) {
      for (const TaskStatusMessage& s : taken->samples) {
        record(kTaskStatusTopic, now, s);
        if (s.acknowledged_sequence == arm_sequence && s.state == TaskState::kSucceeded && !armed) {
          armed = true;
          spdlog::info("operator: the site is armed");
        }
        if (s.acknowledged_sequence == arm_sequence && s.state == TaskState::kRefused) {
          return Error(ErrorCode::kRefused, "operator: the site refused to arm: " + s.message);
        }
        if (s.state == TaskState::kRefused || s.state == TaskState::kFailed) {
          report.refusals.push_back(StringPrintf(
              "request %llu: %s", static_cast<unsigned long long>(s.acknowledged_sequence), s.message.c_str()));
          spdlog::warn("operator: the site refused request {}: {}", s.acknowledged_sequence, s.message);
        }
      }
    }
    if (auto taken = site_status.Take(Duration::zero()); taken.ok()) {
      for (const SiteStatusMessage& s : taken->samples) {
        record(kSiteStatusTopic, now, s);
        if (s.deadman_stops > deadman_seen) {
          deadman_seen = s.deadman_stops;
          ++report.deadman_stops_seen;
          spdlog::warn("operator: the site stopped the arm (command stream lost): {}", s.message);
          // The program's commands are stale now. Arm again holding where the arm stopped, once a joint
          // state taken after the stop has come (the controller refuses a first setpoint more than
          // 0.02 rad from where it holds).
          if (options.rearm) rearm_after = Seconds(s.site_time.time_since_epoch());
        }
      }
    }
    if (auto taken = joint_states.Take(Duration::zero()); taken.ok()) {
      for (const JointStateMessage& m : taken->samples) {
        record(kJointStateTopic, now, m);
        auto q = JointPositions(m);
        if (!q.ok()) {
          spdlog::warn("operator: {}", q.error().message());
          continue;
        }
        const double t = Seconds(m.header.stamp.time_since_epoch());
        // (The display takes the measured arm with each image, at its t_r.)
        if (measured.empty() || t > measured.last_time()) (void)measured.Add(t, *q);
      }
    }
    if (!std::isnan(rearm_after) && !measured.empty() && measured.last_time() >= rearm_after + 0.02) {
      {
        std::lock_guard lock(shared);
        hold = *measured.At(measured.last_time());
      }
      if (auto sent = request(kArmRequest, {}, now); !sent.ok()) return sent.error();
      ++report.rearms;
      rearm_after = std::nan("");
    }
    if (auto taken = poses.Take(Duration::zero()); taken.ok()) {
      for (PoseStampedMessage& m : taken->samples) {
        record(kCameraPoseTopic, now, m);
        pending_poses[m.header.stamp.time_since_epoch().count()] = std::move(m);
      }
    }
    if (auto taken = images.Take(Duration::zero()); taken.ok()) {
      for (CompressedImageMessage& m : taken->samples) {
        record(kCameraCompressedTopic, now, m);
        const double t_r = Seconds(m.header.stamp.time_since_epoch());
        ImageReceiptMessage receipt{m.header.stamp, SiteTimeFromSeconds(std::max(now, t_r)),
                                    static_cast<uint32_t>(m.data.size())};
        if (Status s = receipts.Write(receipt); !s.ok()) spdlog::warn("operator: receipt: {}", s.error().message());
        record(kImageReceiptTopic, now, receipt);
        pending_images[m.header.stamp.time_since_epoch().count()] = std::move(m);
      }
    }
    // The newest image with its pose goes to the display once the last one is baked; its bake then goes
    // on a slice per turn of the loop, so that frames are drawn in between. Older images still waiting
    // are dropped: they arrived while the display was busy, and baking them first would only delay the
    // newest (never an older one than it has).
    auto chosen = pending_images.end();
    for (auto it = pending_images.begin(); it != pending_images.end();) {
      if (it->first * 1e-9 <= newest_image) {
        it = pending_images.erase(it);
        continue;
      }
      if (pending_poses.count(it->first) != 0) chosen = it;
      ++it;
    }
    // One step of the display's work on an image: counted, and its image's total once it is done.
    const auto receive_step = [&](const Stopwatch& work) {
      const double ms = 1e3 * work.ElapsedSeconds();
      receive_step_ms.push_back(ms);
      receive_work_ms += ms;
      if (!display->receiving()) receive_ms.push_back(receive_work_ms);
    };
    if (display->receiving()) {
      const Stopwatch work;
      display->ContinueReceive(options.bake_slice_texels);
      render::FinishGpu();
      receive_step(work);
    } else if (chosen != pending_images.end()) {
      for (auto it = pending_images.begin(); it != chosen;) {
        ++report.images_skipped;
        it = pending_images.erase(it);
      }
      const auto it = chosen;
      const auto pose = pending_poses.find(it->first);
      const double t_r = it->first * 1e-9;
      auto decoded = DecodeCompressedImage(it->second);
      auto camera = decoded.ok() ? CameraForImage(left->model, decoded->width(), decoded->height())
                                 : Result<CameraModel>(decoded.error());
      if (decoded.ok() && !camera.ok()) decoded = camera.error();
      if (decoded.ok()) {
        predict::ReceivedImage received;
        received.time = t_r;
        received.camera = *camera;
        received.image = std::move(*decoded);
        received.world_from_camera = FromPoseMessage(pose->second);
        received.joints = measured.At(t_r);
        receive_work_ms = 0.0;
        const Stopwatch work;
        auto got = display->BeginReceive(received);
        render::FinishGpu();
        receive_step(work);
        if (got.ok()) {
          newest_image = t_r;
          ++report.images_received;
        } else {
          spdlog::warn("operator: image at {:.3f} s not used: {}", t_r, got.error().message());
        }
      } else {
        spdlog::warn("operator: {}", decoded.error().message());
      }
      pending_images.erase(it);
    }
    while (!pending_poses.empty() && pending_poses.begin()->first * 1e-9 < newest_image - 2.0) {
      pending_poses.erase(pending_poses.begin());
    }

    // The frame.
    if (WallNow() >= next_frame_wall) {
      if (report.frames > 0) report.frames_missed += static_cast<int>((WallNow() - next_frame_wall) / frame_period);
      auto snapshot = display->SnapshotAt(t_p, false);
      model::SceneState head_state = initial;
      head.Apply(t_p, head_state);
      auto head_snapshot = local_scene.Snapshot(head_state);
      if (snapshot.ok() && head_snapshot.ok() && head_snapshot->FindCamera(left->name) != nullptr) {
        render::RenderCamera view;
        view.model = display_camera;
        view.world_from_camera = head_snapshot->FindCamera(left->name)->world_from_camera *
                                 eval::HeadOffset(t_p - options.preroll, session.head_motion);
        const Stopwatch draw;
        const Status drawn = display->Render(t_p, view, *target);
        render::FinishGpu();
        if (drawn.ok()) {
          frame_ms.push_back(1e3 * draw.ElapsedSeconds());
          const double drawn_at = WallNow();
          if (last_frame_wall >= 0.0) frame_gap_ms.push_back(1e3 * (drawn_at - last_frame_wall));
          last_frame_wall = drawn_at;
          ++report.frames;
          if (newest_image >= 0.0) {
            const double staleness = t_p - newest_image;
            report.max_staleness = std::max(report.max_staleness, staleness);
            // The display goes on at full rate through an outage; the operator is told how old its
            // textures are once they are clearly older than the link explains.
            const double wall = WallNow();
            if (staleness > round_trip.load() + 0.5 && wall >= next_stale_warning) {
              spdlog::warn("operator: the newest image is {:.1f} s old (round trip {:.2f} s): textures are stale",
                           staleness, round_trip.load());
              next_stale_warning = wall + 2.0;
            }
          }
        } else {
          spdlog::warn("operator: frame at {:.3f} s: {}", t_p, drawn.error().message());
        }
      }
      next_frame_wall = std::max(next_frame_wall + frame_period, WallNow() - frame_period);
    }
    if (rec != nullptr) {
      std::lock_guard lock(shared);
      if (Status s = rec->Flush(); !s.ok()) spdlog::warn("operator: recording: {}", s.error().message());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }

  commands_done.store(true);
  command_thread.join();
  report.setpoints_sent = setpoints_sent.load();
  report.frame_ms_p50 = eval::Percentile(frame_ms, 0.5);
  report.frame_ms_p99 = eval::Percentile(frame_ms, 0.99);
  report.receive_ms_p50 = eval::Percentile(receive_ms, 0.5);
  report.receive_ms_p99 = eval::Percentile(receive_ms, 0.99);
  report.frame_gap_ms_p99 = eval::Percentile(frame_gap_ms, 0.99);
  report.frame_gap_ms_max = frame_gap_ms.empty() ? 0.0 : *std::max_element(frame_gap_ms.begin(), frame_gap_ms.end());
  report.receive_step_ms_p50 = eval::Percentile(receive_step_ms, 0.5);
  report.receive_step_ms_p99 = eval::Percentile(receive_step_ms, 0.99);
  report.round_trip = measured_round_trip ? round_trip.load() : 0.0;
  if (rec != nullptr) {
    PRESIGHT_TRY(rec->SetMetadata(kRecordingFrameTimesKey, nlohmann::json(frame_ms).dump()));
    PRESIGHT_TRY(rec->SetMetadata(kRecordingRoundTripKey, FormatShortest(round_trip.load())));
    PRESIGHT_TRY(rec->Flush());
  }
  return report;
}

std::string OperatorReportJson(const OperatorReport& r) {
  return nlohmann::json{{"frames", r.frames},
                        {"frame_ms_p50", r.frame_ms_p50},
                        {"frame_ms_p99", r.frame_ms_p99},
                        {"frames_missed", r.frames_missed},
                        {"frame_gap_ms_p99", r.frame_gap_ms_p99},
                        {"frame_gap_ms_max", r.frame_gap_ms_max},
                        {"receive_ms_p50", r.receive_ms_p50},
                        {"receive_ms_p99", r.receive_ms_p99},
                        {"receive_step_ms_p50", r.receive_step_ms_p50},
                        {"receive_step_ms_p99", r.receive_step_ms_p99},
                        {"images_received", r.images_received},
                        {"images_skipped", r.images_skipped},
                        {"round_trip_s", r.round_trip},
                        {"max_staleness_s", r.max_staleness},
                        {"setpoints_sent", r.setpoints_sent},
                        {"rearms", r.rearms},
                        {"deadman_stops_seen", r.deadman_stops_seen},
                        {"refusals", r.refusals}}
      .dump(2);
}

}  // namespace presight::node
