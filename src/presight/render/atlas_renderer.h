// AtlasRenderer: a texture-space memory of what the cameras saw, and the display drawn from it with one
// texture lookup per pixel.
//
// The memory is a texture atlas (photometry/texture_atlas.h: a chart per triangle in the part frame, so
// a texel belongs to one surface point of one part and moves with the part). On the GPU it holds
//   - an accumulation texture (RGBA16F): sum_i w_i c_i and sum_i w_i over the images i that saw the
//     texel, each older term multiplied by `older_weight` whenever a newer image sees the texel;
//   - the display atlas (RGBA8): the normalised colour sum(w c) / sum(w) (sRGB-encoded values, blended
//     as stored, like the projective path of scene_renderer.h) with alpha 1 where an image textured the
//     texel, and the model's own colour (the model view of the reference snapshot given to Create) times
//     its part's fill gain (SetFillGain) with alpha 0 where none did; with AtlasBakeOptions::infer_radius, an unseen
//     texel near seen texels of its own chart holds their colour with alpha 1/2 (inferred).
// Gutter texels (outside every chart) are filled from the nearest chart texel within three texels, so
// bilinear lookups at chart edges do not bleed in black.
//
// Bake (once per received image, when it arrives): every atlas texel of every part in view is carried
// to its surface point at t_r (the part's pose in the snapshot at t_r), projected into the source
// camera with its full lens model, and coloured by a bilinear lookup in the image where
//   - the surface point was visible at t_r: over the visibility-map pixels within `occluder_margin` of
//     its projection (a map of the snapshot at t_r drawn from CoveringPinholeCamera), no surface lies in
//     front of the texel's tangent plane by more than depth_tolerance + depth_tolerance_relative z; and
//     over the 2x2 pixels the lookup uses, the surface does not end either (no silhouette bleed in either
//     direction);
//   - the point is inside the image, on valid pixels of its mask, faces the camera with cos(angle) >=
//     min_cos_angle, and its part is not in `untextured_part_ids`.
// Its weight is w = cos(angle) / z (resolution and viewing angle, as the projective path's fx cos / z
// up to the constant fx), so the newest image dominates (older terms scaled by older_weight) and among
// the terms it prefers close, head-on views; texels an image does not see keep what they had.
//
// Moved parts (AtlasRelighting, photometry/irradiance_model.h): a texel is seen under the lighting of
// where its part was at t_r and drawn where the part is at t_p. With relighting on, the bake stores each
// texel of a part away from its reference pose (the pose in the snapshot given to Create) carried to the
// reference pose's lighting, c (H_ref / H_r)^(1/gamma), and the draw carries it on to t_p's,
// (H_p / H_ref)^(1/gamma), per vertex, the factors clamped to [1/4, 4]; parts at their reference pose
// (everything static) are baked and drawn exactly as without it.
//
// Draw: the model at t_p, every part with its atlas mesh and one bilinear lookup in the display atlas.
// The target's weight channel holds the lookup's alpha (> 0: textured from an image, 0: never seen);
// untextured pixels show the model's colour (fill_untextured_with_model) or the clear colour. The
// colour's alpha is the lookup's, which classifies the pixel (RenderTarget::ReadTexturedMask, ReadSeenMask):
// seen above 3/4 (mostly texels an image saw), textured above 0 (inferred texels, or a seen texel's share at
// the edge of an unseen region), untextured at 0 where neither contributes. Parts the
// atlas does not hold (or whose mesh differs from the one it was built from) are drawn in their
// material's constant colour, untextured.
//
// A context must be current on the calling thread for every call, including the destructor. The draws
// leave the context as SceneRenderer's do.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "presight/image/image.h"
#include "presight/model/scene.h"
#include "presight/photometry/irradiance_model.h"
#include "presight/photometry/texture_atlas.h"
#include "presight/render/gl_program.h"
#include "presight/render/gpu_resource_cache.h"
#include "presight/render/occluder_cut.h"
#include "presight/render/render_camera.h"
#include "presight/render/render_target.h"
#include "presight/render/scene_renderer.h"
#include "presight/util/status.h"

namespace presight::render {

struct AtlasBakeOptions {
  double depth_tolerance = 0.005;          // [m], visibility test
  double depth_tolerance_relative = 0.01;  // times the source-frame z
  double min_cos_angle = 0.05;             // grazing limit of the source's view of the surface
  int occluder_margin = 1;                 // [visibility-map pixels] around the projection checked for occluders
  double older_weight = 0.05;              // factor on what a texel held when a newer image sees it, (0, 1]
  // Look the image up through the Catmull-Rom spline where its 4 x 4 pixels are all valid and on the
  // texel's surface (bilinearly elsewhere): the display's bilinear lookup then blurs the baked texture
  // about as much as one bilinear resampling of the image. Which texels are baked does not change.
  bool sharp_lookup = false;
  std::vector<int> untextured_part_ids;  // parts that receive no texture
  // Draw only the charts that can be seen (on the CPU: each triangle in front of the source camera,
  // inside its view and facing it) and resolve only the texels they reach. false draws every chart of a
  // part in view and resolves the whole atlas; the baked result is the same.
  bool cull_charts = true;
  // [texels] A chart texel no image saw takes the colour of the seen texels of its own chart (its own
  // triangle, so the same planar surface) that are nearest along the 8 axis and diagonal directions
  // within this distance, weighted by 1 / distance: an inferred texel (alpha 1/2 in the display atlas,
  // drawn as a colour from the images but reported apart from them). 0: no inference; a texel with no
  // seen texel of its chart that near keeps the model's colour.
  int infer_radius = 0;

  // kInvalidArgument naming the field: negative or non-finite tolerances, min_cos_angle outside [0, 1],
  // occluder_margin outside 0..4, older_weight outside (0, 1], infer_radius outside 0..64.
  Status Validate() const;
};

struct AtlasRelighting {
  bool enabled = false;
  double gamma = 2.2;  // the cameras' encoding exponent (model::CameraEffects::gamma)
};

struct AtlasStats {
  int width = 0;
  int height = 0;
  int64_t bakes = 0;     // images baked
  int64_t frames = 0;    // Draw calls that drew
  int parts_baked = 0;   // parts in view in the last bake
  int charts_baked = 0;  // charts (atlas triangles) drawn in the last bake
  int charts_drawn = 0;  // atlas triangles sent to the rasterizer by the last Draw (after culling)
  int draw_calls = 0;    // draw calls the last Draw made (a batch of parts counts once)
  // The last Draw's occlusion cut (set_draw_occlusion_cut): parts left out whole behind the occluder, parts cut,
  // and the area [m^2] cut away from them.
  int occluded_parts = 0;
  int cut_parts = 0;
  double cut_area = 0.0;
  int charts = 0;             // in the atlas
  int64_t gain_resolves = 0;  // parts resolved again because their fill gain moved
  double occupancy = 0.0;     // of the layout
};

class AtlasRenderer {
 public:
  // Uploads `atlas` (its meshes must be the layouts of the parts of `reference`, matched by part id),
  // fills the display atlas with the model view of `reference` (its materials and textures; parts at
  // their poses there for the hemisphere term, see scene_renderer.h) and computes the gutter fill.
  // Errors: kInvalidArgument for an empty atlas, kInternal from the driver (shaders, framebuffers).
  // With relighting enabled, the lamps of `reference` that are on give the irradiance model; a scene
  // without lamps is drawn without relighting. Errors: also kInvalidArgument for gamma <= 0.
  static Result<std::unique_ptr<AtlasRenderer>> Create(photometry::TextureAtlas atlas,
                                                       const model::SceneSnapshot& reference,
                                                       const DrawOptions& model_shading = {},
                                                       const AtlasRelighting& relighting = {});
  ~AtlasRenderer();
  AtlasRenderer(const AtlasRenderer&) = delete;
  AtlasRenderer& operator=(const AtlasRenderer&) = delete;

  // Bakes one received image into the memory (see the top of the file). `snapshot_at_capture` is the
  // scene at t_r. Errors (kInvalidArgument): an image that is not kRgb8 or not its camera's size, a mask
  // of another size, an invalid camera or planes, invalid options.
  Status Bake(const SourceImage& source, const model::SceneSnapshot& snapshot_at_capture,
              const AtlasBakeOptions& options);
  // The same bake in steps, so that a display can draw frames in between (on llvmpipe a bake takes
  // hundreds of milliseconds): BeginBake uploads the image, draws its visibility map and finds the
  // charts in view; each ContinueBake then blends the next of them into the accumulation or, once all
  // are, resolves and infers over the next of them, about `texels` texels of their rectangles (at least
  // one part or chart), until bake_pending() is false; FinishBake does the rest at once. The atlas
  // then is the one Bake makes. A Draw in between shows the charts resolved so far with the new image
  // and the others as before. BeginBake, Bake, Forget and ForgetAll first finish a pending bake.
  // Errors: those of Bake.
  Status BeginBake(const SourceImage& source, const model::SceneSnapshot& snapshot_at_capture,
                   const AtlasBakeOptions& options);
  void ContinueBake(int64_t texels);
  void FinishBake();
  bool bake_pending() const {
    return accumulate_next_ < bake_parts_.size() || pending_part_ < baked_runs_.size() ||
           regain_next_ < regain_parts_.size();
  }
  // Forgets what the images showed of these parts (their texels go back to the model's colour).
  void Forget(const std::vector<int>& part_ids);
  // Forgets everything the images showed.
  void ForgetAll();

  // Draws `snapshot_now` from `camera` into `target` (cleared first) with the atlas. Errors
  // (kInvalidArgument): an invalid camera, a camera size other than the target's, face ids requested
  // for a part that cannot have them.
  Status Draw(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera, const DrawOptions& draw,
              bool fill_untextured_with_model, RenderTarget& target);

  // The display atlas as kRgb8 (rows = atlas rows, v down) and the mask of texels an image textured;
  // for tests and inspection.
  Result<std::pair<Image, Mask>> ReadAtlas() const;
  // The part id owning each atlas texel (CV_32S, rows as ReadAtlas; 0 outside the charts and their gutters): the
  // part whose chart texel it takes its colour from (itself, or for a gutter texel the chart texel beside it); for
  // tests and inspection.
  cv::Mat ReadTexelOwners() const;

  const photometry::TextureAtlas& atlas() const { return atlas_; }
  AtlasStats stats() const;
  // Texels of part `part_id` that no image saw (the model's own colour) are drawn times `gain` (per
  // channel, on encoded values, with fill_untextured_with_model): an estimate of how the model's
  // colours compare with the real images (PredictiveDisplay calibrates it). Parts without their own use
  // the default, 1 until set. The display atlas holds the unseen texels times the gain, so the draw does
  // not multiply each pixel: the texels a part owns are resolved again (with the last bake's inference
  // where a bake has reached the part) once its gain has moved by more than 1 % in a channel from the one
  // they show, in the next BeginBake's steps or at the next Draw, whichever comes first. A part the atlas does not hold
  // takes the gain at once.
  void SetFillGain(int part_id, const Eigen::Vector3f& gain) {
    fill_gain_[part_id] = gain;
    fill_gains_changed_ = true;
  }
  void SetDefaultFillGain(const Eigen::Vector3f& gain) {
    default_fill_gain_ = gain;
    fill_gains_changed_ = true;
  }
  // The gain set for part `part_id`'s unseen texels (its own, or the default).
  const Eigen::Vector3f& FillGain(int part_id) const {
    const auto gain = fill_gain_.find(part_id);
    return gain != fill_gain_.end() ? gain->second : default_fill_gain_;
  }
  // The gain its unseen texels show now in the display atlas (within 1 % of FillGain once resolved).
  Eigen::Vector3f AppliedFillGain(int part_id) const;
  // Draw culls, on the CPU, the parts outside the camera's view (not their charts: testing each chart costs
  // more than the rasterizer's own rejection of the few it would remove), and in the rasterizer the back faces
  // of parts whose mesh is closed (hidden behind its front faces); on by default; off draws everything, for
  // comparison: the image is the same.
  void set_draw_culling(bool on) { draw_culling_ = on; }
  // A frame that writes colour alone draws the atlas parts at their reference poses (where the snapshot given to
  // Create has them: everything that has not moved) from one vertex array that holds them in the world, in two
  // calls (closed meshes with back faces culled, then the others, each nearest first), after the moved ones, which
  // it draws (relit) from a second array of the same vertices in their parts' frames, each with its part's slot in a
  // uniform block of poses and its H at the reference pose (computed once), in one call per face culling, instead
  // of one call per part (llvmpipe spends 15-30 us of the main thread on each call before it shades a pixel, and
  // the batch's vertices need no matrix of their own). On by default; off draws each part alone, for comparison:
  // the image is the same (a moved part's relit colour to one level in a few values: float rounding).
  void set_draw_batching(bool on) { draw_batching_ = on; }
  // A batched frame also removes, before the rasterizer, what the largest planar face of a closed batched part
  // in view hides (render/occluder_cut.h: at least 2 % of the image, shrunk by 2 pixels; the floor under a
  // table): batched parts wholly behind it are left out, and the batch's open meshes wholly behind its plane
  // and partly behind it are cut and drawn in one more call, before the batch's other open meshes. On by
  // default; off draws them whole, for comparison: the image is the same (to one level).
  void set_draw_occlusion_cut(bool on) { draw_occlusion_cut_ = on; }

 private:
  AtlasRenderer() = default;
  // Resolves the whole display atlas (inferring with `infer_radius`).
  Status Resolve(int infer_radius);
  // Resolves the rectangles of the charts in `parts` (part id, runs of its atlas triangles), then infers
  // over them with `infer_radius` (0: no inference); with own_texels_only, only the texels each part owns
  // (those that take their colour from its chart texels), not those of neighbouring charts the rectangles reach.
  void ResolveRects(const std::vector<std::pair<int, std::vector<std::pair<int, int>>>>& parts, int infer_radius,
                    bool own_texels_only = false);
  // Blends the charts of the bake's next parts into the accumulation, about `texels` texels of their
  // rectangles (at least one part).
  void Accumulate(int64_t texels);
  // The texels of chart `chart`'s resolve rectangle (`rects`: a part's resolve_rects_).
  int64_t ChartTexels(const model::TriangleMesh& rects, int chart) const;
  // Zeroes the accumulation of every chart texel and marks the texels outside the charts (alpha -1:
  // where the resolve's inference stops).
  void ClearAccumulation();
  // The runs [first, first + count) of a part's atlas triangles that a pinhole camera (camera_from_part,
  // `view`) can see, into runs_: in front of the near plane, inside the view and turned towards it by their
  // interpolated normals (the bake's test).
  void VisibleRuns(const photometry::AtlasPartLayout& layout, const Rigid3& camera_from_part, const CameraModel& view,
                   double near_plane);
  Status DrawVisibility(const model::SceneSnapshot& snapshot, const RenderCamera& camera);
  // Sets the relighting uniforms of `program` for `part` at `world_from_part` (off for a part at its
  // reference pose or without one).
  void SetRelighting(const GlProgram& program, int part_id, const Rigid3& world_from_part) const;
  // Whether relighting is on and `part` has a reference pose other than world_from_part.
  bool Moved(int part_id, const Rigid3& world_from_part) const;
  void UploadLamps(const GlProgram& program) const;
  // The relighting shaders' LAMP_TERMS: one term per lamp of irradiance_, of its kind.
  std::string LampTerms() const;
  // The least H the relighting divides by.
  float IrradianceFloor() const;
  // The resolve's textures on units 0-4.
  void BindResolveTextures() const;
  // The parts whose fill gain moved by more than the tolerance from the one applied: their applied gains
  // updated (and uploaded); the caller resolves them again.
  std::vector<int> TakeFillGainChanges();
  void UploadAppliedGains();
  // Resolves every texel these parts own again, with the last bake's inference radius for a part a bake has
  // reached since it was last forgotten (seen_parts_), without inference for the others.
  void ResolveParts(const std::vector<int>& part_ids);
  std::set<int> seen_parts_;
  // The parts whose fill gain moved at BeginBake, resolved one a ContinueBake after the bake's charts.
  std::vector<int> regain_parts_;
  std::size_t regain_next_ = 0;
  // Draws the runs [first, first + count) of the bound element buffer, indices_per_triangle indices per
  // unit of a run (3 for a chart, 6 for a chart's resolve rectangle).
  void MultiDraw(const std::vector<std::pair<int, int>>& runs, int indices_per_triangle);

  photometry::TextureAtlas atlas_;
  std::map<int, const model::TriangleMesh*> source_mesh_of_part_;  // the mesh each layout was built from
  std::set<int> closed_parts_;  // parts whose mesh is closed (TriangleMesh::IsClosed): back faces culled
  bool draw_culling_ = true;
  bool draw_batching_ = true;
  bool draw_occlusion_cut_ = true;
  // The batch: every atlas part's layout mesh in one vertex array, in the world at the part's pose in the
  // reference snapshot given to Create (where a part of the batch must be for Draw to draw it in the batch).
  struct BatchPart {
    int first_index = 0;
    int index_count = 0;
    Rigid3 world_from_part;
    int slot = -1;  // its matrix in the moving batch's uniform block (-1: none, drawn alone when it moves)
  };
  Status BuildBatch(const model::SceneSnapshot& reference);
  std::map<int, BatchPart> batch_parts_;  // by part id
  // For the occlusion cut, per batched part: its triangles in the world, the corners of their bounds, and (closed
  // parts) its large planar faces in the world, the occluders.
  struct BatchGeometry {
    std::vector<CutVertex> triangles;
    std::array<Eigen::Vector3d, 8> corners;
    std::vector<PlanarFace> faces;
  };
  std::map<int, BatchGeometry> batch_geometry_;
  // The occlusion cut of a Draw: the hidden region of the chosen face, and which batched parts it leaves out
  // (whole) or cuts; the cut parts' triangles, drawn from cut_vertex_buffer_.
  void CutOccluded(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera, int target_pixels);
  std::vector<int> occluded_parts_;
  std::vector<int> cut_parts_;
  std::vector<CutVertex> cut_vertices_;
  CutScratch cut_scratch_;
  double cut_area_ = 0.0;
  unsigned cut_vertex_buffer_ = 0;
  unsigned cut_vertex_array_ = 0;
  unsigned batch_vertex_array_ = 0;
  unsigned batch_vertex_buffer_ = 0;
  unsigned batch_index_buffer_ = 0;
  // The moving batch: the batch's vertices in their parts' frames (the same order, so the batch's indices draw
  // them), each with its part's slot and, for the relighting, its H at the reference pose, computed once; the parts
  // away from their reference poses are drawn from it in one call, each with its world_from_part from the uniform
  // block (moving_matrices_: 16 floats per slot, written each frame the slots are used).
  unsigned moving_vertex_array_ = 0;
  unsigned moving_vertex_buffer_ = 0;
  unsigned moving_uniform_buffer_ = 0;
  int moving_slots_ = 0;
  std::vector<float> moving_matrices_;
  // A Draw's parts in the order drawn: snapshot index, its layout (null: the atlas does not hold it), whether
  // it is relit, its pose, whether it is drawn in the batch, face culling.
  struct DrawItem {
    int index = 0;
    const photometry::AtlasPartLayout* layout = nullptr;
    bool relit = false;
    Rigid3 camera_from_part;
    bool batched = false;
    bool moving = false;  // drawn from the moving batch
    bool cull = false;
  };
  std::vector<DrawItem> draw_items_;
  std::vector<std::pair<int, int>> batch_runs_;  // a run of batched parts: (first triangle, triangles) each
  std::map<int, Eigen::Vector3f> fill_gain_;
  Eigen::Vector3f default_fill_gain_ = Eigen::Vector3f::Ones();
  bool fill_gains_changed_ = false;  // a gain was set since TakeFillGainChanges last looked
  // A part's owner index in the owner map: its index in atlas_.parts + 1 (0: not in the atlas).
  int Owner(int part_id) const;
  // The gain each owner's unseen texels show (the resolve looks it up in gains_).
  std::vector<Eigen::Vector3f> applied_gain_;
  bool relight_ = false;
  double gamma_ = 2.2;
  photometry::IrradianceModel irradiance_;
  std::map<int, Rigid3> reference_pose_;  // world_from_part in the reference snapshot
  GpuResourceCache cache_;
  GlProgram bake_program_;
  GlProgram clear_program_;
  GlProgram resolve_program_;
  GlProgram resolve_rects_program_;  // the resolve over each chart's rectangle
  GlProgram infer_program_;          // inference after the resolve (AtlasBakeOptions::infer_radius)
  GlProgram infer_rects_program_;
  GlProgram regain_program_;  // the resolve with REGAIN: a fill gain applied again to model-coloured texels
  // The inference radius every chart an image saw was last inferred with (none: no bake since ForgetAll), unless
  // bakes used different radii since (mixed): a part's gain is applied again without resolving it only then.
  std::optional<int> inferred_radius_;
  bool inferred_mixed_ = false;
  // Per part: two triangles per atlas triangle covering the texels whose display value it can change.
  std::map<int, std::shared_ptr<const model::TriangleMesh>> resolve_rects_;
  std::vector<std::pair<int, int>> runs_;                                     // (first triangle, count)
  std::vector<std::pair<int, std::vector<std::pair<int, int>>>> baked_runs_;  // per part baked: its runs
  // What a bake in steps keeps between them: the parts it draws (with baked_runs_) and the next one to
  // accumulate, the cameras and the options.
  struct BakePart {
    const photometry::AtlasPartLayout* layout = nullptr;
    Rigid3 camera_from_part;
    Rigid3 world_from_part;
    int64_t texels = 0;  // of its baked charts' rectangles
  };
  std::vector<BakePart> bake_parts_;
  std::size_t accumulate_next_ = 0;
  CameraModel bake_camera_;
  CameraModel bake_visibility_;
  double bake_near_plane_ = 0.0;
  AtlasBakeOptions bake_options_;
  // The next chart of baked_runs_ to resolve (BeginBake, ContinueBake): baked_runs_[pending_part_]'s run
  // pending_run_, pending_offset_ charts into it; pending_part_ == baked_runs_.size() when none is left.
  std::size_t pending_part_ = 0;
  std::size_t pending_run_ = 0;
  int pending_offset_ = 0;
  int pending_infer_radius_ = 0;  // the last bake's inference radius (ResolveParts uses it too)
  std::vector<std::pair<int, std::vector<std::pair<int, int>>>> slice_;  // the charts one ContinueBake resolves
  std::vector<int> run_counts_;
  std::vector<const void*> run_offsets_;
  GlProgram depth_program_;
  // The draw's programs, built when first used (a frame that first needs one pays for its compile, as
  // it pays for llvmpipe's own code generation for any new state), by variant: a sum of the kDraw* bits.
  static constexpr int kDrawFill = 1;      // untextured texels show the model's colour
  static constexpr int kDrawSurface = 2;   // depth, weight and ids besides the colour
  static constexpr int kDrawRelight = 4;   // a moved part, relit
  static constexpr int kDrawConstant = 8;  // a part the atlas does not hold, in its material's colour
  static constexpr int kDrawMoving = 16;   // parts of the moving batch
  static constexpr int kDrawVariants = 32;
  Result<const GlProgram*> DrawProgram(int variant);
  std::array<GlProgram, kDrawVariants> draw_programs_;
  unsigned accumulation_ = 0;  // RGBA16F
  unsigned display_ = 0;       // RGBA8
  unsigned model_fill_ = 0;    // RGBA8, alpha = chart coverage
  unsigned redirect_ = 0;      // RG16UI, the texel each texel takes its colour from
  unsigned owner_ = 0;         // R16UI, the owner index of each chart texel's part (0 elsewhere)
  unsigned gains_ = 0;         // RGBA32F, (owners x 1): applied_gain_
  unsigned accumulation_framebuffer_ = 0;
  unsigned display_framebuffer_ = 0;
  unsigned empty_vertex_array_ = 0;
  // The visibility map of the last bake.
  unsigned source_texture_ = 0;
  int source_width_ = 0;
  int source_height_ = 0;
  unsigned visibility_texture_ = 0;
  unsigned visibility_depth_ = 0;
  unsigned visibility_framebuffer_ = 0;
  int visibility_width_ = 0;
  int visibility_height_ = 0;
  cv::Mat scratch_rgba_;
  std::vector<std::pair<float, int>> draw_order_;
  int64_t bakes_ = 0;
  int64_t gain_resolves_ = 0;
  int64_t frames_ = 0;
  int parts_baked_ = 0;
  int charts_baked_ = 0;
  int charts_drawn_ = 0;
  int draw_calls_ = 0;
  int charts_ = 0;
};

}  // namespace presight::render
