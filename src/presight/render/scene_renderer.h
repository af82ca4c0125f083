// SceneRenderer: the operator's rasterizer. It draws a model::SceneSnapshot into a RenderTarget in one
// of two ways, and a plain image as a full-screen quad.
//
// The model view (DrawModel): every part with its material's albedo (the constant times the sRGB
// texture decoded to linear reflectance, at mesh uv * uv_scale, trilinear mipmaps), either unlit or
// times a direction-independent hemisphere term
//   L = ground + (sky - ground) (1 + n . up) / 2,
// with n the surface normal and `up` a world direction. Shading is computed in linear RGB and encoded
// to sRGB on output. This view shows the model itself; it is not photo-realistic.
//
// Projective texture mapping (SetSource, DrawProjective), after seed 000 §4.2: the received real image
// I_r, taken at t_r by a source camera, is itself the texture. The snapshot at t_p is drawn from the
// display camera; every fragment, a point of a part's surface, is carried to where that surface point
// was at t_r (the part's world_from_part at t_r, matched by part_id in the snapshot at t_r), then into
// the source camera frame, projected with the source camera's full lens model (k1, k2, p1, p2, k3 and
// the rational k4, k5, k6, exactly as CameraModel::Project) and looked up bilinearly in I_r. The source
// coordinates are computed per fragment (division by z, distortion, lookup) from the source-frame
// position interpolated perspective-correctly over the triangle (exact: it is an affine function of the
// surface point), and the texture stays on the surface of a part that moved between t_r and t_p.
// A source colours a fragment only where
//   - the surface point was visible from the source camera at t_r: its source-frame z is at most
//     z_visible + depth_tolerance + depth_tolerance_relative z, with z_visible read (nearest texel)
//     from a visibility map, the z of the snapshot at t_r drawn by SetSource from a pinhole camera that
//     covers the source image (CoveringPinholeCamera); a surface hidden at t_r never receives the
//     colour of its occluder;
//   - the point projects inside the source image and onto a valid pixel of its mask (a bilinear
//     lookup must not touch an ignored pixel);
//   - the surface faces the source camera: cos(angle between normal and the ray to the camera) >=
//     min_cos_angle;
//   - the part is present in the snapshot at t_r and is not in `untextured_part_ids` (e.g. the arm,
//     drawn from its own model).
// Several sources (up to kMaxSources, one slot each) are blended in one pass, each weighted by
//   w = weight * cos(angle) * fx / z      [source pixels per metre of surface, foreshortened],
// which prefers the source that sees the surface head-on and from close by (`weight` is the source's
// own factor, SourceImage::weight, e.g. a recency weight). The output colour is
// sum(w c) / sum(w) over the sources' values as stored (sRGB-encoded: filtering and blending in the
// encoded values keep the lookup on the drivers' fast 8-bit path, and one source is reproduced exactly),
// and the target's weight channel holds sum(w): 0 marks the pixels no source textured; callers count
// them and fill them from other sources. Untextured pixels show the model view's colour or the clear
// colour (fill_untextured_with_model; clearing is cheaper). A caller that wants more sources than
// slots, or its own blending, draws passes with one source each and combines the colours read back
// with their weights.
//
// Resources: meshes and material textures are uploaded once and cached (GpuResourceCache); a source
// image is uploaded, and its visibility map drawn, once per SetSource (when an image arrives), not per
// frame. After the first frame of a given snapshot layout, DrawModel, DrawProjective and DrawImage make
// no heap allocation (no_allocation_test.cc). Parts are drawn nearest first, so the depth test rejects
// hidden fragments before they are shaded. A context (EglContext or WindowTarget) must be current on
// the calling thread for every call, including the destructor. The draws leave the context with
// glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE), GL_GREATER depth testing, and their program, vertex
// array and framebuffer bound.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <utility>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/model/scene.h"
#include "presight/render/gl_program.h"
#include "presight/render/gpu_resource_cache.h"
#include "presight/render/render_camera.h"
#include "presight/render/render_target.h"
#include "presight/util/status.h"

namespace presight::render {

inline constexpr int kMaxSources = 4;

enum class Shading {
  kUnlit,       // albedo only
  kHemisphere,  // albedo times the hemisphere term (see the top of the file)
};

struct DrawOptions {
  Shading shading = Shading::kHemisphere;
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();  // unit
  float sky = 1.0f;                                        // light term for normals along up
  float ground = 0.4f;                                     // light term for normals against up
  Eigen::Vector3f clear_srgb = Eigen::Vector3f::Zero();    // background, sRGB-encoded 0..1
  bool cull_back_faces = false;                            // skip triangles seen from behind (closed meshes only)
  bool write_depth = true;                                 // fill the target's z and weight channels
  bool write_ids = true;                                   // fill the target's part and face id channels
};

// One received camera image, as SetSource takes it.
struct SourceImage {
  Image image;               // kRgb8, sRGB-encoded, the size of `camera`
  Mask valid;                // optional (empty = every pixel valid); the size of `image`; 0 = ignore the pixel
  CameraModel camera;        // the source camera with its distortion
  Rigid3 world_from_camera;  // its pose at the capture time t_r
  double near_plane = 0.05;  // [m], for the visibility map
  double far_plane = 100.0;  // [m]
  double weight = 1.0;       // multiplies the source's blending weights (e.g. a recency weight); > 0
};

// Checks a source's image (rgb8, its camera's size), camera and mask (empty or the image's size);
// kInvalidArgument with `context` before the message ("atlas: ..."; empty: none). The weight is not
// checked here.
Status ValidateSourceImage(const SourceImage& source, std::string_view context = {});

struct ProjectiveOptions {
  DrawOptions draw;                        // shading of untextured pixels, clear colour, outputs
  bool fill_untextured_with_model = true;  // untextured pixels: model view (true) or clear colour
  std::vector<int> untextured_part_ids;    // parts that receive no texture
  double depth_tolerance = 0.005;          // [m], visibility test
  double depth_tolerance_relative = 0.01;  // times the source-frame z
  double min_cos_angle = 0.05;             // grazing limit of the source's view of the surface

  // kInvalidArgument naming the field for negative or non-finite tolerances or min_cos_angle outside
  // [0, 1].
  Status Validate() const;
};

struct RendererStats {
  GpuResourceCounts resources;
  int64_t source_uploads = 0;  // SetSource calls that uploaded an image
  int64_t frames = 0;          // DrawModel and DrawProjective calls that drew
};

class SceneRenderer {
 public:
  // Compiles the shaders on the current context. kInternal with the driver's log on failure.
  static Result<std::unique_ptr<SceneRenderer>> Create();
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Draws the model view of `snapshot` from `camera` into `target` (cleared first). Errors
  // (kInvalidArgument): an invalid camera, a camera image size other than the target's, face ids
  // requested for a part whose id or triangle count they cannot represent (render_target.h).
  Status DrawModel(const model::SceneSnapshot& snapshot, const RenderCamera& camera, const DrawOptions& options,
                   RenderTarget& target);

  // Puts a received image into source slot `slot` (0 .. kMaxSources - 1): uploads it and draws the
  // visibility map of `snapshot_at_capture` (the scene at t_r, every part an occluder) from the source
  // camera. Errors (kInvalidArgument): slot out of range, an image that is not kRgb8 or whose size is
  // not the camera's, a mask of another size, an invalid camera or planes.
  Status SetSource(int slot, const SourceImage& source, const model::SceneSnapshot& snapshot_at_capture);
  // Changes the weight factor of a filled slot (SourceImage::weight) without re-uploading; no effect on
  // an empty or out-of-range slot. Precondition: weight > 0 and finite.
  void SetSourceWeight(int slot, double weight);
  // Empties a slot (no effect on an empty or out-of-range slot).
  void ClearSource(int slot);
  bool HasSource(int slot) const;

  // Draws `snapshot_now` (the scene at t_p) from the display `camera` into `target`, textured from the
  // filled source slots (see the top of the file). Errors as DrawModel, plus invalid options.
  Status DrawProjective(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera,
                        const ProjectiveOptions& options, RenderTarget& target);

  // Uploads an image (kRgb8) for DrawImage; re-uploads in place when the size is unchanged.
  Status SetImage(const Image& rgb);
  // Draws the image set by SetImage over the whole target (bilinear, stretched to the target size): the
  // frame-time baseline of the display. kInvalidArgument when no image was set.
  Status DrawImage(RenderTarget& target);

  RendererStats stats() const;
  GpuResourceCache& resources() { return cache_; }

 private:
  struct Locations;
  struct SourceSlot;
  SceneRenderer();
  Status DrawParts(const model::SceneSnapshot& snapshot, const RenderCamera& camera, const DrawOptions& draw,
                   int program_index, const ProjectiveOptions* projective);

  GpuResourceCache cache_;
  // programs_[k]: k sources, untextured pixels filled with the model view (0 = model view and visibility
  // maps); programs_[kMaxSources + k]: k sources, untextured pixels cleared.
  static constexpr int kProgramCount = 2 * kMaxSources + 1;
  std::array<GlProgram, kProgramCount> programs_;
  std::array<std::unique_ptr<Locations>, kProgramCount> locations_;
  std::vector<std::pair<float, int>> draw_order_;  // (squared distance, part index), reused
  std::array<std::unique_ptr<SourceSlot>, kMaxSources> sources_;
  std::array<int, kMaxSources> active_slots_{};
  int active_count_ = 0;
  GlProgram image_program_;
  int image_target_size_location_ = -1;
  unsigned empty_vertex_array_ = 0;
  unsigned image_texture_ = 0;
  int image_width_ = 0;
  int image_height_ = 0;
  cv::Mat scratch_rgba_;
  int64_t source_uploads_ = 0;
  int64_t frames_ = 0;
};

}  // namespace presight::render
