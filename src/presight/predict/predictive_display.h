// PredictiveDisplay: what the operator sees, at display rate and with no delay (seed 000 §2 and §4).
//
// Times are site times [s]. The display predicts the instant t_p at which the operator's current
// commands take effect at the site; a received image was taken at t_r <= t_p - round trip.
//   State at t_p: the local model (local_model.h) with the arm at the commanded joint angles
//     (AddCommandedJoints: the trajectory the operator sent, at the site times it takes effect) and the
//     task events the operator's program causes (AddTaskEvent) - never the late measurements.
//   State at t_r: the same, but the arm at the measured joint angles where the site reported them
//     (AddMeasuredJoints, or the joint state that came with the image).
//   Receive(image): first the accuracy monitor compares the prediction for t_r, drawn from the real
//     camera's pose, with the real (undistorted) image (accuracy_monitor.h); surfaces it flags lose
//     their older texture; then the image becomes the newest keyframe of the texture memory
//     (texture_memory.h), with the part coverage of the model at t_r seen from the source camera.
//     With the texture-space memory (Texturing::kAtlas, the default) the image is also baked once into
//     the atlas of the model (render/atlas_renderer.h): every surface point it saw at t_r, in its part's
//     frame, blended into what earlier images left there (the newest dominates).
//   Render(t_p, view): the model at t_p drawn from the display camera. kAtlas: one textured draw of the
//     model with the atlas, so surfaces keep the texture of every image that ever saw them and moving
//     parts (the arm) carry theirs. kProjective: each surface textured from the keyframes by projective
//     texture mapping with visibility at each keyframe's t_r (render/scene_renderer.h). Either way a
//     surface hidden at t_r takes no texture from its occluder; the arm's pixels in a delayed image
//     texture only the arm's model at t_r (so they do not smear onto the background), and the arm is
//     drawn at t_p, carrying its texture.
//   RenderStereo: the same for two eyes of a head-mounted display.
//   RenderDepthReprojection: baseline D2 (baselines.h) - the newest image reprojected onto the model
//     frozen at its t_r, with no motion and no memory.
// A GL context must be current on the calling thread for every call, including the destructor.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/model/scene.h"
#include "presight/model/world_timeline.h"
#include "presight/photometry/texture_atlas.h"
#include "presight/predict/accuracy_monitor.h"
#include "presight/predict/joint_history.h"
#include "presight/predict/texture_memory.h"
#include "presight/render/atlas_renderer.h"
#include "presight/render/render_camera.h"
#include "presight/render/render_target.h"
#include "presight/render/scene_renderer.h"
#include "presight/robot/task_event.h"
#include "presight/util/status.h"

namespace presight::predict {

struct ReceivedImage {
  double time = 0.0;                         // t_r, site time [s]
  Image image;                               // kRgb8, decoded
  CameraModel camera;                        // the calibrated camera, with its distortion
  Rigid3 world_from_camera;                  // its pose at t_r (reported by the site)
  std::optional<robot::JointVector> joints;  // the arm's measured joint angles at t_r
};

// How Render textures the model.
enum class Texturing {
  kAtlas,       // the texture-space memory: one atlas lookup per pixel
  kProjective,  // projective texture mapping from up to four keyframes per pixel
};

// The texture-space memory. Its visibility tolerances, grazing limit, untextured parts, outputs and
// fill of untextured pixels are those of DisplayOptions::projective, which mean the same there.
struct AtlasMemoryOptions {
  // Atlas size limit, gutters, triangle splitting. Triangles are split only beyond 2 m (not 0.5): llvmpipe
  // shades whole 4x4 pixel blocks along every triangle edge, so fewer, larger triangles make a cheaper
  // frame, and with fewer charts (and their gutters) the work cell's atlas fits with finer texels.
  photometry::AtlasOptions layout{.max_edge = 2.0};
  // Texel size of each chart (photometry::AtlasPart::texel_size_at): the distance of its centroid from
  // the nearest camera of the scene (at least min_distance) over (that camera's fx times
  // texels_per_pixel), outside_factor times that where the point lies outside the camera's field of view
  // widened by outside_margin_deg on each side (seen only when the head turns), all scaled up together
  // when the atlas is full (TextureAtlas::scale).
  double texels_per_pixel = 1.0;
  double min_distance = 1.0;  // [m] (the sensor head's own parts and the arm near it: no finer)
  double outside_factor = 4.0;
  double outside_margin_deg = 10.0;
  // render::AtlasBakeOptions::older_weight: each texel averages the images that saw it, weighted by
  // resolution and viewing angle, over about the last ten of them (less noise and fewer JPEG artefacts
  // than the newest image alone; a changed surface is caught by the accuracy monitor, see below).
  double older_weight = 0.9;
  int occluder_margin = 1;  // render::AtlasBakeOptions::occluder_margin
  // Carry the texels of moved parts (the arm, a carried tool) to the lighting of where they are now
  // (render::AtlasRelighting, from the local model's lamps; the cameras' gamma from its first camera).
  bool relight_moved_parts = true;
  bool sharp_bake = true;  // render::AtlasBakeOptions::sharp_lookup
  // render::AtlasBakeOptions::infer_radius: a surface point no camera saw, next to ones seen on the
  // same face, shows their colour (reported as inferred, kept out of the accuracy monitor's scores).
  int infer_radius = 16;

  Status Validate() const;
};

// The default options of the display's frames: colour only.
inline render::ProjectiveOptions ScreenProjectiveOptions() {
  render::ProjectiveOptions options;
  options.draw.write_depth = false;
  options.draw.write_ids = false;
  return options;
}

struct DisplayOptions {
  // The texture-space memory is the default: in the closed-loop harness it scores above the projective
  // keyframes (PSNR and SSIM) at a cheaper frame (docs/benchmarks.md).
  Texturing texturing = Texturing::kAtlas;
  // Keep (and feed) both memories, so RenderWith can draw either (comparisons in one process). Without
  // it, only the chosen one is built.
  bool keep_both_memories = false;
  AtlasMemoryOptions atlas;
  // The frames drawn by Render and RenderStereo (and D2) write colour only, what a screen shows: the
  // target's colour alpha still tells the textured pixels (render::RenderTarget::ReadTexturedMask).
  // Depth, weight and ids on request (draw.write_depth, draw.write_ids); the monitor's prediction of an
  // arriving image writes them all whatever these say.
  render::ProjectiveOptions projective = ScreenProjectiveOptions();
  TextureMemoryOptions memory;
  AccuracyMonitorOptions monitor;
  bool monitor_enabled = true;
  // When the monitor flags at least this fraction of the judged surfaces at once, the light changed:
  // every older keyframe is forgotten.
  double lighting_change_fraction = 0.5;
  // Texture-space memory: calibrate the model's own colours against the real images. Where the
  // prediction of an arriving image showed a surface no image had seen yet (the model's colour), the
  // image shows what it really looks like; per part, the ratio of the two (and over all parts, for parts
  // never seen) scales the model's colour of the texels still unseen (render::AtlasRenderer::SetFillGain).
  bool calibrate_model_colours = true;

  Status Validate() const;
};

struct ReceiveResult {
  std::optional<AccuracyReport> accuracy;  // absent for the first image (nothing to predict from yet)
  int keyframes = 0;                       // held after this image
  bool forgot_older = false;               // a lighting change was detected
};

class PredictiveDisplay {
 public:
  // The environment variable PRESIGHT_TEXTURING=atlas|projective, when set, overrides options.texturing
  // (to run a harness that uses the default options with either path). Errors: invalid options, an
  // invalid model, another value of PRESIGHT_TEXTURING (kInvalidArgument), the driver's (kInternal).
  static Result<std::unique_ptr<PredictiveDisplay>> Create(const model::Scene& local_model,
                                                           const DisplayOptions& options = {});
  ~PredictiveDisplay();

  const model::Scene& scene() const { return *scene_; }

  Status AddCommandedJoints(double time, const robot::JointVector& q);
  Status AddMeasuredJoints(double time, const robot::JointVector& q);
  // Events naming an object the local model does not hold are refused (kInvalidArgument).
  Status AddTaskEvent(const robot::TaskEvent& event);

  // The local model at `time`: commanded arm, or measured arm where measurements cover `time`.
  Result<model::SceneSnapshot> SnapshotAt(double time, bool measured_arm) const;

  Result<ReceiveResult> Receive(const ReceivedImage& image);
  // Receive in steps, for a display that must go on drawing while an image is baked: BeginReceive does
  // all of Receive (and returns its result) but the resolve of the atlas charts the image reached, which
  // ContinueReceive does about `texels` texels at a time (render::AtlasRenderer::ContinueBake) until
  // receiving() is false. Frames drawn in between show the charts resolved so far with the new image.
  // BeginReceive and Receive first finish a pending one. The memory then is the one Receive makes.
  Result<ReceiveResult> BeginReceive(const ReceivedImage& image);
  void ContinueReceive(int64_t texels);
  bool receiving() const;
  // Draws once, from a camera like the one images will come from (`camera` at `world_from_camera`, the
  // model at its initial state), what receiving an image draws: the model view, the monitor's prediction,
  // and with the texture-space memory a bake of an image whose every pixel is masked out, which adds
  // nothing. llvmpipe compiles each shader when it is first drawn (a few hundred milliseconds in all),
  // so a display calls this before it must keep its frame rate. What the display shows does not change.
  // Errors: an invalid camera.
  Status WarmUp(const CameraModel& camera, const Rigid3& world_from_camera);

  Status Render(double t_p, const render::RenderCamera& view, render::RenderTarget& target);
  // Render with a given texturing, whatever the options chose (both memories are kept), e.g. to
  // compare the two in one process.
  Status RenderWith(Texturing texturing, double t_p, const render::RenderCamera& view, render::RenderTarget& target);
  // Left and right eye cameras: `eye` (intrinsics) at world_from_head * (-/+ ipd/2 along x).
  Status RenderStereo(double t_p, const Rigid3& world_from_head, const CameraModel& eye, double ipd,
                      render::RenderTarget& left, render::RenderTarget& right);
  // Baseline D2. kUnavailable before the first image.
  Status RenderDepthReprojection(const render::RenderCamera& view, render::RenderTarget& target);

  // The keyframes (kept for either texturing; uploaded for projective draws only).
  const TextureMemory& memory() const { return memory_; }
  const AccuracyMonitor& monitor() const { return monitor_; }
  const render::SceneRenderer& renderer() const { return *renderer_; }
  // Only when texturing is kAtlas or keep_both_memories is set.
  const render::AtlasRenderer* atlas() const { return atlas_.get(); }

 private:
  PredictiveDisplay(std::unique_ptr<model::Scene> scene, const DisplayOptions& options);
  Status DrawWith(Texturing texturing, const model::SceneSnapshot& snapshot, const render::RenderCamera& view,
                  const render::ProjectiveOptions& projective, render::RenderTarget& target);
  render::AtlasBakeOptions BakeOptions() const;

  std::unique_ptr<model::Scene> scene_;  // the timeline points into it
  DisplayOptions options_;
  model::WorldTimeline timeline_;
  JointHistory measured_;
  TextureMemory memory_;
  AccuracyMonitor monitor_;
  // The model's colours against the real images (calibrate_model_colours), per part and for the rest;
  // the gains live in the atlas renderer, which draws with them.
  void CalibrateModelColours(const Image& prediction, const Image& real, const Mask& real_valid, const Mask& textured,
                             const Image& part_ids);
  std::unique_ptr<render::SceneRenderer> renderer_;
  std::unique_ptr<render::SceneRenderer> reprojection_renderer_;
  std::unique_ptr<render::AtlasRenderer> atlas_;
  std::unique_ptr<render::RenderTarget> source_target_;  // the source camera's size, for monitor and coverage
  std::optional<model::SceneSnapshot> newest_snapshot_;
};

}  // namespace presight::predict
