#include "presight/eval/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "presight/eval/session_script.h"
#include "presight/geometry/rotation.h"
#include "presight/image/image_io.h"
#include "presight/image/quality.h"
#include "presight/model/workcell.h"
#include "presight/model/world_timeline.h"
#include "presight/predict/baselines.h"
#include "presight/predict/predictive_display.h"
#include "presight/render/egl_context.h"
#include "presight/render/render_target.h"
#include "presight/robot/disassembly.h"
#include "presight/robot/robot_arm.h"
#include "presight/sim/renderer.h"
#include "presight/transport/link_emulator.h"
#include "presight/util/clock.h"
#include "presight/util/text.h"

namespace presight::eval {
namespace {

constexpr double kDisplayRateHz = 90.0;  // the operator's display (a head-mounted display's rate)
constexpr int kWarmFrames = 3;           // display frames drawn before each timed one (see below)

Result<MethodScore> Score(const Image& image, const Image& truth, double untextured) {
  MethodScore score;
  PRESIGHT_ASSIGN_OR_RETURN(score.psnr_db, Psnr(image, truth));
  PRESIGHT_ASSIGN_OR_RETURN(const SsimResult ssim, Ssim(image, truth));
  score.ssim = ssim.ssim;
  score.untextured_fraction = untextured;
  return score;
}

double UntexturedFraction(const Mask& valid) {
  const double total = static_cast<double>(valid.width()) * valid.height();
  return total > 0.0 ? 1.0 - static_cast<double>(valid.CountValid()) / total : 0.0;
}

struct SiteImage {
  const model::CameraSpec* spec = nullptr;  // the camera that took it (the right camera's fill the memory only)
  double time = 0.0;
  std::vector<uint8_t> jpeg;
  Rigid3 world_from_camera;
  std::optional<robot::JointVector> joints;
  std::optional<Image> decoded;
  CameraModel camera;  // of the decoded image (the site may send smaller images on a slow link)
};

struct Operator {
  double round_trip = 0.0;
  std::unique_ptr<predict::PredictiveDisplay> display;
  std::unique_ptr<transport::DelayLine<int>> link;
  std::vector<std::pair<double, int>> pending;  // (usable from t_p, site image index)
  int newest = -1;                              // the newest left image received (the baselines show it)
  double newest_right = -1.0;                   // [s] t_r of the newest right image received
  RoundTripResult result;
  std::vector<double> frame_ms;
  std::vector<double> receive_ms;
};

}  // namespace

predict::PoseErrorOptions DefaultPoseErrors() {
  predict::PoseErrorOptions options;
  options.objects = {"motor", "container", "valve_1"};
  return options;
}

const char* MethodName(Method method) {
  switch (method) {
    case Method::kD0: return "D0";
    case Method::kD1: return "D1";
    case Method::kD2: return "D2";
    case Method::kPresight: return "presight";
  }
  return "?";
}

Status SessionConfig::Validate() const {
  auto positive = [](double v, const char* name) -> Status {
    if (!std::isfinite(v) || v <= 0.0) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("session: %s must be a positive number, got %s", name, FormatShortest(v).c_str()));
    }
    return OkStatus();
  };
  PRESIGHT_TRY(positive(duration, "duration"));
  PRESIGHT_TRY(positive(image_rate, "image_rate"));
  PRESIGHT_TRY(positive(eval_rate, "eval_rate"));
  if (round_trips.empty()) return Error(ErrorCode::kInvalidArgument, "session: no round trip to evaluate");
  for (double rt : round_trips) PRESIGHT_TRY(positive(rt, "round trip"));
  if (!std::isfinite(jitter) || jitter < 0.0 || !std::isfinite(bandwidth_bps) || bandwidth_bps < 0.0) {
    return Error(ErrorCode::kInvalidArgument, "session: jitter and bandwidth must be finite and >= 0");
  }
  if (display_width < 16 || display_height < 16 || display_width > 8192 || display_height > 8192) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("session: display size %dx%d must be within 16..8192", display_width, display_height));
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("session: jpeg_quality %d must be in 1..100", jpeg_quality));
  }
  if (!std::isfinite(right_image_rate) || right_image_rate < 0.0 || right_image_rate > image_rate) {
    return Error(ErrorCode::kInvalidArgument,
                 "session: right_image_rate = " + FormatShortest(right_image_rate) + " must be in [0, image_rate] Hz");
  }
  if (!std::isfinite(survey) || survey < 0.0 || survey > 60.0) {
    return Error(ErrorCode::kInvalidArgument, "session: survey = " + FormatShortest(survey) + " must be in [0, 60] s");
  }
  if (!std::isfinite(head_motion) || head_motion < 0.0) {
    return Error(ErrorCode::kInvalidArgument, "session: head_motion must be >= 0");
  }
  if (camera_samples_per_pixel < 1 || camera_samples_per_pixel > 64 || truth_samples_per_pixel < 1 ||
      truth_samples_per_pixel > 64 || sample_frames < 0) {
    return Error(ErrorCode::kInvalidArgument,
                 "session: camera_samples_per_pixel and truth_samples_per_pixel in 1..64 and sample_frames >= 0 "
                 "required");
  }
  if (inject_pose_errors) PRESIGHT_TRY(pose_errors.Validate());
  return OkStatus();
}

namespace {

// RunSession, or with `replay` the evaluation of a recorded session.
Result<SessionResult> Evaluate(const SessionConfig& config, const ReplayInput* replay,
                               const SessionProgress& progress) {
  PRESIGHT_TRY(config.Validate());
  const Stopwatch wall;
  SessionResult result;
  result.config = config;

  PRESIGHT_ASSIGN_OR_RETURN(const model::Scene truth_scene, model::LoadSceneArgument(config.scene));
  const model::SceneState initial = truth_scene.InitialState();
  PRESIGHT_ASSIGN_OR_RETURN(SensorHead head, FindSensorHead(truth_scene, "session"));
  head.survey = config.survey;
  const model::CameraSpec* left = head.left;
  const model::CameraSpec* right = nullptr;
  for (const model::CameraSpec& c : truth_scene.cameras) {
    if (c.name == "right" && &c != left) right = &c;
  }

  // Site: the robot first, then the world over time.
  const double max_round_trip = *std::max_element(config.round_trips.begin(), config.round_trips.end());
  const double preroll =
      replay != nullptr ? replay->preroll : SessionPreroll(max_round_trip, config.image_rate, config.survey);
  const double end = preroll + config.duration;
  ProgramRun run;
  if (replay != nullptr) {
    if (replay->commanded.empty() || replay->measured.empty()) {
      return Error(ErrorCode::kInvalidArgument, "replay: the recording has no commanded or no measured joint states");
    }
    run.reference = replay->commanded;
    run.truth = replay->measured;
    run.events = replay->events;
  } else {
    PRESIGHT_ASSIGN_OR_RETURN(run, RunDisassemblyProgram(truth_scene, preroll, end + 0.1));
  }
  model::WorldTimeline truth_timeline(truth_scene);
  for (const auto& [t, q] : run.truth) PRESIGHT_TRY(truth_timeline.AddRobotState(t, q));
  for (const robot::TaskEvent& e : run.events) {
    PRESIGHT_TRY(truth_timeline.AddTaskEvent(e));
    result.events.push_back(robot::DescribeEvent(e));
  }
  auto truth_state = [&](double t) -> Result<model::SceneState> {
    PRESIGHT_ASSIGN_OR_RETURN(model::SceneState state, truth_timeline.StateAt(t));
    head.Apply(t, state);
    return state;
  };

  // Operator: the local model and a display per round trip, on one headless context.
  model::Scene local_scene = truth_scene;
  if (config.inject_pose_errors) {
    PRESIGHT_ASSIGN_OR_RETURN(predict::LocalModel local, predict::MakeLocalModel(truth_scene, config.pose_errors));
    local_scene = std::move(local.scene);
    result.pose_errors = std::move(local.errors);
  }
  PRESIGHT_ASSIGN_OR_RETURN(auto context, render::EglContext::CreateHeadless());
  PRESIGHT_TRY(context->MakeCurrent());
  result.renderer = context->info().renderer;
  std::vector<Operator> operators(config.round_trips.size());
  for (std::size_t i = 0; i < operators.size(); ++i) {
    Operator& op = operators[i];
    op.round_trip = config.round_trips[i];
    op.result.round_trip = op.round_trip;
    PRESIGHT_ASSIGN_OR_RETURN(op.display, predict::PredictiveDisplay::Create(local_scene));
    for (const auto& [t, q] : run.reference) PRESIGHT_TRY(op.display->AddCommandedJoints(t, q));
    for (const robot::TaskEvent& e : run.events) {
      // The operator's program causes the same events; objects the station does not know are skipped.
      if (local_scene.FindObject(e.object) >= 0) PRESIGHT_TRY(op.display->AddTaskEvent(e));
    }
    transport::LinkConfig link;
    link.delay_s = op.round_trip / 2.0;
    link.jitter_s = config.jitter;
    link.bandwidth_bps = config.bandwidth_bps;
    link.seed = config.seed + i;
    if (replay == nullptr) op.link = std::make_unique<transport::DelayLine<int>>(link);
  }

  const CameraModel display_camera = DisplayCamera(left->model, config.display_width, config.display_height);
  PRESIGHT_ASSIGN_OR_RETURN(auto target, render::RenderTarget::Create(config.display_width, config.display_height));
  PRESIGHT_ASSIGN_OR_RETURN(auto reprojection_target,
                            render::RenderTarget::Create(config.display_width, config.display_height));
  // The frame-time target's baseline: a full-screen textured quad of a display-size image.
  PRESIGHT_ASSIGN_OR_RETURN(auto quad, render::SceneRenderer::Create());
  {
    Image picture(config.display_width, config.display_height, PixelFormat::kRgb8);
    cv::randu(picture.mat(), 0, 255);
    PRESIGHT_TRY(quad->SetImage(picture));
  }
  std::vector<double> quad_ms;  // timed beside each frame

  // One simulator for the site's camera and the truth, so that they share the lighting cache.
  sim::RenderOptions site_options;
  site_options.seed = config.seed;
  site_options.samples_per_pixel = config.camera_samples_per_pixel;
  site_options.lighting = SessionLighting();
  sim::RenderOptions truth_options = site_options;
  truth_options.noise = false;
  truth_options.samples_per_pixel = config.truth_samples_per_pixel;
  sim::Renderer world(site_options);
  auto events_until = [&run](double t) {
    return static_cast<std::size_t>(std::count_if(run.events.begin(), run.events.end(),
                                                  [t](const robot::TaskEvent& e) { return Seconds(e.time) <= t; }));
  };

  std::vector<SiteImage> images;
  int next_image = 0;
  int next_right = 0;             // the next right camera image
  std::size_t next_replayed = 0;  // replay: the next recorded image not yet usable
  const int frame_count = std::max(1, static_cast<int>(std::floor(config.duration * config.eval_rate + 1e-9)) + 1);
  std::vector<int> sample_indices;
  for (int k = 0; k < config.sample_frames; ++k) {
    sample_indices.push_back(std::min(frame_count - 1, (k + 1) * frame_count / (config.sample_frames + 1)));
  }

  for (int frame = 0; frame < frame_count; ++frame) {
    const double t_p = preroll + frame / config.eval_rate;

    // Replay: the images that had arrived.
    std::vector<int> replayed;
    while (replay != nullptr && next_replayed < replay->images.size() &&
           replay->images[next_replayed].usable_from <= t_p + 1e-9) {
      const ReplayImage& recorded = replay->images[next_replayed++];
      SiteImage image;
      image.spec = left;
      image.time = recorded.time;
      image.jpeg = recorded.jpeg;
      image.world_from_camera = recorded.world_from_camera;
      image.joints = recorded.joints;
      replayed.push_back(static_cast<int>(images.size()));
      images.push_back(std::move(image));
    }
    // The site sends every image taken up to now.
    while (replay == nullptr) {
      const double t_r = next_image / config.image_rate;
      if (t_r > t_p + 1e-9) break;
      PRESIGHT_ASSIGN_OR_RETURN(const model::SceneState state, truth_state(t_r));
      PRESIGHT_ASSIGN_OR_RETURN(model::SceneSnapshot snapshot, truth_scene.Snapshot(state));
      snapshot.lighting_key = SessionLightingKey(t_r, state, events_until(t_r));
      world.SetOptions(site_options);
      // The left camera's image, and the right camera's when one is due (at the same instant).
      const bool right_due =
          right != nullptr && config.right_image_rate > 0.0 && next_right / config.right_image_rate <= t_r + 1e-9;
      for (const model::CameraSpec* spec : {left, right_due ? right : nullptr}) {
        if (spec == nullptr) continue;
        PRESIGHT_ASSIGN_OR_RETURN(const sim::CameraFrame shot, world.RenderCamera(snapshot, spec->name));
        SiteImage image;
        image.spec = spec;
        image.time = t_r;
        PRESIGHT_ASSIGN_OR_RETURN(image.jpeg,
                                  EncodeJpeg(shot.image, config.jpeg_quality,
                                             config.jpeg_full_chroma ? JpegChroma::kFull : JpegChroma::kSubsampled));
        image.world_from_camera = shot.world_from_camera;
        image.joints = state.robot_q;
        const int index = static_cast<int>(images.size());
        images.push_back(std::move(image));
        for (Operator& op : operators) {
          ++op.result.images_sent;
          const transport::PacketFate fate = op.link->Send(t_r, index, images[index].jpeg.size() + 200);
          if (fate.kind != transport::PacketFate::Kind::kDelivered) ++op.result.images_lost;
        }
      }
      if (right_due) ++next_right;
      ++next_image;
    }

    // Each operator takes what has arrived.
    for (Operator& op : operators) {
      std::vector<int> arrived = replayed;
      if (op.link != nullptr) {
        for (const auto& [arrival, index] : op.link->Receive(t_p - op.round_trip / 2.0)) arrived.push_back(index);
      }
      for (const int index : arrived) {
        SiteImage& image = images[index];
        // Never go back to an older image of the same camera.
        const bool from_right = image.spec == right;
        if (from_right ? image.time <= op.newest_right : op.newest >= 0 && image.time <= images[op.newest].time) {
          continue;
        }
        if (!image.decoded) {
          PRESIGHT_ASSIGN_OR_RETURN(Image decoded, DecodeJpeg(image.jpeg));
          const CameraModel& model = image.spec->model;
          image.camera = model;
          if (decoded.width() != model.width || decoded.height() != model.height) {
            const double sx = static_cast<double>(decoded.width()) / model.width;
            const double sy = static_cast<double>(decoded.height()) / model.height;
            PRESIGHT_ASSIGN_OR_RETURN(image.camera, model.Scaled(sx, sy));
          }
          image.decoded = std::move(decoded);
        }
        predict::ReceivedImage received;
        received.time = image.time;
        received.image = *image.decoded;
        received.camera = image.camera;
        received.world_from_camera = image.world_from_camera;
        received.joints = image.joints;
        const Stopwatch receive;
        PRESIGHT_ASSIGN_OR_RETURN(const predict::ReceiveResult got, op.display->Receive(received));
        render::FinishGpu();
        op.receive_ms.push_back(1e3 * receive.ElapsedSeconds());
        if (got.accuracy) op.result.accuracy.push_back(*got.accuracy);
        if (from_right) {
          op.newest_right = image.time;
        } else {
          op.newest = index;
        }
        ++op.result.images_received;
      }
    }

    // The truth from the display camera.
    PRESIGHT_ASSIGN_OR_RETURN(const model::SceneState state, truth_state(t_p));
    PRESIGHT_ASSIGN_OR_RETURN(model::SceneSnapshot snapshot, truth_scene.Snapshot(state));
    snapshot.lighting_key = SessionLightingKey(t_p, state, events_until(t_p));
    const model::PosedCamera* sensor = snapshot.FindCamera(left->name);
    PRESIGHT_CHECK(sensor != nullptr);
    model::PosedCamera view_camera = *sensor;
    view_camera.spec.model = display_camera;
    view_camera.spec.effects.noise_sigma = 0.0;
    view_camera.world_from_camera = sensor->world_from_camera * HeadOffset(t_p - preroll, config.head_motion);
    world.SetOptions(truth_options);
    PRESIGHT_ASSIGN_OR_RETURN(const sim::CameraFrame truth, world.RenderCamera(snapshot, view_camera));
    render::RenderCamera view;
    view.model = display_camera;
    view.world_from_camera = view_camera.world_from_camera;

    for (std::size_t o = 0; o < operators.size(); ++o) {
      Operator& op = operators[o];
      FrameRecord record;
      record.t_p = t_p;
      record.image_time = op.newest >= 0 ? images[op.newest].time : std::nan("");
      std::array<Image, kMethodCount> shown;
      // presight, timed to the finished frame. The display draws continuously at its rate, so the
      // kWarmFrames frames before this one were drawn 1/90 s apart (untimed here): without them the
      // timed frame would follow the simulator's work, which an operator's station does not do, with
      // its caches cold (the first frame after it costs about twice the steady one; the second, 3 ms
      // more at 1280x720). Each is finished before the next begins, as at the display's rate, where a
      // frame takes less than the 1/90 s between two: frames queued behind each other made the frame
      // after them about 0.7 ms slower at 1280x720 (docs/benchmarks.md).
      for (int k = kWarmFrames; k >= 1; --k) {
        PRESIGHT_TRY(op.display->Render(t_p - k / kDisplayRateHz, view, *target));
        render::FinishGpu();
      }
      const Stopwatch draw;
      PRESIGHT_TRY(op.display->Render(t_p, view, *target));
      record.submit_ms = 1e3 * draw.ElapsedSeconds();
      render::FinishGpu();
      record.presight_ms = 1e3 * draw.ElapsedSeconds();
      op.frame_ms.push_back(record.presight_ms);
      PRESIGHT_ASSIGN_OR_RETURN(shown[3], target->ReadColour());
      PRESIGHT_ASSIGN_OR_RETURN(const render::TextureMasks presight_masks, target->ReadTextureMasks());
      // The baseline of the frame-time target, timed as the frame is: a full-screen textured quad at the
      // display size, after kWarmFrames untimed ones, right after the frame, so that both meet the same
      // state of the caches and of the machine.
      for (int k = 0; k < kWarmFrames; ++k) {
        PRESIGHT_TRY(quad->DrawImage(*target));
        render::FinishGpu();
      }
      const Stopwatch quad_draw;
      PRESIGHT_TRY(quad->DrawImage(*target));
      render::FinishGpu();
      record.quad_ms = 1e3 * quad_draw.ElapsedSeconds();
      quad_ms.push_back(record.quad_ms);
      const Mask& presight_textured = presight_masks.textured;
      PRESIGHT_ASSIGN_OR_RETURN(record.scores[3], Score(shown[3], truth.image, UntexturedFraction(presight_textured)));
      record.scores[3].inferred_fraction =
          UntexturedFraction(presight_masks.seen) - record.scores[3].untextured_fraction;
      if (op.newest >= 0) {
        const SiteImage& newest = images[op.newest];
        PRESIGHT_ASSIGN_OR_RETURN(const predict::BaselineImage d0,
                                  predict::DelayedVideo(*newest.decoded, newest.camera, display_camera));
        PRESIGHT_ASSIGN_OR_RETURN(
            const predict::BaselineImage d1,
            predict::RotationReprojection(*newest.decoded, newest.camera, newest.world_from_camera, display_camera,
                                          view.world_from_camera));
        PRESIGHT_TRY(op.display->RenderDepthReprojection(view, *reprojection_target));
        PRESIGHT_ASSIGN_OR_RETURN(shown[2], reprojection_target->ReadColour());
        PRESIGHT_ASSIGN_OR_RETURN(const Mask d2_textured, reprojection_target->ReadTexturedMask());
        shown[0] = d0.image;
        shown[1] = d1.image;
        PRESIGHT_ASSIGN_OR_RETURN(record.scores[0], Score(shown[0], truth.image, UntexturedFraction(d0.valid)));
        PRESIGHT_ASSIGN_OR_RETURN(record.scores[1], Score(shown[1], truth.image, UntexturedFraction(d1.valid)));
        PRESIGHT_ASSIGN_OR_RETURN(record.scores[2], Score(shown[2], truth.image, UntexturedFraction(d2_textured)));
      } else {
        // Nothing received yet: every baseline shows black.
        for (int m = 0; m < 3; ++m) {
          shown[m] = Image(config.display_width, config.display_height, PixelFormat::kRgb8);
          shown[m].mat().setTo(0);
          PRESIGHT_ASSIGN_OR_RETURN(record.scores[m], Score(shown[m], truth.image, 1.0));
        }
      }
      if (o == 0 && std::find(sample_indices.begin(), sample_indices.end(), frame) != sample_indices.end()) {
        SampleFrame sample;
        sample.t_p = t_p;
        sample.truth = truth.image;
        sample.methods = shown;
        sample.presight_textured = presight_textured;
        sample.presight_seen = presight_masks.seen;
        result.samples.push_back(std::move(sample));
      }
      op.result.frames.push_back(record);
    }
    if (progress) progress(frame + 1, frame_count);
  }

  // Means and frame times.
  for (Operator& op : operators) {
    for (int m = 0; m < kMethodCount; ++m) {
      MethodScore mean;
      int finite = 0;
      double psnr_sum = 0.0;
      for (const FrameRecord& f : op.result.frames) {
        const MethodScore& s = f.scores[m];
        if (std::isfinite(s.psnr_db)) {
          psnr_sum += s.psnr_db;
          ++finite;
        }
        mean.ssim += s.ssim;
        mean.untextured_fraction += s.untextured_fraction;
        mean.inferred_fraction += s.inferred_fraction;
      }
      const double n = static_cast<double>(std::max<std::size_t>(op.result.frames.size(), 1));
      mean.psnr_db = finite > 0 ? psnr_sum / finite : 0.0;
      mean.ssim /= n;
      mean.untextured_fraction /= n;
      mean.inferred_fraction /= n;
      op.result.mean[m] = mean;
    }
    if (replay != nullptr && !replay->frame_ms.empty()) op.frame_ms = replay->frame_ms;
    if (replay != nullptr) {
      op.result.images_sent = std::max(replay->images_sent, op.result.images_received);
      op.result.images_lost = op.result.images_sent - op.result.images_received;
    }
    op.result.frame_ms_p50 = Percentile(op.frame_ms, 0.5);
    op.result.frame_ms_p99 = Percentile(op.frame_ms, 0.99);
    op.result.receive_ms_p50 = Percentile(op.receive_ms, 0.5);
    op.result.receive_ms_p99 = Percentile(op.receive_ms, 0.99);
    result.round_trips.push_back(std::move(op.result));
  }

  // The same quad drawn 30 times in a row after the session (the first 5 untimed).
  {
    std::vector<double> ms;
    for (int i = 0; i < 30; ++i) {
      const Stopwatch draw;
      PRESIGHT_TRY(quad->DrawImage(*target));
      render::FinishGpu();
      if (i >= 5) ms.push_back(1e3 * draw.ElapsedSeconds());
    }
    result.quad_alone_ms_p50 = Percentile(ms, 0.5);
  }
  result.quad_ms_p50 = Percentile(quad_ms, 0.5);
  result.wall_seconds = wall.ElapsedSeconds();
  return result;
}

}  // namespace

Result<SessionResult> RunSession(const SessionConfig& config, const SessionProgress& progress) {
  return Evaluate(config, nullptr, progress);
}

Result<SessionResult> EvaluateReplay(const ReplayInput& input, const SessionProgress& progress) {
  if (input.config.round_trips.size() != 1) {
    return Error(ErrorCode::kInvalidArgument, "replay: exactly one round trip (the measured one) is evaluated");
  }
  return Evaluate(input.config, &input, progress);
}

}  // namespace presight::eval
