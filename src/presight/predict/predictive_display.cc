#include "presight/predict/predictive_display.h"

#include <algorithm>
#include <cmath>

#include "presight/predict/baselines.h"
#include "presight/util/text.h"

namespace presight::predict {

Status DisplayOptions::Validate() const {
  PRESIGHT_TRY(projective.Validate());
  PRESIGHT_TRY(memory.Validate());
  if (!std::isfinite(lighting_change_fraction) || lighting_change_fraction <= 0.0 || lighting_change_fraction > 1.0) {
    return Error(ErrorCode::kInvalidArgument, "display: lighting_change_fraction must be in (0, 1]");
  }
  return OkStatus();
}

PredictiveDisplay::PredictiveDisplay(std::unique_ptr<model::Scene> scene, const DisplayOptions& options)
    : scene_(std::move(scene)),
      options_(options),
      timeline_(*scene_),
      memory_(options.memory),
      monitor_(options.monitor) {}

PredictiveDisplay::~PredictiveDisplay() = default;

Result<std::unique_ptr<PredictiveDisplay>> PredictiveDisplay::Create(const model::Scene& local_model,
                                                                     const DisplayOptions& options) {
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_TRY(local_model.Validate());
  std::unique_ptr<PredictiveDisplay> display(
      new PredictiveDisplay(std::make_unique<model::Scene>(local_model), options));
  PRESIGHT_ASSIGN_OR_RETURN(display->renderer_, render::SceneRenderer::Create());
  PRESIGHT_ASSIGN_OR_RETURN(display->reprojection_renderer_, render::SceneRenderer::Create());
  return display;
}

Status PredictiveDisplay::AddCommandedJoints(double time, const robot::JointVector& q) {
  return timeline_.AddRobotState(time, q);
}

Status PredictiveDisplay::AddMeasuredJoints(double time, const robot::JointVector& q) {
  return measured_.Add(time, q);
}

Status PredictiveDisplay::AddTaskEvent(const robot::TaskEvent& event) {
  return timeline_.AddTaskEvent(event);
}

Result<model::SceneSnapshot> PredictiveDisplay::SnapshotAt(double time, bool measured_arm) const {
  PRESIGHT_ASSIGN_OR_RETURN(model::SceneState state, timeline_.StateAt(time));
  if (measured_arm && !measured_.empty() && time >= measured_.first_time() && time <= measured_.last_time()) {
    state.robot_q = *measured_.At(time);
  }
  return scene_->Snapshot(state);
}

Result<ReceiveResult> PredictiveDisplay::Receive(const ReceivedImage& image) {
  if (image.image.format() != PixelFormat::kRgb8 || image.image.width() != image.camera.width ||
      image.image.height() != image.camera.height) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("display: a received image must be rgb8 of its camera's size %s, got %s %s",
                              SizeText(image.camera.width, image.camera.height).c_str(),
                              std::string(PixelFormatName(image.image.format())).c_str(),
                              SizeText(image.image.width(), image.image.height()).c_str()));
  }
  PRESIGHT_TRY(image.camera.Validate());
  if (image.joints) PRESIGHT_TRY(measured_.Add(image.time, *image.joints));
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot at_capture, SnapshotAt(image.time, /*measured_arm=*/true));

  // The rasterizer draws pinhole images: compare in the undistorted source camera.
  render::RenderCamera source_view;
  source_view.model = render::UndistortedCamera(image.camera);
  source_view.world_from_camera = image.world_from_camera;
  if (!source_target_ || source_target_->width() != image.camera.width ||
      source_target_->height() != image.camera.height) {
    PRESIGHT_ASSIGN_OR_RETURN(source_target_, render::RenderTarget::Create(image.camera.width, image.camera.height));
  }

  ReceiveResult result;
  const bool predict_first = options_.monitor_enabled && !memory_.keyframes().empty();
  if (predict_first) {
    PRESIGHT_TRY(memory_.Upload(*renderer_));
    render::ProjectiveOptions projective = options_.projective;
    projective.fill_untextured_with_model = false;
    PRESIGHT_TRY(renderer_->DrawProjective(at_capture, source_view, projective, *source_target_));
  } else {
    PRESIGHT_TRY(renderer_->DrawModel(at_capture, source_view, options_.projective.draw, *source_target_));
  }
  PRESIGHT_ASSIGN_OR_RETURN(const Image part_ids, source_target_->ReadPartIds());

  Keyframe keyframe;
  keyframe.time = image.time;
  keyframe.source.image = image.image;
  keyframe.source.camera = image.camera;
  keyframe.source.world_from_camera = image.world_from_camera;
  keyframe.snapshot = at_capture;
  {
    const cv::Mat ids = part_ids.mat();
    for (int y = 0; y < ids.rows; ++y) {
      const int32_t* row = ids.ptr<int32_t>(y);
      for (int x = 0; x < ids.cols; ++x) {
        if (row[x] != 0) ++keyframe.part_pixels[row[x]];
      }
    }
  }

  if (predict_first) {
    PRESIGHT_ASSIGN_OR_RETURN(const Image prediction, source_target_->ReadColour());
    PRESIGHT_ASSIGN_OR_RETURN(Mask valid, source_target_->ReadTexturedMask());
    PRESIGHT_ASSIGN_OR_RETURN(const BaselineImage real, DelayedVideo(image.image, image.camera, source_view.model));
    cv::Mat both;
    cv::bitwise_and(valid.mat(), real.valid.mat(), both);
    Mask scored(both);
    if (scored.CountValid() > 0) {
      PRESIGHT_ASSIGN_OR_RETURN(AccuracyReport report,
                                monitor_.Observe(image.time, prediction, real.image, part_ids, &scored));
      int judged = 0;
      for (const SurfaceAccuracy& s : report.surfaces) judged += s.pixel_count >= options_.monitor.min_pixels;
      if (judged > 0 &&
          static_cast<double>(report.newly_changed.size()) >= options_.lighting_change_fraction * judged &&
          report.newly_changed.size() >= 2) {
        memory_.ForgetOlder();
        result.forgot_older = true;
      } else if (!report.newly_changed.empty()) {
        memory_.Invalidate(report.newly_changed);
      }
      for (int part : report.newly_changed) monitor_.Reset(part);
      result.accuracy = std::move(report);
    }
  }

  PRESIGHT_TRY(memory_.Add(std::move(keyframe)));
  PRESIGHT_TRY(memory_.Upload(*renderer_));
  render::SourceImage newest = memory_.keyframes().front().source;
  newest.weight = 1.0;
  PRESIGHT_TRY(reprojection_renderer_->SetSource(0, newest, at_capture));
  newest_snapshot_ = at_capture;
  result.keyframes = static_cast<int>(memory_.keyframes().size());
  return result;
}

Status PredictiveDisplay::Render(double t_p, const render::RenderCamera& view, render::RenderTarget& target) {
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot now, SnapshotAt(t_p, /*measured_arm=*/false));
  return renderer_->DrawProjective(now, view, options_.projective, target);
}

Status PredictiveDisplay::RenderStereo(double t_p, const Rigid3& world_from_head, const CameraModel& eye, double ipd,
                                       render::RenderTarget& left, render::RenderTarget& right) {
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot now, SnapshotAt(t_p, /*measured_arm=*/false));
  for (int side = 0; side < 2; ++side) {
    render::RenderCamera camera;
    camera.model = eye;
    camera.world_from_camera =
        world_from_head * Rigid3::Translation(Eigen::Vector3d((side == 0 ? -0.5 : 0.5) * ipd, 0.0, 0.0));
    PRESIGHT_TRY(renderer_->DrawProjective(now, camera, options_.projective, side == 0 ? left : right));
  }
  return OkStatus();
}

Status PredictiveDisplay::RenderDepthReprojection(const render::RenderCamera& view, render::RenderTarget& target) {
  if (!newest_snapshot_) return Error(ErrorCode::kUnavailable, "display: no image received yet");
  render::ProjectiveOptions projective = options_.projective;
  projective.fill_untextured_with_model = false;
  projective.untextured_part_ids.clear();
  return reprojection_renderer_->DrawProjective(*newest_snapshot_, view, projective, target);
}

}  // namespace presight::predict
