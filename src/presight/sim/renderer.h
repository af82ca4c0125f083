// Renderer: the simulated sensor head. It draws a SceneSnapshot as the work cell's cameras would see
// it, with ground truth, by ray tracing on Embree (never OpenGL: the truth must not share code with
// the operator's prediction).
//
// Per pixel: a primary ray through the distorted pixel (CameraModel::UnprojectToRay, so a point lands
// exactly where CameraModel::Project puts it), and at the hit
//     L = Le + rho(uv) H / pi + sum_l V_l (k_s / pi) (H_l . N)^m E_l + L_laser
// with H from the LightingCache (built once per lighting_key); the specular sum, only where k_s > 0,
// takes each light at its centre with its unshadowed irradiance E_l and the light's visibility V_l
// from the cache (so a frame casts no shadow rays); and the laser term (laser_stripe.h) for every laser that is on.
// With samples_per_pixel > 1 the pixel averages stratified jittered samples; ground truth always comes from the ray
// through the pixel centre. Centre rays are traced in packets of 4 x 4 pixels over 16 x 16 pixel tiles
// (RenderOptions::packets; false traces them one at a time, with the same result).
//
// Camera values (model::CameraEffects): v = exposure * L, gamma-encoded v^(1/gamma), scaled to 8 bits,
// plus Gaussian noise of noise_sigma grey levels (seeded per pixel), rounded and saturated. In
// 690 nm narrow-band mode the image is grey: v = exposure * (t * L_red + L_laser), t =
// kNarrowBandAmbientTransmission, so only the laser shows brightly.
//
// A render at time t shows the world at t: the renderer keeps only caches keyed by the snapshot's
// lighting_key, mesh pointers, textures and camera models. Output is identical for the same seed,
// whatever the thread count.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/model/scene.h"
#include "presight/sim/embree_scene.h"
#include "presight/sim/laser_stripe.h"
#include "presight/sim/lighting_cache.h"
#include "presight/sim/shading.h"
#include "presight/util/status.h"

namespace presight::sim {

// The fraction of broadband ambient light a 690 nm interference filter passes (in the red channel).
inline constexpr double kNarrowBandAmbientTransmission = 0.03;

struct RenderOptions {
  int samples_per_pixel = 1;  // 1 = the pixel centre; n > 1 stratified jittered samples (rounded to a square)
  uint64_t seed = 0;          // pixel jitter and camera noise
  bool noise = true;          // apply CameraEffects::noise_sigma
  // The laser sheet is often narrower than a pixel. In 690 nm images the laser light is sampled on a
  // laser_supersampling x laser_supersampling grid of sub-pixel centres near the sheet, blurred by the
  // lens's point spread (a Gaussian of laser_blur_px pixels, sigma; 0 = none) and averaged over each
  // pixel, so the stripe has the few-pixel profile of a real camera and an unbiased centre. Colour
  // images (and laser_supersampling 1) shade the laser with the pixel's own samples, blurred after.
  int laser_supersampling = 4;
  double laser_blur_px = 0.8;
  int threads = 0;  // 0 = one per hardware thread
  // Trace the pixel-centre rays in packets of 4 x 4 pixels (Embree's rtcIntersect16) over square tiles;
  // false traces them one at a time, row by row. Both give the same image.
  bool packets = true;
  LightingOptions lighting;

  // kInvalidArgument naming the field and the rule.
  Status Validate() const;
};

// One camera image with its ground truth.
struct CameraFrame {
  std::string camera;  // the camera's name
  double time = 0.0;   // [s] the snapshot's time
  CameraModel model;
  Rigid3 world_from_camera;
  model::CameraEffects effects;
  Image image;           // kRgb8, or kGrey8 in narrow-band mode: what the camera delivers
  Image radiance;        // kRgbFloat32, scene radiance [W/(m^2 sr)] without the laser, linear
  Image laser_radiance;  // kFloat32, the laser's reflected radiance at 690 nm [W/(m^2 sr)]
  Image depth;           // kFloat32, z in the camera frame [m]; NaN where the ray hits nothing
  Image normals;         // kRgbFloat32, unit outward surface normal in the world frame; 0 for nothing
  Image object_ids;      // kLabel32, 0 = nothing
  Image part_ids;        // kLabel32, 0 = nothing
};

// Stripe images of one laser seen by one camera, with the true stripe.
struct StripeFrame {
  CameraFrame frame;  // rendered in narrow-band mode with only this laser on
  std::vector<StripePoint> points;
};

class Renderer {
 public:
  // Precondition: options.Validate() is OK (checked, aborting: options come from code).
  explicit Renderer(RenderOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderOptions& options() const { return options_; }
  // New options (the lighting cache rebuilds if lighting options changed). Precondition: valid.
  void SetOptions(const RenderOptions& options);

  // Brings the ray-tracing structure and the lighting cache up to date with `snapshot` (RenderCamera
  // calls it; call it first to time the cache build separately). Errors: kInvalidArgument for a
  // snapshot without materials, or with a part whose mesh is null or whose material index is out of range.
  Status Prepare(const model::SceneSnapshot& snapshot);

  // Renders the snapshot's camera named `camera` (kNotFound lists the cameras).
  Result<CameraFrame> RenderCamera(const model::SceneSnapshot& snapshot, std::string_view camera);
  // Renders any camera (for example one built in a test) in the snapshot's world.
  Result<CameraFrame> RenderCamera(const model::SceneSnapshot& snapshot, const model::PosedCamera& camera);

  // The stripe of laser `laser` (on, whatever the snapshot says; other lasers off) in camera `camera`,
  // rendered in narrow-band mode, and the true stripe points. Errors: kNotFound naming the laser or camera.
  Result<StripeFrame> RenderStripe(const model::SceneSnapshot& snapshot, std::string_view laser,
                                   std::string_view camera);

  const EmbreeScene& scene() const { return *scene_; }
  const LightingCache& lighting() const { return lighting_; }

 private:
  struct RayTable {
    CameraModel model;
    std::vector<Eigen::Vector3d> rays;  // unit, camera frame; NaN where the pixel has no ray
  };
  const RayTable& RaysFor(const std::string& name, const CameraModel& model);
  // An uninitialised rows x cols matrix of `type` for a frame's image, from buffer_pool_ where one is
  // free.
  cv::Mat Buffer(int rows, int cols, int type);

  RenderOptions options_;
  std::unique_ptr<EmbreeScene> scene_;
  LightingCache lighting_;
  LinearTextures textures_;
  std::map<std::string, RayTable> ray_tables_;
  // Image matrices of earlier frames (at most 24, three frames' worth); one whose only reference is this
  // pool is free for a new frame.
  std::vector<cv::Mat> buffer_pool_;
};

}  // namespace presight::sim
