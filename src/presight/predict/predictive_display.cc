#include "presight/predict/predictive_display.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <string>

#include "presight/predict/baselines.h"
#include "presight/util/text.h"

namespace presight::predict {

Status AtlasMemoryOptions::Validate() const {
  if (layout.max_size < 16 || layout.gutter < 1 || !(layout.max_edge > 0.0)) {
    return Error(ErrorCode::kInvalidArgument, "display: atlas layout needs max_size >= 16, gutter >= 1, max_edge > 0");
  }
  if (!std::isfinite(texels_per_pixel) || texels_per_pixel <= 0.0 || !std::isfinite(min_distance) ||
      min_distance <= 0.0) {
    return Error(ErrorCode::kInvalidArgument, "display: atlas texels_per_pixel and min_distance must be > 0");
  }
  if (!(outside_factor >= 1.0) || !std::isfinite(outside_factor) || !(outside_margin_deg >= 0.0) ||
      !(outside_margin_deg <= 60.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "display: atlas outside_factor must be finite and >= 1, outside_margin_deg in [0, 60]");
  }
  render::AtlasBakeOptions bake;
  bake.older_weight = older_weight;
  bake.occluder_margin = occluder_margin;
  bake.infer_radius = infer_radius;
  return bake.Validate();
}

Status DisplayOptions::Validate() const {
  PRESIGHT_TRY(projective.Validate());
  PRESIGHT_TRY(atlas.Validate());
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

namespace {

// Every part the scene can show (the initial snapshot, with the arm, and the parts hidden at first),
// with a texel size per chart that matches the nearest camera's resolution there.
Result<photometry::TextureAtlas> LayOutAtlas(const model::Scene& scene, const model::SceneSnapshot& initial,
                                             const AtlasMemoryOptions& options) {
  struct View {
    Rigid3 camera_from_world;
    Eigen::Vector3d centre;
    double fx = 1.0;
    double tan_x = 1.0, tan_y = 1.0;  // half field of view, widened by outside_margin_deg
  };
  std::vector<View> views;
  for (const model::PosedCamera& camera : initial.cameras) {
    const CameraModel& m = camera.spec.model;
    const double margin = options.outside_margin_deg * M_PI / 180.0;
    View v;
    v.camera_from_world = camera.world_from_camera.Inverse();
    v.centre = camera.world_from_camera.translation();
    v.fx = m.fx;
    v.tan_x = std::tan(std::min(1.5, std::atan(std::max(m.cx + 1.0, m.width - m.cx) / m.fx) + margin));
    v.tan_y = std::tan(std::min(1.5, std::atan(std::max(m.cy + 1.0, m.height - m.cy) / m.fy) + margin));
    views.push_back(v);
  }
  std::vector<photometry::AtlasPart> parts;
  std::set<int> ids;
  auto add = [&](int part_id, const std::shared_ptr<const model::TriangleMesh>& mesh, const Rigid3& world_from_part) {
    photometry::AtlasPart part;
    part.part_id = part_id;
    part.mesh = mesh;
    if (views.empty()) {
      part.texel_size = 0.005;
    } else {
      part.texel_size_at = [&views, &options, world_from_part](const Eigen::Vector3d& point_in_part) {
        const Eigen::Vector3d p = world_from_part * point_in_part;
        double best = std::numeric_limits<double>::infinity();
        for (const View& v : views) {
          // The distance to the point (the room around the cameras is not at distance 0); surfaces outside
          // the camera's view are seen only when the head turns: coarser texels there.
          const double distance = std::max(options.min_distance, (p - v.centre).norm());
          const Eigen::Vector3d q = v.camera_from_world * p;
          const bool outside = q.z() <= 0.0 || std::abs(q.x()) > v.tan_x * q.z() || std::abs(q.y()) > v.tan_y * q.z();
          best =
              std::min(best, (outside ? options.outside_factor : 1.0) * distance / (v.fx * options.texels_per_pixel));
        }
        return best;
      };
    }
    parts.push_back(std::move(part));
  };
  for (const model::PosedPart& part : initial.parts) {
    if (part.mesh == nullptr || part.mesh->triangles.empty() || !ids.insert(part.part_id).second) continue;
    add(part.part_id, part.mesh, part.world_from_part);
  }
  for (const model::SceneObject& object : scene.objects) {
    for (const model::Part& part : object.parts) {
      if (part.mesh == nullptr || part.mesh->triangles.empty() || !ids.insert(part.part_id).second) continue;
      add(part.part_id, part.mesh, Rigid3());
    }
  }
  if (parts.empty()) return Error(ErrorCode::kInvalidArgument, "display: the model has no surface to texture");
  return photometry::BuildTextureAtlas(parts, options.layout);
}

}  // namespace

render::AtlasBakeOptions PredictiveDisplay::BakeOptions() const {
  render::AtlasBakeOptions bake;
  bake.depth_tolerance = options_.projective.depth_tolerance;
  bake.depth_tolerance_relative = options_.projective.depth_tolerance_relative;
  bake.min_cos_angle = options_.projective.min_cos_angle;
  bake.untextured_part_ids = options_.projective.untextured_part_ids;
  bake.older_weight = options_.atlas.older_weight;
  bake.occluder_margin = options_.atlas.occluder_margin;
  bake.sharp_lookup = options_.atlas.sharp_bake;
  bake.infer_radius = options_.atlas.infer_radius;
  return bake;
}

Status PredictiveDisplay::DrawWith(Texturing texturing, const model::SceneSnapshot& snapshot,
                                   const render::RenderCamera& view, const render::ProjectiveOptions& projective,
                                   render::RenderTarget& target) {
  if (texturing == Texturing::kAtlas) {
    if (!atlas_) {
      return Error(ErrorCode::kUnavailable,
                   "predictive display: no texture-space memory (texturing is projective; set keep_both_memories)");
    }
    return atlas_->Draw(snapshot, view, projective.draw, projective.fill_untextured_with_model, target);
  }
  PRESIGHT_TRY(memory_.Upload(*renderer_));
  return renderer_->DrawProjective(snapshot, view, projective, target);
}

namespace {

// The texturing named by PRESIGHT_TEXTURING ("atlas" or "projective"), or `fallback` when it is unset.
Result<Texturing> TexturingFromEnvironment(Texturing fallback) {
  const char* value = std::getenv("PRESIGHT_TEXTURING");
  if (value == nullptr || *value == '\0') return fallback;
  const std::string text(value);
  if (text == "atlas") return Texturing::kAtlas;
  if (text == "projective") return Texturing::kProjective;
  return Error(ErrorCode::kInvalidArgument,
               "display: PRESIGHT_TEXTURING must be 'atlas' or 'projective', not '" + text + "'");
}

}  // namespace

Result<std::unique_ptr<PredictiveDisplay>> PredictiveDisplay::Create(const model::Scene& local_model,
                                                                     const DisplayOptions& requested) {
  DisplayOptions options = requested;
  PRESIGHT_ASSIGN_OR_RETURN(options.texturing, TexturingFromEnvironment(requested.texturing));
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_TRY(local_model.Validate());
  std::unique_ptr<PredictiveDisplay> display(
      new PredictiveDisplay(std::make_unique<model::Scene>(local_model), options));
  PRESIGHT_ASSIGN_OR_RETURN(display->renderer_, render::SceneRenderer::Create());
  PRESIGHT_ASSIGN_OR_RETURN(display->reprojection_renderer_, render::SceneRenderer::Create());
  const model::Scene& scene = *display->scene_;
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot initial, scene.Snapshot(scene.InitialState()));
  if (options.texturing == Texturing::kAtlas || options.keep_both_memories) {
    PRESIGHT_ASSIGN_OR_RETURN(photometry::TextureAtlas layout, LayOutAtlas(scene, initial, options.atlas));
    render::AtlasRelighting relighting;
    relighting.enabled = options.atlas.relight_moved_parts;
    if (!scene.cameras.empty()) relighting.gamma = scene.cameras.front().effects.gamma;
    PRESIGHT_ASSIGN_OR_RETURN(display->atlas_, render::AtlasRenderer::Create(std::move(layout), initial,
                                                                             options.projective.draw, relighting));
  }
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

namespace {
// Grey levels below which a surface's model colour is too dark to calibrate against.
constexpr double kMinModelGrey = 12.0;
}  // namespace

void PredictiveDisplay::CalibrateModelColours(const Image& prediction, const Image& real, const Mask& real_valid,
                                              const Mask& textured, const Image& part_ids) {
  // Per part, the sums of the real and the predicted colours over the pixels the prediction could not
  // texture (it shows the model's colour there, times the gain so far).
  struct Sums {
    Eigen::Vector3d real = Eigen::Vector3d::Zero();
    Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
    int64_t count = 0;
  };
  std::map<int, Sums> sums;
  const cv::Mat p = prediction.mat(), r = real.mat(), ids = part_ids.mat();
  for (int y = 0; y < ids.rows; ++y) {
    const int32_t* id = ids.ptr<int32_t>(y);
    const cv::Vec3b* pr = p.ptr<cv::Vec3b>(y);
    const cv::Vec3b* re = r.ptr<cv::Vec3b>(y);
    for (int x = 0; x < ids.cols; ++x) {
      if (id[x] == 0 || textured.IsValid(x, y) || !real_valid.IsValid(x, y)) continue;
      Sums& part = sums[id[x]];
      part.real += Eigen::Vector3d(re[x][0], re[x][1], re[x][2]);
      part.predicted += Eigen::Vector3d(pr[x][0], pr[x][1], pr[x][2]);
      ++part.count;
    }
  }
  auto ratio = [](const Eigen::Vector3d& real_sum, const Eigen::Vector3d& predicted_sum) {
    Eigen::Vector3f quotient;
    for (int c = 0; c < 3; ++c) {
      quotient[c] = static_cast<float>(std::clamp((real_sum[c] + 1.0) / (predicted_sum[c] + 1.0), 0.25, 4.0));
    }
    return quotient;
  };
  Eigen::Vector3d all_real = Eigen::Vector3d::Zero(), all_predicted = Eigen::Vector3d::Zero();
  for (const auto& [part, s] : sums) {
    if (s.count < options_.monitor.min_pixels) continue;
    const Eigen::Vector3f before = atlas_->AppliedFillGain(part);
    // The model's own colour there (without the gain it was drawn with).
    const Eigen::Vector3d model = s.predicted.cwiseQuotient(before.cast<double>());
    // A ratio to a model colour near black says nothing (and what the image shows there may be an
    // object the model does not hold).
    if ((model / static_cast<double>(s.count)).minCoeff() < kMinModelGrey) continue;
    atlas_->SetFillGain(part, before.cwiseProduct(ratio(s.real, s.predicted)).cwiseMax(0.25f).cwiseMin(4.0f));
    // For the parts never seen: the model's colours against the real ones over everything seen here.
    all_real += s.real;
    all_predicted += model;
  }
  if (all_predicted.minCoeff() > 0.0) atlas_->SetDefaultFillGain(ratio(all_real, all_predicted));
}

Result<ReceiveResult> PredictiveDisplay::Receive(const ReceivedImage& image) {
  PRESIGHT_ASSIGN_OR_RETURN(ReceiveResult result, BeginReceive(image));
  if (atlas_) atlas_->FinishBake();
  return result;
}

void PredictiveDisplay::ContinueReceive(int64_t texels) {
  if (atlas_) atlas_->ContinueBake(texels);
}

bool PredictiveDisplay::receiving() const {
  return atlas_ && atlas_->bake_pending();
}

Status PredictiveDisplay::WarmUp(const CameraModel& camera, const Rigid3& world_from_camera) {
  PRESIGHT_TRY(camera.Validate());
  if (atlas_) atlas_->FinishBake();
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot snapshot, scene_->Snapshot(scene_->InitialState()));
  render::RenderCamera source_view;
  source_view.model = render::UndistortedCamera(camera);
  source_view.world_from_camera = world_from_camera;
  if (!source_target_ || source_target_->width() != camera.width || source_target_->height() != camera.height) {
    PRESIGHT_ASSIGN_OR_RETURN(source_target_, render::RenderTarget::Create(camera.width, camera.height));
  }
  // As Receive draws the first image (nothing to predict it from) and the later ones.
  render::DrawOptions draw = options_.projective.draw;
  draw.write_depth = true;
  draw.write_ids = true;
  PRESIGHT_TRY(renderer_->DrawModel(snapshot, source_view, draw, *source_target_));
  if (!atlas_ || options_.texturing != Texturing::kAtlas) return OkStatus();
  render::ProjectiveOptions projective = options_.projective;
  projective.fill_untextured_with_model = options_.monitor_enabled && options_.calibrate_model_colours;
  projective.draw.write_depth = true;
  projective.draw.write_ids = true;
  PRESIGHT_TRY(DrawWith(options_.texturing, snapshot, source_view, projective, *source_target_));
  // Every pixel masked out: the bake discards every texel, and the resolve and the inference give each
  // texel again what the accumulation, unchanged, gives it.
  render::SourceImage nothing;
  nothing.image = Image(camera.width, camera.height, PixelFormat::kRgb8);
  nothing.valid = Mask(camera.width, camera.height, false);
  nothing.camera = camera;
  nothing.world_from_camera = world_from_camera;
  return atlas_->Bake(nothing, snapshot, BakeOptions());
}

Result<ReceiveResult> PredictiveDisplay::BeginReceive(const ReceivedImage& image) {
  // The prediction below is drawn from the memory as the last image left it.
  if (atlas_) atlas_->FinishBake();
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
  // With the calibration, untextured pixels of the prediction show the model's colour (times its gain).
  const bool calibrate =
      predict_first && atlas_ && options_.texturing == Texturing::kAtlas && options_.calibrate_model_colours;
  if (predict_first) {
    render::ProjectiveOptions projective = options_.projective;
    projective.fill_untextured_with_model = calibrate;
    projective.draw.write_depth = true;
    projective.draw.write_ids = true;
    PRESIGHT_TRY(DrawWith(options_.texturing, at_capture, source_view, projective, *source_target_));
  } else {
    render::DrawOptions draw = options_.projective.draw;
    draw.write_depth = true;
    draw.write_ids = true;
    PRESIGHT_TRY(renderer_->DrawModel(at_capture, source_view, draw, *source_target_));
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
    PRESIGHT_ASSIGN_OR_RETURN(const render::TextureMasks masks, source_target_->ReadTextureMasks());
    const Mask& textured = masks.textured;
    const Mask& seen = masks.seen;
    PRESIGHT_ASSIGN_OR_RETURN(const BaselineImage real, DelayedVideo(image.image, image.camera, source_view.model));
    // The gains are for the pixels that show the model's colour; the monitor judges what the images
    // showed (an inferred pixel is a guess about a surface no camera saw, not a memory that went stale).
    if (calibrate) CalibrateModelColours(prediction, real.image, real.valid, textured, part_ids);
    cv::Mat both;
    cv::bitwise_and(seen.mat(), real.valid.mat(), both);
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
        if (atlas_) atlas_->ForgetAll();
        result.forgot_older = true;
      } else if (!report.newly_changed.empty()) {
        memory_.Invalidate(report.newly_changed);
        if (atlas_) atlas_->Forget(report.newly_changed);
      }
      for (int part : report.newly_changed) monitor_.Reset(part);
      result.accuracy = std::move(report);
    }
  }

  render::SourceImage source = keyframe.source;
  PRESIGHT_TRY(memory_.Add(std::move(keyframe)));
  if (options_.texturing == Texturing::kProjective || options_.keep_both_memories) {
    PRESIGHT_TRY(memory_.Upload(*renderer_));
  }
  if (atlas_) PRESIGHT_TRY(atlas_->BeginBake(source, at_capture, BakeOptions()));
  render::SourceImage newest = memory_.keyframes().front().source;
  newest.weight = 1.0;
  PRESIGHT_TRY(reprojection_renderer_->SetSource(0, newest, at_capture));
  newest_snapshot_ = at_capture;
  result.keyframes = static_cast<int>(memory_.keyframes().size());
  return result;
}

Status PredictiveDisplay::Render(double t_p, const render::RenderCamera& view, render::RenderTarget& target) {
  return RenderWith(options_.texturing, t_p, view, target);
}

Status PredictiveDisplay::RenderWith(Texturing texturing, double t_p, const render::RenderCamera& view,
                                     render::RenderTarget& target) {
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot now, SnapshotAt(t_p, /*measured_arm=*/false));
  return DrawWith(texturing, now, view, options_.projective, target);
}

Status PredictiveDisplay::RenderStereo(double t_p, const Rigid3& world_from_head, const CameraModel& eye, double ipd,
                                       render::RenderTarget& left, render::RenderTarget& right) {
  PRESIGHT_ASSIGN_OR_RETURN(const model::SceneSnapshot now, SnapshotAt(t_p, /*measured_arm=*/false));
  for (int side = 0; side < 2; ++side) {
    render::RenderCamera camera;
    camera.model = eye;
    camera.world_from_camera =
        world_from_head * Rigid3::Translation(Eigen::Vector3d((side == 0 ? -0.5 : 0.5) * ipd, 0.0, 0.0));
    PRESIGHT_TRY(DrawWith(options_.texturing, now, camera, options_.projective, side == 0 ? left : right));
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
