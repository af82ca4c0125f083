#include "presight/render/scene_renderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "presight/util/text.h"

namespace presight::render {
namespace {

constexpr const char* kVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_clip_from_part;
uniform vec4 u_camera_z_from_part;  // row 2 of camera_from_part
out vec3 v_normal_in_part;
out vec2 v_uv;
out float v_z;
#if SOURCE_COUNT > 0
uniform mat4 u_source_from_part[SOURCE_COUNT];  // source camera frame at t_r from part frame
out vec3 v_position_in_source[SOURCE_COUNT];
out vec3 v_normal_in_source[SOURCE_COUNT];
#endif
void main() {
  v_normal_in_part = a_normal;
  v_uv = a_uv;
  v_z = dot(u_camera_z_from_part.xyz, a_position) + u_camera_z_from_part.w;
#if SOURCE_COUNT > 0
  for (int k = 0; k < SOURCE_COUNT; ++k) {
    v_position_in_source[k] = (u_source_from_part[k] * vec4(a_position, 1.0)).xyz;
    v_normal_in_source[k] = mat3(u_source_from_part[k]) * a_normal;
  }
#endif
  gl_Position = u_clip_from_part * vec4(a_position, 1.0);
}
)";

constexpr const char* kFragmentShader = R"(
// No discard and no depth written here: hidden fragments are rejected before shading.
layout(early_fragment_tests) in;
in vec3 v_normal_in_part;
in vec2 v_uv;
in float v_z;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out vec2 o_surface;
layout(location = 2) out ivec2 o_ids;

uniform int u_part_id;
uniform int u_face_base;  // part_id << 20, or 0 when face ids are off for this part
uniform vec3 u_albedo;    // linear
uniform int u_has_texture;
uniform sampler2D u_albedo_texture;
uniform float u_uv_scale;
uniform int u_shading;  // 0 unlit, 1 hemisphere
uniform vec3 u_up_in_part;
uniform vec2 u_light;  // ground, sky

vec3 EncodeSrgb(vec3 linear) {
  linear = clamp(linear, 0.0, 1.0);
  vec3 low = linear * 12.92;
  vec3 high = 1.055 * pow(linear, vec3(1.0 / 2.4)) - 0.055;
  return mix(high, low, lessThanEqual(linear, vec3(0.0031308)));
}

vec3 ModelColour() {
  vec3 albedo = u_albedo;
  if (u_has_texture != 0) albedo *= texture(u_albedo_texture, v_uv * u_uv_scale).rgb;
  if (u_shading == 1) {
    float t = 0.5 + 0.5 * dot(normalize(v_normal_in_part), u_up_in_part);
    albedo *= mix(u_light.x, u_light.y, t);
  }
  return albedo;
}

#if SOURCE_COUNT > 0
in vec3 v_position_in_source[SOURCE_COUNT];
in vec3 v_normal_in_source[SOURCE_COUNT];
uniform int u_source_present[SOURCE_COUNT];
uniform float u_source_weight[SOURCE_COUNT];
uniform vec4 u_source_intrinsics[SOURCE_COUNT];  // fx, fy, cx, cy
uniform vec4 u_source_size[SOURCE_COUNT];        // width, height, 1 / width, 1 / height
uniform vec4 u_source_radial[SOURCE_COUNT];      // k1, k2, k3, 0
uniform vec4 u_source_rational[SOURCE_COUNT];    // k4, k5, k6, 0
uniform vec2 u_source_tangential[SOURCE_COUNT];  // p1, p2
uniform vec4 u_visibility_intrinsics[SOURCE_COUNT];
uniform vec2 u_visibility_size[SOURCE_COUNT];
uniform sampler2D u_source_image[SOURCE_COUNT];
uniform sampler2D u_visibility[SOURCE_COUNT];
uniform vec4 u_depth_test;  // absolute tolerance, relative tolerance, near plane, min cos angle
uniform int u_textured;
uniform vec3 u_fill_srgb;
#endif

void main() {
  float weight = 0.0;
#if SOURCE_COUNT > 0
  vec3 sum = vec3(0.0);
  if (u_textured != 0) {
    for (int k = 0; k < SOURCE_COUNT; ++k) {
      if (u_source_present[k] == 0) continue;
      vec3 p = v_position_in_source[k];
      if (p.z <= u_depth_test.z) continue;
      vec2 n = p.xy / p.z;
      vec4 vi = u_visibility_intrinsics[k];
      ivec2 texel = ivec2(floor(vi.xy * n + vi.zw + 0.5));
      if (any(lessThan(texel, ivec2(0))) || any(greaterThanEqual(texel, ivec2(u_visibility_size[k])))) continue;
      float z_visible = texelFetch(u_visibility[k], texel, 0).r;
      if (p.z > z_visible + u_depth_test.x + u_depth_test.y * p.z) continue;
      float r2 = dot(n, n);
      vec4 kr = u_source_radial[k];
      vec4 kq = u_source_rational[k];
      vec2 pt = u_source_tangential[k];
      float radial = (1.0 + r2 * (kr.x + r2 * (kr.y + r2 * kr.z))) / (1.0 + r2 * (kq.x + r2 * (kq.y + r2 * kq.z)));
      vec2 d = n * radial + vec2(2.0 * pt.x * n.x * n.y + pt.y * (r2 + 2.0 * n.x * n.x),
                                 pt.x * (r2 + 2.0 * n.y * n.y) + 2.0 * pt.y * n.x * n.y);
      vec4 si = u_source_intrinsics[k];
      vec2 pixel = si.xy * d + si.zw;
      vec4 ss = u_source_size[k];
      if (pixel.x < -0.5 || pixel.y < -0.5 || pixel.x >= ss.x - 0.5 || pixel.y >= ss.y - 0.5) continue;
      vec4 colour = texture(u_source_image[k], (pixel + 0.5) * ss.zw);
      if (colour.a < 0.999) continue;
      float cos_angle = -dot(normalize(v_normal_in_source[k]), normalize(p));
      if (cos_angle < u_depth_test.w) continue;
      float w = u_source_weight[k] * cos_angle * si.x / p.z;
      sum += w * colour.rgb;
      weight += w;
    }
  }
  // Source images hold sRGB-encoded values; they are blended as stored.
  // Alpha: 1 where a source textured the pixel (RenderTarget::ReadTexturedMask).
#if FILL_WITH_MODEL
  o_colour = weight > 0.0 ? vec4(sum / weight, 1.0) : vec4(EncodeSrgb(ModelColour()), 0.0);
#else
  o_colour = weight > 0.0 ? vec4(sum / weight, 1.0) : vec4(u_fill_srgb, 0.0);
#endif
#else
  o_colour = vec4(EncodeSrgb(ModelColour()), 0.0);
#endif
  o_surface = vec2(v_z, weight);
  o_ids = ivec2(u_part_id, u_face_base == 0 ? 0 : (u_face_base | gl_PrimitiveID));
}
)";

// A triangle that covers the viewport; the fragment samples the image at its window position.
constexpr const char* kImageVertexShader = R"(
void main() {
  vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char* kImageFragmentShader = R"(
uniform sampler2D u_image;
uniform vec2 u_inverse_target_size;
layout(location = 0) out vec4 o_colour;
void main() {
  o_colour = vec4(texture(u_image, gl_FragCoord.xy * u_inverse_target_size).rgb, 1.0);
}
)";

void StoreMatrix(const Eigen::Matrix4d& m, float* out) {
  const Eigen::Matrix4f f = m.cast<float>();
  std::copy(f.data(), f.data() + 16, out);  // column-major, as OpenGL expects
}

Status CheckTargetSize(const RenderCamera& camera, const RenderTarget& target) {
  if (camera.model.width != target.width() || camera.model.height != target.height()) {
    return Error(ErrorCode::kInvalidArgument, "camera image size " + SizeText(camera.model.width, camera.model.height) +
                                                  " differs from the render target size " +
                                                  SizeText(target.width(), target.height()));
  }
  return OkStatus();
}

}  // namespace

struct SceneRenderer::Locations {
  int clip_from_part = -1;
  int camera_z_from_part = -1;
  int part_id = -1;
  int face_base = -1;
  int albedo = -1;
  int has_texture = -1;
  int uv_scale = -1;
  int shading = -1;
  int up_in_part = -1;
  int light = -1;
  int source_from_part = -1;
  int source_present = -1;
  int source_weight = -1;
  int source_intrinsics = -1;
  int source_size = -1;
  int source_radial = -1;
  int source_rational = -1;
  int source_tangential = -1;
  int visibility_intrinsics = -1;
  int visibility_size = -1;
  int depth_test = -1;
  int textured = -1;
  int fill_srgb = -1;
};

struct SceneRenderer::SourceSlot {
  bool filled = false;
  unsigned image_texture = 0;
  int width = 0;
  int height = 0;
  unsigned visibility_texture = 0;
  unsigned visibility_depth = 0;
  unsigned visibility_framebuffer = 0;
  int visibility_width = 0;
  int visibility_height = 0;
  double weight = 1.0;
  CameraModel camera;
  CameraModel visibility_camera;
  Rigid3 camera_from_world;
  std::vector<std::pair<int, Rigid3>> world_from_part_by_id;  // sorted by part id

  ~SourceSlot() {
    glDeleteTextures(1, &image_texture);
    glDeleteTextures(1, &visibility_texture);
    glDeleteRenderbuffers(1, &visibility_depth);
    glDeleteFramebuffers(1, &visibility_framebuffer);
  }

  const Rigid3* FindPart(int part_id) const {
    auto it = std::lower_bound(world_from_part_by_id.begin(), world_from_part_by_id.end(), part_id,
                               [](const std::pair<int, Rigid3>& entry, int id) { return entry.first < id; });
    if (it == world_from_part_by_id.end() || it->first != part_id) return nullptr;
    return &it->second;
  }
};

Status ProjectiveOptions::Validate() const {
  if (!(depth_tolerance >= 0.0) || !std::isfinite(depth_tolerance)) {
    return Error(ErrorCode::kInvalidArgument,
                 "depth_tolerance = " + FormatShortest(depth_tolerance) + " must be finite and non-negative");
  }
  if (!(depth_tolerance_relative >= 0.0) || !std::isfinite(depth_tolerance_relative)) {
    return Error(ErrorCode::kInvalidArgument, "depth_tolerance_relative = " + FormatShortest(depth_tolerance_relative) +
                                                  " must be finite and non-negative");
  }
  if (!(min_cos_angle >= 0.0 && min_cos_angle <= 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "min_cos_angle = " + FormatShortest(min_cos_angle) + " must be in [0, 1]");
  }
  return OkStatus();
}

SceneRenderer::SceneRenderer() = default;

SceneRenderer::~SceneRenderer() {
  glDeleteVertexArrays(1, &empty_vertex_array_);
  glDeleteTextures(1, &image_texture_);
}

Result<std::unique_ptr<SceneRenderer>> SceneRenderer::Create() {
  std::unique_ptr<SceneRenderer> renderer(new SceneRenderer());
  for (int index = 0; index < kProgramCount; ++index) {
    const int count = index <= kMaxSources ? index : index - kMaxSources;
    const bool fill = index <= kMaxSources;
    const std::string prelude = "#version 450 core\n#define SOURCE_COUNT " + std::to_string(count) +
                                "\n#define FILL_WITH_MODEL " + (fill ? "1" : "0") + "\n";
    PRESIGHT_ASSIGN_OR_RETURN(
        renderer->programs_[index],
        GlProgram::Build("scene (" + std::to_string(count) + " sources" + (fill ? ", model fill)" : ")"), prelude,
                         kVertexShader, kFragmentShader));
    const GlProgram& program = renderer->programs_[index];
    auto locations = std::make_unique<Locations>();
    locations->clip_from_part = program.Uniform("u_clip_from_part");
    locations->camera_z_from_part = program.Uniform("u_camera_z_from_part");
    locations->part_id = program.Uniform("u_part_id");
    locations->face_base = program.Uniform("u_face_base");
    locations->albedo = program.Uniform("u_albedo");
    locations->has_texture = program.Uniform("u_has_texture");
    locations->uv_scale = program.Uniform("u_uv_scale");
    locations->shading = program.Uniform("u_shading");
    locations->up_in_part = program.Uniform("u_up_in_part");
    locations->light = program.Uniform("u_light");
    glProgramUniform1i(program.id(), program.Uniform("u_albedo_texture"), 0);
    if (count > 0) {
      locations->source_from_part = program.Uniform("u_source_from_part[0]");
      locations->source_present = program.Uniform("u_source_present[0]");
      locations->source_weight = program.Uniform("u_source_weight[0]");
      locations->source_intrinsics = program.Uniform("u_source_intrinsics[0]");
      locations->source_size = program.Uniform("u_source_size[0]");
      locations->source_radial = program.Uniform("u_source_radial[0]");
      locations->source_rational = program.Uniform("u_source_rational[0]");
      locations->source_tangential = program.Uniform("u_source_tangential[0]");
      locations->visibility_intrinsics = program.Uniform("u_visibility_intrinsics[0]");
      locations->visibility_size = program.Uniform("u_visibility_size[0]");
      locations->depth_test = program.Uniform("u_depth_test");
      locations->textured = program.Uniform("u_textured");
      locations->fill_srgb = program.Uniform("u_fill_srgb");
      GLint image_units[kMaxSources];
      GLint visibility_units[kMaxSources];
      for (int k = 0; k < count; ++k) {
        image_units[k] = 1 + k;
        visibility_units[k] = 1 + kMaxSources + k;
      }
      glProgramUniform1iv(program.id(), program.Uniform("u_source_image[0]"), count, image_units);
      glProgramUniform1iv(program.id(), program.Uniform("u_visibility[0]"), count, visibility_units);
    }
    renderer->locations_[index] = std::move(locations);
  }
  PRESIGHT_ASSIGN_OR_RETURN(renderer->image_program_, GlProgram::Build("full-screen image", "#version 450 core\n",
                                                                       kImageVertexShader, kImageFragmentShader));
  glProgramUniform1i(renderer->image_program_.id(), renderer->image_program_.Uniform("u_image"), 0);
  renderer->image_target_size_location_ = renderer->image_program_.Uniform("u_inverse_target_size");
  glCreateVertexArrays(1, &renderer->empty_vertex_array_);
  for (auto& slot : renderer->sources_) slot = std::make_unique<SourceSlot>();
  return renderer;
}

Status SceneRenderer::DrawParts(const model::SceneSnapshot& snapshot, const RenderCamera& camera,
                                const DrawOptions& draw, int program_index, const ProjectiveOptions* projective) {
  const GlProgram& program = programs_[program_index];
  const Locations& at = *locations_[program_index];
  if (draw.write_ids) {
    for (const model::PosedPart& part : snapshot.parts) {
      if (part.mesh == nullptr) continue;
      if (part.part_id > kMaxFacePartId || part.mesh->triangle_count() > kMaxFaceTriangles) {
        return Error(ErrorCode::kInvalidArgument,
                     "part '" + part.name + "' (id " + std::to_string(part.part_id) + ", " +
                         std::to_string(part.mesh->triangle_count()) + " triangles) cannot get face ids: at most id " +
                         std::to_string(kMaxFacePartId) + " and " + std::to_string(kMaxFaceTriangles) + " triangles");
      }
    }
  }
  glUseProgram(program.id());
  SetModelDrawState(draw.cull_back_faces);
  glUniform1i(at.shading, draw.shading == Shading::kHemisphere ? 1 : 0);
  glUniform2f(at.light, draw.ground, draw.sky);

  const Eigen::Matrix4d clip_from_camera = ClipFromCamera(camera.model, camera.near_plane, camera.far_plane);
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const std::vector<model::Material>* materials = snapshot.materials.get();
  const std::vector<model::Texture>* textures = snapshot.textures.get();

  // Nearest parts first, so that the depth test rejects hidden fragments before they are shaded.
  draw_order_.clear();
  for (int i = 0; i < static_cast<int>(snapshot.parts.size()); ++i) {
    const model::PosedPart& part = snapshot.parts[i];
    if (part.mesh == nullptr || part.mesh->triangles.empty()) continue;
    const Eigen::Vector3d centre_in_camera = camera_from_world * part.world_from_part.translation();
    draw_order_.emplace_back(static_cast<float>(centre_in_camera.squaredNorm()), i);
  }
  std::sort(draw_order_.begin(), draw_order_.end());

  float matrix[16];
  float source_matrices[kMaxSources * 16];
  GLint present[kMaxSources];
  for (const auto& [distance, index] : draw_order_) {
    const model::PosedPart& part = snapshot.parts[index];
    const MeshBuffers& buffers = cache_.Mesh(part.mesh);
    const Rigid3 camera_from_part = camera_from_world * part.world_from_part;
    StoreMatrix(clip_from_camera * camera_from_part.ToMatrix(), matrix);
    glUniformMatrix4fv(at.clip_from_part, 1, GL_FALSE, matrix);
    const Eigen::Matrix4d camera_from_part_matrix = camera_from_part.ToMatrix();
    glUniform4f(at.camera_z_from_part, static_cast<float>(camera_from_part_matrix(2, 0)),
                static_cast<float>(camera_from_part_matrix(2, 1)), static_cast<float>(camera_from_part_matrix(2, 2)),
                static_cast<float>(camera_from_part_matrix(2, 3)));
    glUniform1i(at.part_id, part.part_id);
    glUniform1i(at.face_base, draw.write_ids && part.part_id >= 1 ? (part.part_id << kFaceTriangleBits) : 0);
    const Eigen::Vector3d up_in_part = part.world_from_part.rotation().conjugate() * draw.up_in_world;
    glUniform3f(at.up_in_part, static_cast<float>(up_in_part.x()), static_cast<float>(up_in_part.y()),
                static_cast<float>(up_in_part.z()));

    Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);
    float uv_scale = 1.0f;
    unsigned texture = 0;
    if (materials != nullptr && part.material >= 0 && part.material < static_cast<int>(materials->size())) {
      const model::Material& material = (*materials)[part.material];
      albedo = material.albedo;
      uv_scale = material.uv_scale;
      if (textures != nullptr && material.texture >= 0 && material.texture < static_cast<int>(textures->size())) {
        texture = cache_.Texture((*textures)[material.texture]);
      }
    }
    glUniform3f(at.albedo, albedo.x(), albedo.y(), albedo.z());
    glUniform1f(at.uv_scale, uv_scale);
    glUniform1i(at.has_texture, texture != 0 ? 1 : 0);
    if (texture != 0) glBindTextureUnit(0, texture);

    if (projective != nullptr) {
      const bool excluded = std::find(projective->untextured_part_ids.begin(), projective->untextured_part_ids.end(),
                                      part.part_id) != projective->untextured_part_ids.end();
      glUniform1i(at.textured, excluded ? 0 : 1);
      for (int k = 0; k < active_count_; ++k) {
        const SourceSlot& slot = *sources_[active_slots_[k]];
        const Rigid3* world_from_part_then = slot.FindPart(part.part_id);
        present[k] = world_from_part_then != nullptr ? 1 : 0;
        const Rigid3 source_from_part =
            world_from_part_then != nullptr ? slot.camera_from_world * *world_from_part_then : Rigid3();
        StoreMatrix(source_from_part.ToMatrix(), source_matrices + 16 * k);
      }
      glUniformMatrix4fv(at.source_from_part, active_count_, GL_FALSE, source_matrices);
      glUniform1iv(at.source_present, active_count_, present);
    }
    glBindVertexArray(buffers.vertex_array);
    glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  return OkStatus();
}

Status SceneRenderer::DrawModel(const model::SceneSnapshot& snapshot, const RenderCamera& camera,
                                const DrawOptions& options, RenderTarget& target) {
  PRESIGHT_TRY(camera.Validate());
  PRESIGHT_TRY(CheckTargetSize(camera, target));
  target.BindAndClear(options.clear_srgb, options.write_depth, options.write_ids);
  PRESIGHT_TRY(DrawParts(snapshot, camera, options, 0, nullptr));
  ++frames_;
  return OkStatus();
}

Status ValidateSourceImage(const SourceImage& source, std::string_view context) {
  const std::string prefix = context.empty() ? std::string() : std::string(context) + ": ";
  if (source.image.format() != PixelFormat::kRgb8) {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + "a source image must be rgb8, not " + std::string(PixelFormatName(source.image.format())));
  }
  PRESIGHT_TRY(source.camera.Validate());
  if (source.image.width() != source.camera.width || source.image.height() != source.camera.height) {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + "source image size " + SizeText(source.image.width(), source.image.height()) +
                     " differs from its camera's " + SizeText(source.camera.width, source.camera.height));
  }
  if (!source.valid.empty() &&
      (source.valid.width() != source.image.width() || source.valid.height() != source.image.height())) {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + "source mask size " + SizeText(source.valid.width(), source.valid.height()) +
                     " differs from the image size " + SizeText(source.image.width(), source.image.height()));
  }
  return OkStatus();
}

Status SceneRenderer::SetSource(int slot_index, const SourceImage& source,
                                const model::SceneSnapshot& snapshot_at_capture) {
  if (slot_index < 0 || slot_index >= kMaxSources) {
    return Error(ErrorCode::kInvalidArgument,
                 "source slot " + std::to_string(slot_index) + " must be in 0.." + std::to_string(kMaxSources - 1));
  }
  PRESIGHT_TRY(ValidateSourceImage(source));
  if (!(source.weight > 0.0) || !std::isfinite(source.weight)) {
    return Error(ErrorCode::kInvalidArgument,
                 "source weight = " + FormatShortest(source.weight) + " must be positive and finite");
  }
  RenderCamera visibility_camera;
  visibility_camera.model = CoveringPinholeCamera(source.camera);
  visibility_camera.world_from_camera = source.world_from_camera;
  visibility_camera.near_plane = source.near_plane;
  visibility_camera.far_plane = source.far_plane;
  PRESIGHT_TRY(visibility_camera.Validate());

  SourceSlot& slot = *sources_[slot_index];
  slot.filled = false;  // until the new image and its visibility map are complete
  const int width = source.image.width();
  const int height = source.image.height();
  // The image, with the mask in alpha (255 valid, 0 ignored).
  if (slot.image_texture == 0 || slot.width != width || slot.height != height) {
    glDeleteTextures(1, &slot.image_texture);
    glCreateTextures(GL_TEXTURE_2D, 1, &slot.image_texture);
    glTextureStorage2D(slot.image_texture, 1, GL_RGBA8, width, height);
    glTextureParameteri(slot.image_texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(slot.image_texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(slot.image_texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(slot.image_texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    slot.width = width;
    slot.height = height;
  }
  scratch_rgba_.create(height, width, CV_8UC4);
  if (source.valid.empty()) {
    scratch_rgba_.setTo(cv::Scalar::all(255));
    const cv::Mat rgb = source.image.mat();
    const int from_to[6] = {0, 0, 1, 1, 2, 2};
    cv::mixChannels(&rgb, 1, &scratch_rgba_, 1, from_to, 3);
  } else {
    const cv::Mat valid = source.valid.mat() != 0;
    const cv::Mat parts[2] = {source.image.mat(), valid};
    const int from_to[8] = {0, 0, 1, 1, 2, 2, 3, 3};
    cv::mixChannels(parts, 2, &scratch_rgba_, 1, from_to, 4);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTextureSubImage2D(slot.image_texture, 0, 0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, scratch_rgba_.data);
  ++source_uploads_;

  // The visibility map: camera-frame z of the snapshot at capture time.
  const int vw = visibility_camera.model.width;
  const int vh = visibility_camera.model.height;
  if (slot.visibility_framebuffer == 0 || slot.visibility_width != vw || slot.visibility_height != vh) {
    glDeleteTextures(1, &slot.visibility_texture);
    glDeleteRenderbuffers(1, &slot.visibility_depth);
    glDeleteFramebuffers(1, &slot.visibility_framebuffer);
    glCreateTextures(GL_TEXTURE_2D, 1, &slot.visibility_texture);
    glTextureStorage2D(slot.visibility_texture, 1, GL_R32F, vw, vh);
    glTextureParameteri(slot.visibility_texture, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(slot.visibility_texture, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glCreateRenderbuffers(1, &slot.visibility_depth);
    glNamedRenderbufferStorage(slot.visibility_depth, GL_DEPTH_COMPONENT32F, vw, vh);
    glCreateFramebuffers(1, &slot.visibility_framebuffer);
    glNamedFramebufferTexture(slot.visibility_framebuffer, GL_COLOR_ATTACHMENT0, slot.visibility_texture, 0);
    glNamedFramebufferRenderbuffer(slot.visibility_framebuffer, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                   slot.visibility_depth);
    // Fragment output 1 (the surface z) goes to the map; colour and ids are dropped.
    const GLenum buffers[3] = {GL_NONE, GL_COLOR_ATTACHMENT0, GL_NONE};
    glNamedFramebufferDrawBuffers(slot.visibility_framebuffer, 3, buffers);
    if (glCheckNamedFramebufferStatus(slot.visibility_framebuffer, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      slot.filled = false;
      return Error(ErrorCode::kInternal, "the " + SizeText(vw, vh) + " visibility map framebuffer is incomplete");
    }
    slot.visibility_width = vw;
    slot.visibility_height = vh;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, slot.visibility_framebuffer);
  glViewport(0, 0, vw, vh);
  const GLfloat far[4] = {std::numeric_limits<float>::infinity(), 0.0f, 0.0f, 0.0f};
  glClearNamedFramebufferfv(slot.visibility_framebuffer, GL_COLOR, 1, far);
  const GLfloat depth = 0.0f;
  glClearNamedFramebufferfv(slot.visibility_framebuffer, GL_DEPTH, 0, &depth);
  DrawOptions draw;
  draw.shading = Shading::kUnlit;
  draw.write_ids = false;
  PRESIGHT_TRY(DrawParts(snapshot_at_capture, visibility_camera, draw, 0, nullptr));

  slot.weight = source.weight;
  slot.camera = source.camera;
  slot.visibility_camera = visibility_camera.model;
  slot.camera_from_world = source.world_from_camera.Inverse();
  slot.world_from_part_by_id.clear();
  for (const model::PosedPart& part : snapshot_at_capture.parts) {
    slot.world_from_part_by_id.emplace_back(part.part_id, part.world_from_part);
  }
  std::sort(slot.world_from_part_by_id.begin(), slot.world_from_part_by_id.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  slot.filled = true;
  return OkStatus();
}

void SceneRenderer::SetSourceWeight(int slot, double weight) {
  PRESIGHT_CHECK(weight > 0.0 && std::isfinite(weight), "SetSourceWeight: weight must be positive and finite");
  if (slot >= 0 && slot < kMaxSources) sources_[slot]->weight = weight;
}

void SceneRenderer::ClearSource(int slot) {
  if (slot >= 0 && slot < kMaxSources) sources_[slot]->filled = false;
}

bool SceneRenderer::HasSource(int slot) const {
  return slot >= 0 && slot < kMaxSources && sources_[slot]->filled;
}

Status SceneRenderer::DrawProjective(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera,
                                     const ProjectiveOptions& options, RenderTarget& target) {
  PRESIGHT_TRY(camera.Validate());
  PRESIGHT_TRY(CheckTargetSize(camera, target));
  PRESIGHT_TRY(options.Validate());
  active_count_ = 0;
  for (int slot = 0; slot < kMaxSources; ++slot) {
    if (sources_[slot]->filled) active_slots_[active_count_++] = slot;
  }
  const int program_index =
      active_count_ == 0 || options.fill_untextured_with_model ? active_count_ : kMaxSources + active_count_;
  const GlProgram& program = programs_[program_index];
  const Locations& at = *locations_[program_index];
  target.BindAndClear(options.draw.clear_srgb, options.draw.write_depth, options.draw.write_ids);
  glUseProgram(program.id());
  if (active_count_ > 0) {
    float intrinsics[4 * kMaxSources];
    float size[4 * kMaxSources];
    float radial[4 * kMaxSources];
    float rational[4 * kMaxSources];
    float tangential[2 * kMaxSources];
    float visibility_intrinsics[4 * kMaxSources];
    float visibility_size[2 * kMaxSources];
    float weights[kMaxSources];
    for (int k = 0; k < active_count_; ++k) {
      const SourceSlot& slot = *sources_[active_slots_[k]];
      const CameraModel& c = slot.camera;
      const CameraModel& v = slot.visibility_camera;
      const float i4[4] = {static_cast<float>(c.fx), static_cast<float>(c.fy), static_cast<float>(c.cx),
                           static_cast<float>(c.cy)};
      std::copy(i4, i4 + 4, intrinsics + 4 * k);
      const float s4[4] = {static_cast<float>(c.width), static_cast<float>(c.height), 1.0f / c.width, 1.0f / c.height};
      std::copy(s4, s4 + 4, size + 4 * k);
      const Distortion& d = c.distortion;
      const float r4[4] = {static_cast<float>(d.k1), static_cast<float>(d.k2), static_cast<float>(d.k3), 0.0f};
      std::copy(r4, r4 + 4, radial + 4 * k);
      const float q4[4] = {static_cast<float>(d.k4), static_cast<float>(d.k5), static_cast<float>(d.k6), 0.0f};
      std::copy(q4, q4 + 4, rational + 4 * k);
      tangential[2 * k] = static_cast<float>(d.p1);
      tangential[2 * k + 1] = static_cast<float>(d.p2);
      const float v4[4] = {static_cast<float>(v.fx), static_cast<float>(v.fy), static_cast<float>(v.cx),
                           static_cast<float>(v.cy)};
      std::copy(v4, v4 + 4, visibility_intrinsics + 4 * k);
      visibility_size[2 * k] = static_cast<float>(v.width);
      visibility_size[2 * k + 1] = static_cast<float>(v.height);
      weights[k] = static_cast<float>(slot.weight);
      glBindTextureUnit(1 + k, slot.image_texture);
      glBindTextureUnit(1 + kMaxSources + k, slot.visibility_texture);
    }
    glUniform4fv(at.source_intrinsics, active_count_, intrinsics);
    glUniform4fv(at.source_size, active_count_, size);
    glUniform4fv(at.source_radial, active_count_, radial);
    glUniform4fv(at.source_rational, active_count_, rational);
    glUniform2fv(at.source_tangential, active_count_, tangential);
    glUniform4fv(at.visibility_intrinsics, active_count_, visibility_intrinsics);
    glUniform2fv(at.visibility_size, active_count_, visibility_size);
    glUniform1fv(at.source_weight, active_count_, weights);
    glUniform4f(at.depth_test, static_cast<float>(options.depth_tolerance),
                static_cast<float>(options.depth_tolerance_relative), 1e-6f, static_cast<float>(options.min_cos_angle));
    glUniform3f(at.fill_srgb, options.draw.clear_srgb.x(), options.draw.clear_srgb.y(), options.draw.clear_srgb.z());
  }
  PRESIGHT_TRY(DrawParts(snapshot_now, camera, options.draw, program_index, active_count_ > 0 ? &options : nullptr));
  ++frames_;
  return OkStatus();
}

Status SceneRenderer::SetImage(const Image& rgb) {
  if (rgb.format() != PixelFormat::kRgb8 || rgb.empty()) {
    return Error(ErrorCode::kInvalidArgument, "SetImage needs a non-empty rgb8 image, not " +
                                                  std::string(PixelFormatName(rgb.format())) + " " +
                                                  SizeText(rgb.width(), rgb.height()));
  }
  if (image_texture_ == 0 || image_width_ != rgb.width() || image_height_ != rgb.height()) {
    glDeleteTextures(1, &image_texture_);
    glCreateTextures(GL_TEXTURE_2D, 1, &image_texture_);
    glTextureStorage2D(image_texture_, 1, GL_RGBA8, rgb.width(), rgb.height());
    glTextureParameteri(image_texture_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(image_texture_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(image_texture_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(image_texture_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    image_width_ = rgb.width();
    image_height_ = rgb.height();
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(rgb.stride_bytes() / 3));
  glTextureSubImage2D(image_texture_, 0, 0, 0, rgb.width(), rgb.height(), GL_RGB, GL_UNSIGNED_BYTE, rgb.mat().data);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  return OkStatus();
}

Status SceneRenderer::DrawImage(RenderTarget& target) {
  if (image_texture_ == 0) return Error(ErrorCode::kInvalidArgument, "DrawImage before SetImage");
  target.BindAndClear(Eigen::Vector3f::Zero(), false, false);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glUseProgram(image_program_.id());
  glUniform2f(image_target_size_location_, 1.0f / target.width(), 1.0f / target.height());
  glBindTextureUnit(0, image_texture_);
  glBindVertexArray(empty_vertex_array_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  return OkStatus();
}

RendererStats SceneRenderer::stats() const {
  RendererStats stats;
  stats.resources = cache_.counts();
  stats.source_uploads = source_uploads_;
  stats.frames = frames_;
  return stats;
}

}  // namespace presight::render
