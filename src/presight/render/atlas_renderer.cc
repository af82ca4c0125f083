#include "presight/render/atlas_renderer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "presight/image/colour.h"
#include "presight/util/text.h"

namespace presight::render {
namespace {

// Gutter texels take the colour of the nearest chart texel within this many texels.
constexpr int kRedirectRadius = 3;

// A part's unseen texels are resolved again with its fill gain once the gain moved by more than this (in
// any channel, relative) from the gain they show: less changes an 8-bit value by at most one level in
// the upper half of the range, and the estimate itself moves by about that much from one image to the next.
constexpr float kFillGainTolerance = 0.01f;

// The occlusion cut (set_draw_occlusion_cut): occluders are planar faces of at least kMinOccluderArea [m^2] whose
// image covers at least kMinOccluderImageFraction of the target; the hidden region lies kOcclusionMarginPx inside
// the face's image and kOcclusionDepthMargin [m] behind its plane.
constexpr double kMinOccluderArea = 0.04;
constexpr double kMinOccluderImageFraction = 0.02;
// A part is cut when its bounds' image covers at least this fraction of the target (the cut of a small part
// costs more on the CPU than the rasterizer saves).
constexpr double kMinReceiverImageFraction = 0.01;
constexpr double kOcclusionMarginPx = 2.0;
constexpr double kOcclusionDepthMargin = 1e-3;
static_assert(sizeof(CutVertex) == 8 * sizeof(float), "CutVertex is the interleaved vertex layout");

// The irradiance model of photometry/irradiance_model.h, for the vertex shaders that relight moved
// parts: Relight(a_position, a_normal, from, to) is (H(to) / H(from))^(1/gamma), clamped to [1/4, 4],
// with the vertex carried to the world by the two part poses; 1 where u_relight is 0.
constexpr const char* kRelightGlsl = R"(
#define MAX_LAMPS 8
uniform int u_relight;
uniform vec4 u_lamp_position[MAX_LAMPS];  // world
uniform vec4 u_lamp_axis[MAX_LAMPS];      // world emission axis, w: spot inner half angle
uniform vec4 u_lamp_power[MAX_LAMPS];     // W/sr, w: spot outer half angle
uniform vec3 u_ambient;
uniform float u_irradiance_floor;
uniform float u_inverse_gamma;
uniform mat4 u_world_from_part;       // where the part is (t_r in the bake, t_p in the draw)
uniform mat4 u_world_from_reference;  // the part at its reference pose
// Lamp l's term; its kind (0 point, 1 spot, 2 area) is a constant of the program (LAMP_TERMS, written from the
// model's lamps), so that only its own branch is compiled: llvmpipe runs both sides of a branch on a uniform.
vec3 LampTerm(int l, int kind, vec3 x, vec3 n) {
  vec3 d = u_lamp_position[l].xyz - x;
  float r2 = max(dot(d, d), 1e-4);
  vec3 to_lamp = d * inversesqrt(r2);
  float cos_lamp = -dot(u_lamp_axis[l].xyz, to_lamp);
  float f = 1.0;
  if (kind == 2) {
    f = max(cos_lamp, 0.0);
  } else if (kind == 1) {
    float angle = acos(clamp(cos_lamp, -1.0, 1.0));
    float inner = u_lamp_axis[l].w, outer = u_lamp_power[l].w;
    float t = outer > inner ? clamp((outer - angle) / (outer - inner), 0.0, 1.0) : (angle < outer ? 1.0 : 0.0);
    f = t * t * (3.0 - 2.0 * t);
  }
  return u_lamp_power[l].rgb * (f * max(dot(n, to_lamp), 0.0) / r2);
}
vec3 Irradiance(vec3 x, vec3 n) {
  vec3 h = u_ambient;
  LAMP_TERMS
  return max(h, vec3(u_irradiance_floor));
}
// (H now / h_from)^(1/gamma) for a vertex at world point x with world normal n, h_from its H where it was.
vec3 RelightFrom(vec3 h_from, vec3 x, vec3 n) {
  return pow(clamp(Irradiance(x, n) / h_from, vec3(0.25), vec3(4.0)), vec3(u_inverse_gamma));
}
// (H at the part's `to` pose / H at its `from` pose)^(1/gamma) for this vertex.
vec3 Relight(vec3 position, vec3 normal, mat4 from, mat4 to) {
  if (u_relight == 0) return vec3(1.0);
  vec3 h_from = Irradiance((from * vec4(position, 1.0)).xyz, normalize(mat3(from) * normal));
  return RelightFrom(h_from, (to * vec4(position, 1.0)).xyz, normalize(mat3(to) * normal));
}
)";

// Texture space: the atlas coordinates (u, v) in [0, 1] are the window position; v grows with the row.
// The bake stores a moved part's texels carried from where it was (t_r) to its reference pose.
constexpr const char* kBakeVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_source_from_part;
out vec3 v_position_in_source;
out vec3 v_normal_in_source;
out vec3 v_relight;
void main() {
  v_position_in_source = (u_source_from_part * vec4(a_position, 1.0)).xyz;
  v_normal_in_source = mat3(u_source_from_part) * a_normal;
  v_relight = Relight(a_position, a_normal, u_world_from_part, u_world_from_reference);
  gl_Position = vec4(a_uv * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char* kBakeFragmentShader = R"(
in vec3 v_position_in_source;
in vec3 v_normal_in_source;
in vec3 v_relight;
layout(location = 0) out vec4 o_sum;  // (w c, w), added to the accumulation (older terms scaled)
uniform sampler2D u_source_image;     // RGBA8, the mask in alpha
uniform sampler2D u_visibility;       // R32F camera-frame z at t_r
uniform vec4 u_intrinsics;            // fx, fy, cx, cy
uniform vec4 u_size;                  // width, height, 1 / width, 1 / height
uniform vec4 u_radial;                // k1, k2, k3, 0
uniform vec4 u_rational;              // k4, k5, k6, 0
uniform vec2 u_tangential;            // p1, p2
uniform vec4 u_visibility_intrinsics;
uniform vec2 u_visibility_size;
uniform vec4 u_depth_test;  // absolute tolerance, relative tolerance, near plane, min cos angle
uniform int u_margin;
uniform int u_sharp;  // 1: Catmull-Rom lookup where its 4 x 4 pixels allow, 0: bilinear

// The depth of the texel's tangent plane along the ray through visibility-map pixel t, compared with
// what the map holds there: -1 something in front, +1 the surface ends (something behind), 0 the same.
int Compare(ivec2 t, vec3 n, float plane) {
  vec4 vi = u_visibility_intrinsics;
  vec3 ray = vec3((vec2(t) - vi.zw) / vi.xy, 1.0);
  float denom = dot(n, ray);
  float z_plane = denom < -1e-4 ? plane / denom : v_position_in_source.z;
  float z_visible = texelFetch(u_visibility, t, 0).r;
  float tolerance = u_depth_test.x + u_depth_test.y * z_plane;
  return z_visible < z_plane - tolerance ? -1 : (z_visible > z_plane + tolerance ? 1 : 0);
}

// The source image at `pixel` (pixel centres at integers) through the Catmull-Rom spline: sharper than
// bilinear, so that the bake and the display's bilinear lookup together blur about as much as one
// bilinear resampling. Alpha is the smallest mask value of the 16 pixels.
vec4 CatmullRom(vec2 pixel) {
  vec2 base = floor(pixel);
  vec2 f = pixel - base;
  vec2 w[4];
  w[0] = f * (-0.5 + f * (1.0 - 0.5 * f));
  w[1] = 1.0 + f * f * (-2.5 + 1.5 * f);
  w[2] = f * (0.5 + f * (2.0 - 1.5 * f));
  w[3] = f * f * (-0.5 + 0.5 * f);
  ivec2 b = ivec2(base) - 1;
  ivec2 last = ivec2(u_size.xy) - 1;
  vec3 sum = vec3(0.0);
  float alpha = 1.0;
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) {
      vec4 c = texelFetch(u_source_image, clamp(b + ivec2(i, j), ivec2(0), last), 0);
      sum += (w[i].x * w[j].y) * c.rgb;
      alpha = min(alpha, c.a);
    }
  }
  return vec4(clamp(sum, 0.0, 1.0), alpha);
}

void main() {
  vec3 p = v_position_in_source;
  if (p.z <= u_depth_test.z) discard;
  vec3 n = normalize(v_normal_in_source);
  float cos_angle = -dot(n, normalize(p));
  if (cos_angle < u_depth_test.w) discard;
  vec2 xy = p.xy / p.z;
  vec4 vi = u_visibility_intrinsics;
  vec2 at = vi.xy * xy + vi.zw;
  ivec2 nearest = ivec2(floor(at + 0.5));
  ivec2 low = ivec2(floor(at));
  ivec2 size = ivec2(u_visibility_size);
  if (any(lessThan(min(nearest, low) - u_margin, ivec2(0))) ||
      any(greaterThanEqual(max(nearest, low + 1) + u_margin, size))) discard;
  float plane = dot(n, p);
  for (int dy = -u_margin; dy <= u_margin; ++dy) {
    for (int dx = -u_margin; dx <= u_margin; ++dx) {
      if (Compare(nearest + ivec2(dx, dy), n, plane) < 0) discard;
    }
  }
  // Over the 2 x 2 pixels of the bilinear lookup, the surface does not end; the spline is used where it
  // does not end over all 4 x 4 (and the bilinear lookup elsewhere).
  for (int k = 0; k < 4; ++k) {
    if (Compare(low + ivec2(k & 1, k >> 1), n, plane) != 0) discard;
  }
  bool spline = u_sharp != 0 && all(greaterThanEqual(low - 1, ivec2(0))) && all(lessThan(low + 2, size));
  for (int k = 0; spline && k < 16; ++k) {
    ivec2 o = ivec2(k & 3, k >> 2) - 1;
    if ((o.x == 0 || o.x == 1) && (o.y == 0 || o.y == 1)) continue;
    spline = Compare(low + o, n, plane) == 0;
  }
  float r2 = dot(xy, xy);
  vec4 kr = u_radial;
  vec4 kq = u_rational;
  vec2 pt = u_tangential;
  float radial = (1.0 + r2 * (kr.x + r2 * (kr.y + r2 * kr.z))) / (1.0 + r2 * (kq.x + r2 * (kq.y + r2 * kq.z)));
  vec2 d = xy * radial + vec2(2.0 * pt.x * xy.x * xy.y + pt.y * (r2 + 2.0 * xy.x * xy.x),
                              pt.x * (r2 + 2.0 * xy.y * xy.y) + 2.0 * pt.y * xy.x * xy.y);
  vec2 pixel = u_intrinsics.xy * d + u_intrinsics.zw;
  if (pixel.x < 0.0 || pixel.y < 0.0 || pixel.x > u_size.x - 1.0 || pixel.y > u_size.y - 1.0) discard;
  vec4 colour = texture(u_source_image, (pixel + 0.5) * u_size.zw);
  if (colour.a < 0.999) discard;
  if (spline) {
    vec4 sharp = CatmullRom(pixel);
    if (sharp.a >= 0.999) colour = sharp;
  }
  float w = cos_angle / p.z;
  o_sum = vec4(w * colour.rgb * v_relight, w);
}
)";

// Writes zero over a part's charts (Forget).
constexpr const char* kClearVertexShader = R"(
layout(location = 2) in vec2 a_uv;
void main() { gl_Position = vec4(a_uv * 2.0 - 1.0, 0.0, 1.0); }
)";
constexpr const char* kClearFragmentShader = R"(
layout(location = 0) out vec4 o_sum;
void main() { o_sum = vec4(0.0); }
)";

// The model view in texture space: the fill meshes carry atlas coordinates in position.xy and the
// source mesh's texture coordinates in uv.
constexpr const char* kFillVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
out vec3 v_normal_in_part;
out vec2 v_uv;
void main() {
  v_normal_in_part = a_normal;
  v_uv = a_uv;
  gl_Position = vec4(a_position.xy * 2.0 - 1.0, 0.0, 1.0);
}
)";
constexpr const char* kFillFragmentShader = R"(
in vec3 v_normal_in_part;
in vec2 v_uv;
layout(location = 0) out vec4 o_colour;
uniform vec3 u_albedo;  // linear
uniform int u_has_texture;
uniform sampler2D u_albedo_texture;
uniform float u_uv_scale;
uniform int u_shading;
uniform vec3 u_up_in_part;
uniform vec2 u_light;  // ground, sky
uniform uint u_owner;  // the part's index in the atlas + 1
layout(location = 1) out uint o_owner;
vec3 EncodeSrgb(vec3 linear) {
  linear = clamp(linear, 0.0, 1.0);
  vec3 low = linear * 12.92;
  vec3 high = 1.055 * pow(linear, vec3(1.0 / 2.4)) - 0.055;
  return mix(high, low, lessThanEqual(linear, vec3(0.0031308)));
}
void main() {
  vec3 albedo = u_albedo;
  if (u_has_texture != 0) albedo *= texture(u_albedo_texture, v_uv * u_uv_scale).rgb;
  if (u_shading == 1) {
    float t = 0.5 + 0.5 * dot(normalize(v_normal_in_part), u_up_in_part);
    albedo *= mix(u_light.x, u_light.y, t);
  }
  o_colour = vec4(EncodeSrgb(albedo), 1.0);  // alpha: a chart covers the texel
  o_owner = u_owner;
}
)";

constexpr const char* kFullScreenVertexShader = R"(
void main() {
  vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
)";
// A texel no image saw holds the model's colour times its part's fill gain (the owner of the chart texel
// it takes its colour from: a chart's resolve rectangle reaches into its neighbours' texels).
// With REGAIN, a part's fill gain applied again (ResolveParts): of the texels it owns, only those that show the
// model's colour (alpha 0) are written, as the resolve would write them; seen and inferred texels are left as
// they are, since the gain does not change them and the resolve and inference would give them what they hold.
// The display atlas is then both the target and read, each fragment reading only its own texel after a texture
// barrier; where two charts' rectangles overlap, a texel written twice gets the same value both times, which
// leaves its alpha, the only thing read, as it was.
constexpr const char* kResolveFragmentShader = R"(
uniform sampler2D u_accumulation;  // alpha: sum of weights, -1 outside the charts
uniform sampler2D u_model_fill;
uniform usampler2D u_redirect;
uniform usampler2D u_owner;  // the part's index in the atlas + 1, 0 outside the charts
uniform sampler2D u_gains;   // the fill gain applied to each owner's unseen texels (1 for owner 0)
uniform uint u_only_owner;   // not 0: only the texels that take their colour from this owner's are written
#if REGAIN
uniform sampler2D u_display;
#endif
layout(location = 0) out vec4 o_colour;
void main() {
  ivec2 at = ivec2(texelFetch(u_redirect, ivec2(gl_FragCoord.xy), 0).xy);
  uint owner = texelFetch(u_owner, at, 0).r;
  if (u_only_owner != 0u && owner != u_only_owner) discard;
  vec4 sum = texelFetch(u_accumulation, at, 0);
#if REGAIN
  // Seen (or outside the charts), or inferred.
  if (sum.a != 0.0 || texelFetch(u_display, ivec2(gl_FragCoord.xy), 0).a != 0.0) discard;
#endif
  if (sum.a > 0.0) {
    o_colour = vec4(clamp(sum.rgb / sum.a, 0.0, 1.0), 1.0);
  } else {
    vec3 gain = texelFetch(u_gains, ivec2(int(owner), 0), 0).rgb;
    o_colour = vec4(clamp(texelFetch(u_model_fill, at, 0).rgb * gain, 0.0, 1.0), 0.0);
  }
}
)";

// Inference (AtlasBakeOptions::infer_radius), a pass after the resolve over the same texels (so that the
// resolve stays three lookups, and radius 0 costs nothing): only chart texels no image saw go on past
// the first two lookups. On llvmpipe its cost grows with the number of such texels in the baked charts'
// rectangles (docs/benchmarks.md); a walk that stops at its first hit costs less there than the same
// walk unrolled into straight-line code.
constexpr const char* kInferFragmentShader = R"(
uniform sampler2D u_accumulation;  // alpha: sum of weights, -1 outside the charts
uniform usampler2D u_redirect;
uniform int u_infer_radius;  // [texels] AtlasBakeOptions::infer_radius
// Beyond the first texels the walk strides: at most 2 gutter + 1, so that it cannot step over the free
// texels between two charts.
uniform int u_infer_stride;
layout(location = 0) out vec4 o_colour;
// The accumulation at q; outside the atlas, as outside the charts.
vec4 Accumulated(ivec2 q, ivec2 size) {
  return any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size)) ? vec4(0.0, 0.0, 0.0, -1.0)
                                                                       : texelFetch(u_accumulation, q, 0);
}
const ivec2 kDirections[8] = ivec2[8](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1), ivec2(1, 1),
                                      ivec2(-1, 1), ivec2(1, -1), ivec2(-1, -1));
uniform usampler2D u_owner;
uniform uint u_only_owner;  // as in the resolve
void main() {
  ivec2 at = ivec2(texelFetch(u_redirect, ivec2(gl_FragCoord.xy), 0).xy);
  if (u_only_owner != 0u && texelFetch(u_owner, at, 0).r != u_only_owner) discard;
  vec4 sum = texelFetch(u_accumulation, at, 0);
  if (sum.a != 0.0) discard;  // seen (or outside the charts): the resolve's colour stands
  // A chart texel no image saw: the nearest seen texels of its chart (a triangle: convex, so a straight
  // walk leaves it once, into the gutter) along 8 directions, weighted by 1 / distance.
  vec3 inferred = vec3(0.0);
  float weight = 0.0;
  ivec2 size = textureSize(u_accumulation, 0);
  for (int d = 0; d < 8; ++d) {
    ivec2 step = kDirections[d];
    int previous = 0;  // the last step that found an unseen texel of the chart
    int s = 1;
    vec4 v = vec4(0.0);
    for (; s <= u_infer_radius; s += (s < 2 ? 1 : u_infer_stride)) {
      v = Accumulated(at + s * step, size);
      if (v.a != 0.0) break;
      previous = s;
    }
    if (v.a == 0.0) continue;  // unseen as far as the walk went
    // Off the chart or seen at s: the first texel that is either lies in (previous, s], at most 3
    // texels back (looked up after the walk: llvmpipe runs a loop's body for a whole group of pixels on
    // every turn any of them takes).
    int hit = s;
    vec4 c3 = s - 3 > previous ? Accumulated(at + (s - 3) * step, size) : vec4(0.0);
    vec4 c2 = s - 2 > previous ? Accumulated(at + (s - 2) * step, size) : vec4(0.0);
    vec4 c1 = s - 1 > previous ? Accumulated(at + (s - 1) * step, size) : vec4(0.0);
    if (c3.a != 0.0) {
      v = c3;
      hit = s - 3;
    } else if (c2.a != 0.0) {
      v = c2;
      hit = s - 2;
    } else if (c1.a != 0.0) {
      v = c1;
      hit = s - 1;
    }
    if (v.a > 0.0) {
      float w = 1.0 / (float(hit) * (d < 4 ? 1.0 : 1.41421356));
      inferred += w * clamp(v.rgb / v.a, 0.0, 1.0);
      weight += w;
    }
  }
  if (weight == 0.0) discard;  // nothing seen near: the model's colour stands
  o_colour = vec4(inferred / weight, 0.5);
}
)";

// The resolve over chart rectangles (atlas coordinates in a_uv).
constexpr const char* kRectVertexShader = R"(
layout(location = 2) in vec2 a_uv;
void main() { gl_Position = vec4(a_uv * 2.0 - 1.0, 0.0, 1.0); }
)";

// The visibility map: camera-frame z.
constexpr const char* kDepthVertexShader = R"(
layout(location = 0) in vec3 a_position;
uniform mat4 u_clip_from_part;
uniform vec4 u_camera_z_from_part;
out float v_z;
void main() {
  v_z = dot(u_camera_z_from_part.xyz, a_position) + u_camera_z_from_part.w;
  gl_Position = u_clip_from_part * vec4(a_position, 1.0);
}
)";
constexpr const char* kDepthFragmentShader = R"(
in float v_z;
layout(location = 0) out vec4 o_z;
void main() { o_z = vec4(v_z, 0.0, 0.0, 0.0); }
)";

// The draw carries a moved part's texels from its reference pose to where it is now.
// The draw is compiled per variant (AtlasRenderer::DrawProgram, built when first used): RELIGHT carries the relighting
// factor of a moved part, CONSTANT draws a part the atlas does not hold in one colour, SURFACE writes the camera depth,
// the weight and the ids besides the colour (an operator's screen needs colour alone), FILL_WITH_MODEL shows the
// model's own colour where no image saw a texel (the display atlas holds it times its part's fill gain). The batch of
// parts drawn in one call is drawn with the plain variant, its vertices in the world (u_clip_from_part is then the
// clip-from-world matrix). On llvmpipe every varying and output costs per fragment, so each draw carries only what it
// uses.
constexpr const char* kDrawVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_clip_from_part;
#if !CONSTANT
out vec2 v_uv;
#endif
#if SURFACE
uniform vec4 u_camera_z_from_part;
out float v_z;
#endif
#if RELIGHT
out vec3 v_relight;
#endif
#if MOVING
layout(location = 3) in float a_slot;
layout(location = 4) in vec3 a_reference_irradiance;
layout(std140, binding = 0) uniform MovingParts {
  mat4 u_world_from_slot[MOVING_SLOTS];
};
#endif
void main() {
#if !CONSTANT
  v_uv = a_uv;
#endif
#if MOVING
  mat4 world_from_part = u_world_from_slot[int(a_slot)];
  vec4 world = world_from_part * vec4(a_position, 1.0);
#if RELIGHT
  v_relight = RelightFrom(a_reference_irradiance, world.xyz, normalize(mat3(world_from_part) * a_normal));
#endif
  gl_Position = u_clip_from_part * world;
#else
#if RELIGHT
  v_relight = Relight(a_position, a_normal, u_world_from_reference, u_world_from_part);
#endif
#if SURFACE
  v_z = dot(u_camera_z_from_part.xyz, a_position) + u_camera_z_from_part.w;
#endif
  gl_Position = u_clip_from_part * vec4(a_position, 1.0);
#endif
}
)";
constexpr const char* kDrawFragmentShader = R"(
layout(early_fragment_tests) in;
layout(location = 0) out vec4 o_colour;
#if CONSTANT
uniform vec3 u_constant;  // sRGB colour of a part the atlas does not hold
#else
in vec2 v_uv;
uniform sampler2D u_atlas;
#endif
#if RELIGHT
in vec3 v_relight;
#endif
#if SURFACE
in float v_z;
layout(location = 1) out vec2 o_surface;
layout(location = 2) out ivec2 o_ids;
uniform int u_part_id;
uniform int u_face_base;
#endif
#if !FILL_WITH_MODEL
uniform vec3 u_clear;
#endif
void main() {
#if CONSTANT
  vec4 t = vec4(u_constant, 0.0);
#else
  vec4 t = texture(u_atlas, v_uv);
#endif
#if RELIGHT
  t.rgb *= v_relight;
#endif
  // Alpha: the filtered alpha of the texels, 1 where texels an image saw (alpha 1) make it, 1/2 where inferred
  // texels (alpha 1/2) do, 0 where only texels that hold the model's colour do, and what the filter mixes between
  // (RenderTarget::ReadSeenMask and ReadTexturedMask read more than 3/4 as seen, more than 0 as textured).
#if FILL_WITH_MODEL
  o_colour = t;  // the target's 8-bit store clamps a relit colour
#else
  o_colour = vec4(t.a > 0.0 ? t.rgb : u_clear, t.a);
#endif
#if SURFACE
  o_surface = vec2(v_z, t.a);
  o_ids = ivec2(u_part_id, u_face_base == 0 ? 0 : (u_face_base | gl_PrimitiveID));
#endif
}
)";

// Whether two poses agree to well below what float vertices resolve (a part of the batch is drawn there).
bool SamePose(const Rigid3& a, const Rigid3& b) {
  return (a.translation() - b.translation()).norm() <= 1e-9 && a.rotation().angularDistance(b.rotation()) <= 1e-9;
}

// [px^2] The area of the bounding rectangle of the corners' images, clipped to the image; the whole image when a
// corner lies behind the camera.
double BoundsImageArea(const std::array<Eigen::Vector3d, 8>& corners, const RenderCamera& camera) {
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const CameraModel& m = camera.model;
  Eigen::AlignedBox2d image;
  for (const Eigen::Vector3d& corner : corners) {
    const Eigen::Vector3d q = camera_from_world * corner;
    if (!(q.z() > camera.near_plane)) return static_cast<double>(m.width) * m.height;
    image.extend(m.NormalizedToPixel(q.head<2>() / q.z()));
  }
  const Eigen::AlignedBox2d clipped = image.intersection(
      Eigen::AlignedBox2d(Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(m.width - 0.5, m.height - 0.5)));
  return clipped.isEmpty() ? 0.0 : clipped.volume();
}

bool Contains(const std::vector<int>& ids, int id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

void StoreMatrix(const Eigen::Matrix4d& m, float* out) {
  const Eigen::Matrix4f f = m.cast<float>();
  std::copy(f.data(), f.data() + 16, out);
}

void SetMatrix(const GlProgram& program, const char* name, const Eigen::Matrix4d& m) {
  float matrix[16];
  StoreMatrix(m, matrix);
  glProgramUniformMatrix4fv(program.id(), program.Uniform(name), 1, GL_FALSE, matrix);
}

void SetZRow(const GlProgram& program, const Eigen::Matrix4d& camera_from_part) {
  glProgramUniform4f(program.id(), program.Uniform("u_camera_z_from_part"), static_cast<float>(camera_from_part(2, 0)),
                     static_cast<float>(camera_from_part(2, 1)), static_cast<float>(camera_from_part(2, 2)),
                     static_cast<float>(camera_from_part(2, 3)));
}

unsigned MakeTexture(GLenum format, int width, int height, GLenum filter) {
  unsigned texture = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &texture);
  glTextureStorage2D(texture, 1, format, width, height);
  glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, filter);
  glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, filter);
  glTextureParameteri(texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return texture;
}

Result<unsigned> MakeFramebuffer(unsigned texture, const std::string& what) {
  unsigned framebuffer = 0;
  glCreateFramebuffers(1, &framebuffer);
  glNamedFramebufferTexture(framebuffer, GL_COLOR_ATTACHMENT0, texture, 0);
  if (glCheckNamedFramebufferStatus(framebuffer, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    glDeleteFramebuffers(1, &framebuffer);
    return Error(ErrorCode::kInternal, "the " + what + " framebuffer is incomplete");
  }
  return framebuffer;
}

// Texture-space drawing: no depth test, no culling (charts do not overlap).
void BeginTextureSpace(unsigned framebuffer, int width, int height) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
}

// Whether any of the mesh's bounds can be seen by `camera` (a conservative frustum test of the 8 corners).
bool MayBeInView(const Eigen::AlignedBox3d& bounds, const Rigid3& camera_from_part, const CameraModel& camera,
                 double near_plane) {
  int left = 0, right = 0, top = 0, bottom = 0, behind = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p = camera_from_part * bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner));
    if (p.z() < near_plane) {
      ++behind;
      continue;
    }
    const double u = camera.fx * p.x() / p.z() + camera.cx;
    const double v = camera.fy * p.y() / p.z() + camera.cy;
    left += u < -1.0;
    right += u > camera.width;
    top += v < -1.0;
    bottom += v > camera.height;
  }
  return behind < 8 && left < 8 && right < 8 && top < 8 && bottom < 8;
}

}  // namespace

Status AtlasBakeOptions::Validate() const {
  if (!(depth_tolerance >= 0.0) || !std::isfinite(depth_tolerance)) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: depth_tolerance = " + FormatShortest(depth_tolerance) + " must be finite and non-negative");
  }
  if (!(depth_tolerance_relative >= 0.0) || !std::isfinite(depth_tolerance_relative)) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: depth_tolerance_relative = " + FormatShortest(depth_tolerance_relative) +
                     " must be finite and non-negative");
  }
  if (!(min_cos_angle >= 0.0 && min_cos_angle <= 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: min_cos_angle = " + FormatShortest(min_cos_angle) + " must be in [0, 1]");
  }
  if (occluder_margin < 0 || occluder_margin > 4) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: occluder_margin = " + std::to_string(occluder_margin) + " must be in 0..4");
  }
  if (!(older_weight > 0.0 && older_weight <= 1.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: older_weight = " + FormatShortest(older_weight) + " must be in (0, 1]");
  }
  if (infer_radius < 0 || infer_radius > 64) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas: infer_radius = " + std::to_string(infer_radius) + " must be in 0..64");
  }
  return OkStatus();
}

AtlasRenderer::~AtlasRenderer() {
  const unsigned textures[] = {accumulation_, display_, model_fill_,     redirect_,
                               owner_,        gains_,   source_texture_, visibility_texture_};
  glDeleteTextures(static_cast<GLsizei>(std::size(textures)), textures);
  const unsigned framebuffers[] = {accumulation_framebuffer_, display_framebuffer_, visibility_framebuffer_};
  glDeleteFramebuffers(static_cast<GLsizei>(std::size(framebuffers)), framebuffers);
  glDeleteRenderbuffers(1, &visibility_depth_);
  glDeleteVertexArrays(1, &empty_vertex_array_);
  glDeleteVertexArrays(1, &batch_vertex_array_);
  glDeleteVertexArrays(1, &cut_vertex_array_);
  glDeleteVertexArrays(1, &moving_vertex_array_);
  const unsigned buffers[] = {batch_vertex_buffer_, batch_index_buffer_, cut_vertex_buffer_, moving_vertex_buffer_,
                              moving_uniform_buffer_};
  glDeleteBuffers(static_cast<GLsizei>(std::size(buffers)), buffers);
}

Status AtlasRenderer::BuildBatch(const model::SceneSnapshot& reference) {
  std::vector<float> vertices;
  std::vector<float> moving_vertices;  // 12 floats each: the cache's 8, the slot, H at the reference pose
  std::vector<unsigned> indices;
  GLint block_size = 0;
  glGetIntegerv(GL_MAX_UNIFORM_BLOCK_SIZE, &block_size);
  const int max_slots = std::max(0, block_size) / static_cast<int>(16 * sizeof(float));
  const float irradiance_floor = IrradianceFloor();
  for (const model::PosedPart& part : reference.parts) {
    const photometry::AtlasPartLayout* layout = atlas_.Find(part.part_id);
    if (layout == nullptr || source_mesh_of_part_.count(part.part_id) == 0 || batch_parts_.count(part.part_id) != 0) {
      continue;
    }
    // The layout mesh carried into the world.
    model::TriangleMesh mesh;
    mesh.Append(*layout->mesh, part.world_from_part);
    const auto base = static_cast<unsigned>(vertices.size() / 8);
    BatchPart& batched = batch_parts_[part.part_id];
    batched = {static_cast<int>(indices.size()), 3 * mesh.triangle_count(), part.world_from_part};
    BatchGeometry& geometry = batch_geometry_[part.part_id];
    const Eigen::AlignedBox3d bounds = mesh.Bounds();
    for (int c = 0; c < 8; ++c) geometry.corners[c] = bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (closed_parts_.count(part.part_id) != 0) geometry.faces = FindPlanarFaces(mesh, kMinOccluderArea);
    AppendInterleavedVertices(mesh, vertices);
    if (moving_slots_ < max_slots) {
      batched.slot = moving_slots_++;
      const auto first = static_cast<std::ptrdiff_t>(moving_vertices.size());
      AppendInterleavedVertices(*layout->mesh, moving_vertices, {static_cast<float>(batched.slot), 1.0f, 1.0f, 1.0f});
      PRESIGHT_CHECK(moving_vertices.size() - first == 12 * mesh.positions.size());
      // H at the reference pose (1 without relighting, which does not read it).
      if (relight_) {
        for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
          const Eigen::Vector3f h =
              irradiance_.Irradiance(mesh.positions[v].cast<double>(), mesh.normals[v].cast<double>().normalized())
                  .cwiseMax(irradiance_floor);
          for (int c = 0; c < 3; ++c) moving_vertices[first + 12 * v + 9 + c] = h[c];
        }
      }
    }
    for (const Eigen::Vector3i& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        indices.push_back(base + static_cast<unsigned>(t[k]));
        geometry.triangles.push_back({mesh.positions[t[k]], mesh.normals[t[k]], mesh.uvs[t[k]]});
      }
    }
  }
  if (batch_parts_.empty()) return OkStatus();
  // The parts' vertices in the cache's layout.
  const auto buffer = [](const auto& data) {
    unsigned name = 0;
    glCreateBuffers(1, &name);
    glNamedBufferStorage(name, static_cast<GLsizeiptr>(data.size() * sizeof(data[0])), data.data(), 0);
    return name;
  };
  batch_vertex_buffer_ = buffer(vertices);
  batch_index_buffer_ = buffer(indices);
  batch_vertex_array_ = MakeInterleavedVertexArray(batch_vertex_buffer_, batch_index_buffer_);
  glCreateBuffers(1, &cut_vertex_buffer_);
  cut_vertex_array_ = MakeInterleavedVertexArray(cut_vertex_buffer_, 0);
  if (moving_slots_ > 0) {
    moving_vertex_buffer_ = buffer(moving_vertices);
    moving_vertex_array_ = MakeInterleavedVertexArray(moving_vertex_buffer_, batch_index_buffer_, 4);
    for (const auto& [attribute, size, offset] : {std::tuple{3u, 1, 8}, std::tuple{4u, 3, 9}}) {
      glEnableVertexArrayAttrib(moving_vertex_array_, attribute);
      glVertexArrayAttribFormat(moving_vertex_array_, attribute, size, GL_FLOAT, GL_FALSE,
                                static_cast<GLuint>(offset * sizeof(float)));
      glVertexArrayAttribBinding(moving_vertex_array_, attribute, 0);
    }
    moving_matrices_.assign(16 * static_cast<std::size_t>(moving_slots_), 0.0f);
    glCreateBuffers(1, &moving_uniform_buffer_);
  }
  if (const GLenum error = glGetError(); error != GL_NO_ERROR) {
    return Error(ErrorCode::kInternal, StringPrintf("atlas renderer: the batch's buffers (GL error 0x%x)", error));
  }
  return OkStatus();
}

Result<std::unique_ptr<AtlasRenderer>> AtlasRenderer::Create(photometry::TextureAtlas atlas,
                                                             const model::SceneSnapshot& reference,
                                                             const DrawOptions& model_shading,
                                                             const AtlasRelighting& relighting) {
  if (atlas.width < 1 || atlas.height < 1 || atlas.parts.empty()) {
    return Error(ErrorCode::kInvalidArgument, "atlas renderer: the atlas is empty");
  }
  if (!(relighting.gamma > 0.0) || !std::isfinite(relighting.gamma)) {
    return Error(ErrorCode::kInvalidArgument,
                 "atlas renderer: relighting gamma = " + FormatShortest(relighting.gamma) + " must be positive");
  }
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  if (atlas.width > max_size || atlas.height > max_size) {
    return Error(ErrorCode::kInvalidArgument, "atlas renderer: the atlas " + SizeText(atlas.width, atlas.height) +
                                                  " exceeds the driver's texture size " + std::to_string(max_size));
  }
  std::unique_ptr<AtlasRenderer> r(new AtlasRenderer());
  r->atlas_ = std::move(atlas);
  if (relighting.enabled) {
    r->irradiance_ = photometry::IrradianceModel::FromSnapshot(reference);
    r->relight_ = !r->irradiance_.lamps().empty();
    r->gamma_ = relighting.gamma;
    for (const model::PosedPart& part : reference.parts) r->reference_pose_.emplace(part.part_id, part.world_from_part);
  }
  const std::string version = "#version 450 core\n";
  const std::string bake_vertex = std::string(kRelightGlsl) + kBakeVertexShader;
  PRESIGHT_ASSIGN_OR_RETURN(r->bake_program_, GlProgram::Build("atlas bake", version + r->LampTerms(),
                                                               bake_vertex.c_str(), kBakeFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(r->clear_program_,
                            GlProgram::Build("atlas clear", version, kClearVertexShader, kClearFragmentShader));
  const std::string resolve_prelude = version + "#define REGAIN 0\n";
  PRESIGHT_ASSIGN_OR_RETURN(r->resolve_program_, GlProgram::Build("atlas resolve", resolve_prelude,
                                                                  kFullScreenVertexShader, kResolveFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(r->resolve_rects_program_, GlProgram::Build("atlas resolve (charts)", resolve_prelude,
                                                                        kRectVertexShader, kResolveFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(r->regain_program_,
                            GlProgram::Build("atlas fill gain (charts)", version + "#define REGAIN 1\n",
                                             kRectVertexShader, kResolveFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(
      r->infer_program_, GlProgram::Build("atlas inference", version, kFullScreenVertexShader, kInferFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(r->infer_rects_program_, GlProgram::Build("atlas inference (charts)", version,
                                                                      kRectVertexShader, kInferFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(r->depth_program_,
                            GlProgram::Build("atlas visibility", version, kDepthVertexShader, kDepthFragmentShader));
  PRESIGHT_ASSIGN_OR_RETURN(const GlProgram fill_program,
                            GlProgram::Build("atlas model fill", version, kFillVertexShader, kFillFragmentShader));
  const GlProgram& bake = r->bake_program_;
  glProgramUniform1i(bake.id(), bake.Uniform("u_source_image"), 0);
  glProgramUniform1i(bake.id(), bake.Uniform("u_visibility"), 1);
  glProgramUniform1i(r->regain_program_.id(), r->regain_program_.Uniform("u_display"), 5);
  for (const GlProgram* resolve : {&r->resolve_program_, &r->resolve_rects_program_, &r->regain_program_}) {
    glProgramUniform1i(resolve->id(), resolve->Uniform("u_accumulation"), 0);
    glProgramUniform1i(resolve->id(), resolve->Uniform("u_model_fill"), 1);
    glProgramUniform1i(resolve->id(), resolve->Uniform("u_redirect"), 2);
    glProgramUniform1i(resolve->id(), resolve->Uniform("u_owner"), 3);
    glProgramUniform1i(resolve->id(), resolve->Uniform("u_gains"), 4);
  }
  const int stride = std::clamp(2 * r->atlas_.gutter + 1, 1, 4);
  for (const GlProgram* infer : {&r->infer_program_, &r->infer_rects_program_}) {
    glProgramUniform1i(infer->id(), infer->Uniform("u_accumulation"), 0);
    glProgramUniform1i(infer->id(), infer->Uniform("u_redirect"), 2);
    glProgramUniform1i(infer->id(), infer->Uniform("u_owner"), 3);
    glProgramUniform1i(infer->id(), infer->Uniform("u_infer_stride"), stride);
  }
  glCreateVertexArrays(1, &r->empty_vertex_array_);
  r->UploadLamps(r->bake_program_);

  const int width = r->atlas_.width;
  const int height = r->atlas_.height;
  r->accumulation_ = MakeTexture(GL_RGBA16F, width, height, GL_NEAREST);
  r->display_ = MakeTexture(GL_RGBA8, width, height, GL_LINEAR);
  r->model_fill_ = MakeTexture(GL_RGBA8, width, height, GL_NEAREST);
  r->redirect_ = MakeTexture(GL_RG16UI, width, height, GL_NEAREST);
  r->owner_ = MakeTexture(GL_R16UI, width, height, GL_NEAREST);
  // Owner o's applied gain at texel (o, 0); owner 0 (outside the charts) keeps 1.
  const int owners = static_cast<int>(r->atlas_.parts.size()) + 1;
  if (owners > max_size || owners > 65535) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("atlas renderer: %d parts exceed the %d the owner map can name", owners - 1,
                              std::min(max_size, 65535) - 1));
  }
  r->gains_ = MakeTexture(GL_RGBA32F, owners, 1, GL_NEAREST);
  r->applied_gain_.assign(owners, Eigen::Vector3f::Ones());
  r->UploadAppliedGains();
  PRESIGHT_ASSIGN_OR_RETURN(r->accumulation_framebuffer_, MakeFramebuffer(r->accumulation_, "atlas accumulation"));
  PRESIGHT_ASSIGN_OR_RETURN(r->display_framebuffer_, MakeFramebuffer(r->display_, "display atlas"));
  PRESIGHT_ASSIGN_OR_RETURN(const unsigned fill_framebuffer, MakeFramebuffer(r->model_fill_, "atlas model fill"));

  // The model view in texture space, with alpha 1 on every texel a chart covers, and the owner of each
  // such texel.
  {
    glNamedFramebufferTexture(fill_framebuffer, GL_COLOR_ATTACHMENT1, r->owner_, 0);
    const GLenum fill_outputs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(fill_framebuffer, 2, fill_outputs);
    BeginTextureSpace(fill_framebuffer, width, height);
    const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(fill_framebuffer, GL_COLOR, 0, zero);
    const GLuint no_owner[4] = {0, 0, 0, 0};
    glClearNamedFramebufferuiv(fill_framebuffer, GL_COLOR, 1, no_owner);
    glUseProgram(fill_program.id());
    const GLuint p = fill_program.id();
    glUniform1i(fill_program.Uniform("u_albedo_texture"), 0);
    glUniform1i(fill_program.Uniform("u_shading"), model_shading.shading == Shading::kHemisphere ? 1 : 0);
    glUniform2f(fill_program.Uniform("u_light"), model_shading.ground, model_shading.sky);
    GpuResourceCache fill_meshes;
    const std::vector<model::Material>* materials = reference.materials.get();
    const std::vector<model::Texture>* textures = reference.textures.get();
    for (const model::PosedPart& part : reference.parts) {
      const photometry::AtlasPartLayout* layout = r->atlas_.Find(part.part_id);
      if (layout == nullptr || part.mesh == nullptr) continue;
      r->source_mesh_of_part_[part.part_id] = part.mesh.get();
      if (part.mesh->IsClosed()) r->closed_parts_.insert(part.part_id);
      model::TriangleMesh mesh;
      mesh.triangles = layout->mesh->triangles;
      mesh.normals = layout->mesh->normals;
      mesh.positions.reserve(layout->mesh->uvs.size());
      for (const Eigen::Vector2f& uv : layout->mesh->uvs) mesh.positions.emplace_back(uv.x(), uv.y(), 0.0f);
      mesh.uvs = layout->source_uvs.size() == layout->mesh->uvs.size()
                     ? layout->source_uvs
                     : std::vector<Eigen::Vector2f>(layout->mesh->uvs.size(), Eigen::Vector2f::Zero());
      const auto shared = std::make_shared<const model::TriangleMesh>(std::move(mesh));
      Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);
      float uv_scale = 1.0f;
      unsigned texture = 0;
      if (materials != nullptr && part.material >= 0 && part.material < static_cast<int>(materials->size())) {
        const model::Material& material = (*materials)[part.material];
        albedo = material.albedo;
        uv_scale = material.uv_scale;
        if (textures != nullptr && material.texture >= 0 && material.texture < static_cast<int>(textures->size())) {
          texture = r->cache_.Texture((*textures)[material.texture]);
        }
      }
      glProgramUniform3f(p, fill_program.Uniform("u_albedo"), albedo.x(), albedo.y(), albedo.z());
      glProgramUniform1f(p, fill_program.Uniform("u_uv_scale"), uv_scale);
      glProgramUniform1i(p, fill_program.Uniform("u_has_texture"), texture != 0 ? 1 : 0);
      glProgramUniform1ui(p, fill_program.Uniform("u_owner"), static_cast<GLuint>(r->Owner(part.part_id)));
      if (texture != 0) glBindTextureUnit(0, texture);
      const Eigen::Vector3d up = part.world_from_part.rotation().conjugate() * model_shading.up_in_world;
      glProgramUniform3f(p, fill_program.Uniform("u_up_in_part"), static_cast<float>(up.x()),
                         static_cast<float>(up.y()), static_cast<float>(up.z()));
      const MeshBuffers& buffers = fill_meshes.Mesh(shared);
      glBindVertexArray(buffers.vertex_array);
      glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
    }
    glBindVertexArray(0);
    glDeleteFramebuffers(1, &fill_framebuffer);
  }

  // Gutter texels take the colour of the nearest chart texel within three texels.
  {
    cv::Mat rgba(height, width, CV_8UC4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(r->model_fill_, 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rgba.total() * 4), rgba.data);
    cv::Mat alpha;
    cv::extractChannel(rgba, alpha, 3);
    const cv::Mat uncovered = alpha == 0;  // distanceTransform measures to the nearest zero: covered texels
    cv::Mat distance, labels;
    cv::distanceTransform(uncovered, distance, labels, cv::DIST_L2, 5, cv::DIST_LABEL_PIXEL);
    std::vector<cv::Vec2w> position_of_label;
    for (int y = 0; y < height; ++y) {
      const uint8_t* a = alpha.ptr<uint8_t>(y);
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < width; ++x) {
        if (a[x] == 0) continue;
        if (l[x] >= static_cast<int>(position_of_label.size())) position_of_label.resize(l[x] + 1);
        position_of_label[l[x]] = cv::Vec2w(static_cast<uint16_t>(x), static_cast<uint16_t>(y));
      }
    }
    cv::Mat redirect(height, width, CV_16UC2);
    for (int y = 0; y < height; ++y) {
      const uint8_t* a = alpha.ptr<uint8_t>(y);
      const int* l = labels.ptr<int>(y);
      const float* d = distance.ptr<float>(y);
      cv::Vec2w* out = redirect.ptr<cv::Vec2w>(y);
      for (int x = 0; x < width; ++x) {
        out[x] = cv::Vec2w(static_cast<uint16_t>(x), static_cast<uint16_t>(y));
        if (a[x] == 0 && d[x] <= static_cast<float>(kRedirectRadius) && l[x] >= 0 &&
            l[x] < static_cast<int>(position_of_label.size())) {
          out[x] = position_of_label[l[x]];
        }
      }
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTextureSubImage2D(r->redirect_, 0, 0, 0, width, height, GL_RG_INTEGER, GL_UNSIGNED_SHORT, redirect.data);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  }

  // The texels a chart's bake can change: those it covers and those redirected to them (within
  // kRedirectRadius): its texel bounds widened by that radius.
  for (const photometry::AtlasPartLayout& layout : r->atlas_.parts) {
    model::TriangleMesh rects;
    const model::TriangleMesh& mesh = *layout.mesh;
    rects.positions.reserve(4 * mesh.triangles.size());
    for (const Eigen::Vector3i& t : mesh.triangles) {
      Eigen::Vector2f low = mesh.uvs[t[0]], high = mesh.uvs[t[0]];
      for (int k = 1; k < 3; ++k) {
        low = low.cwiseMin(mesh.uvs[t[k]]);
        high = high.cwiseMax(mesh.uvs[t[k]]);
      }
      const float x0 = std::max(0.0f, std::floor(low.x() * width) - kRedirectRadius) / width;
      const float y0 = std::max(0.0f, std::floor(low.y() * height) - kRedirectRadius) / height;
      const float x1 = std::min(static_cast<float>(width), std::ceil(high.x() * width) + 1 + kRedirectRadius) / width;
      const float y1 =
          std::min(static_cast<float>(height), std::ceil(high.y() * height) + 1 + kRedirectRadius) / height;
      const int base = rects.vertex_count();
      for (const Eigen::Vector2f& corner :
           {Eigen::Vector2f(x0, y0), Eigen::Vector2f(x1, y0), Eigen::Vector2f(x1, y1), Eigen::Vector2f(x0, y1)}) {
        rects.positions.emplace_back(corner.x(), corner.y(), 0.0f);
        rects.normals.emplace_back(0.0f, 0.0f, 1.0f);
        rects.uvs.push_back(corner);
      }
      rects.triangles.emplace_back(base, base + 1, base + 2);
      rects.triangles.emplace_back(base, base + 2, base + 3);
    }
    r->charts_ += mesh.triangle_count();
    r->resolve_rects_[layout.part_id] = std::make_shared<const model::TriangleMesh>(std::move(rects));
  }
  PRESIGHT_TRY(r->BuildBatch(reference));
  r->ClearAccumulation();
  PRESIGHT_TRY(r->Resolve(0));
  return r;
}

void AtlasRenderer::BindResolveTextures() const {
  glBindTextureUnit(0, accumulation_);
  glBindTextureUnit(1, model_fill_);
  glBindTextureUnit(2, redirect_);
  glBindTextureUnit(3, owner_);
  glBindTextureUnit(4, gains_);
}

void AtlasRenderer::UploadAppliedGains() {
  std::vector<float> texels(4 * applied_gain_.size(), 1.0f);
  for (std::size_t i = 0; i < applied_gain_.size(); ++i) {
    std::copy(applied_gain_[i].data(), applied_gain_[i].data() + 3, texels.data() + 4 * i);
  }
  glTextureSubImage2D(gains_, 0, 0, 0, static_cast<GLsizei>(applied_gain_.size()), 1, GL_RGBA, GL_FLOAT, texels.data());
}

int AtlasRenderer::Owner(int part_id) const {
  const auto index = atlas_.index_of_part.find(part_id);
  return index != atlas_.index_of_part.end() ? index->second + 1 : 0;
}

Eigen::Vector3f AtlasRenderer::AppliedFillGain(int part_id) const {
  const int owner = Owner(part_id);
  return owner != 0 ? applied_gain_[owner] : FillGain(part_id);
}

std::vector<int> AtlasRenderer::TakeFillGainChanges() {
  std::vector<int> changed;
  if (!fill_gains_changed_) return changed;
  fill_gains_changed_ = false;
  for (const auto& [part_id, index] : atlas_.index_of_part) {
    const Eigen::Vector3f& wanted = FillGain(part_id);
    Eigen::Vector3f& applied = applied_gain_[index + 1];
    const float moved = ((wanted - applied).cwiseAbs().array() / applied.cwiseAbs().array().max(1e-6f)).maxCoeff();
    if (!(moved > kFillGainTolerance)) continue;
    applied = wanted;
    changed.push_back(part_id);
  }
  if (!changed.empty()) UploadAppliedGains();
  gain_resolves_ += static_cast<int64_t>(changed.size());
  return changed;
}

void AtlasRenderer::ResolveParts(const std::vector<int>& part_ids) {
  // Where every chart an image saw was last inferred with the radius a resolve would use now (or no chart was
  // seen), the texels that show the model's colour are all a gain changes; otherwise the part is resolved again.
  const bool inference_current = !inferred_mixed_ && (!inferred_radius_ || *inferred_radius_ == pending_infer_radius_);
  for (int id : part_ids) {
    const photometry::AtlasPartLayout* layout = atlas_.Find(id);
    if (layout == nullptr) continue;
    const bool seen = seen_parts_.count(id) != 0;
    if (!seen || inference_current) {
      BeginTextureSpace(display_framebuffer_, atlas_.width, atlas_.height);
      BindResolveTextures();
      glBindTextureUnit(5, display_);
      glTextureBarrier();
      glUseProgram(regain_program_.id());
      glUniform1ui(regain_program_.Uniform("u_only_owner"), static_cast<GLuint>(Owner(id)));
      const MeshBuffers& buffers = cache_.Mesh(resolve_rects_.at(id));
      glBindVertexArray(buffers.vertex_array);
      glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
      glBindVertexArray(0);
      glBindTextureUnit(5, 0);
      continue;
    }
    // A part no bake reached has no seen texel to infer from.
    ResolveRects({{id, {{0, layout->mesh->triangle_count()}}}}, seen ? pending_infer_radius_ : 0,
                 /*own_texels_only=*/true);
  }
}

void AtlasRenderer::MultiDraw(const std::vector<std::pair<int, int>>& runs, int indices_per_triangle) {
  run_counts_.clear();
  run_offsets_.clear();
  for (const auto& [first, count] : runs) {
    run_counts_.push_back(indices_per_triangle * count);
    run_offsets_.push_back(
        reinterpret_cast<const void*>(static_cast<std::uintptr_t>(first) * indices_per_triangle * sizeof(unsigned)));
  }
  glMultiDrawElements(GL_TRIANGLES, run_counts_.data(), GL_UNSIGNED_INT, run_offsets_.data(),
                      static_cast<GLsizei>(run_counts_.size()));
}

std::string AtlasRenderer::LampTerms() const {
  std::string terms = "#define LAMP_TERMS";
  const std::vector<photometry::ModelLamp>& lamps = irradiance_.lamps();
  const int count = std::min(static_cast<int>(lamps.size()), photometry::IrradianceModel::kMaxLamps);
  for (int l = 0; l < count; ++l) {
    terms += StringPrintf(" h += LampTerm(%d, %d, x, n);", l, static_cast<int>(lamps[l].kind));
  }
  return terms + "\n";
}

float AtlasRenderer::IrradianceFloor() const {
  // A floor under H keeps the ratio finite on surfaces that neither a lamp nor the room lights.
  return std::max(1e-3f * irradiance_.ambient().maxCoeff(), 1e-6f);
}

void AtlasRenderer::UploadLamps(const GlProgram& program) const {
  const GLuint p = program.id();
  const std::vector<photometry::ModelLamp>& lamps = irradiance_.lamps();
  const int count = std::min(static_cast<int>(lamps.size()), photometry::IrradianceModel::kMaxLamps);
  std::vector<float> position(4 * photometry::IrradianceModel::kMaxLamps, 0.0f), axis(position), power(position);
  for (int l = 0; l < count; ++l) {
    const photometry::ModelLamp& lamp = lamps[l];
    for (int k = 0; k < 3; ++k) {
      position[4 * l + k] = lamp.position[k];
      axis[4 * l + k] = lamp.axis[k];
      power[4 * l + k] = lamp.power[k];
    }
    axis[4 * l + 3] = lamp.spot_inner;
    power[4 * l + 3] = lamp.spot_outer;
  }
  glProgramUniform1i(p, program.Uniform("u_relight"), 0);
  glProgramUniform4fv(p, program.Uniform("u_lamp_position"), photometry::IrradianceModel::kMaxLamps, position.data());
  glProgramUniform4fv(p, program.Uniform("u_lamp_axis"), photometry::IrradianceModel::kMaxLamps, axis.data());
  glProgramUniform4fv(p, program.Uniform("u_lamp_power"), photometry::IrradianceModel::kMaxLamps, power.data());
  const Eigen::Vector3f& ambient = irradiance_.ambient();
  glProgramUniform3f(p, program.Uniform("u_ambient"), ambient.x(), ambient.y(), ambient.z());
  glProgramUniform1f(p, program.Uniform("u_irradiance_floor"), IrradianceFloor());
  glProgramUniform1f(p, program.Uniform("u_inverse_gamma"), static_cast<float>(1.0 / gamma_));
}

bool AtlasRenderer::Moved(int part_id, const Rigid3& world_from_part) const {
  const auto reference = relight_ ? reference_pose_.find(part_id) : reference_pose_.end();
  return reference != reference_pose_.end() &&
         (reference->second.translation() != world_from_part.translation() ||
          reference->second.rotation().coeffs() != world_from_part.rotation().coeffs());
}

void AtlasRenderer::SetRelighting(const GlProgram& program, int part_id, const Rigid3& world_from_part) const {
  const bool moved = Moved(part_id, world_from_part);
  const auto reference = reference_pose_.find(part_id);
  glUniform1i(program.Uniform("u_relight"), moved ? 1 : 0);
  if (!moved) return;
  float matrix[16];
  StoreMatrix(world_from_part.ToMatrix(), matrix);
  glUniformMatrix4fv(program.Uniform("u_world_from_part"), 1, GL_FALSE, matrix);
  StoreMatrix(reference->second.ToMatrix(), matrix);
  glUniformMatrix4fv(program.Uniform("u_world_from_reference"), 1, GL_FALSE, matrix);
}

void AtlasRenderer::ClearAccumulation() {
  const GLfloat outside[4] = {0.0f, 0.0f, 0.0f, -1.0f};
  glClearNamedFramebufferfv(accumulation_framebuffer_, GL_COLOR, 0, outside);
  BeginTextureSpace(accumulation_framebuffer_, atlas_.width, atlas_.height);
  glUseProgram(clear_program_.id());
  for (const photometry::AtlasPartLayout& layout : atlas_.parts) {
    const MeshBuffers& buffers = cache_.Mesh(layout.mesh);
    glBindVertexArray(buffers.vertex_array);
    glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
}

void AtlasRenderer::ForgetAll() {
  FinishBake();
  seen_parts_.clear();
  inferred_radius_.reset();
  inferred_mixed_ = false;
  ClearAccumulation();
  (void)Resolve(0);  // nothing is seen, so nothing can be inferred
}

void AtlasRenderer::Forget(const std::vector<int>& part_ids) {
  FinishBake();
  BeginTextureSpace(accumulation_framebuffer_, atlas_.width, atlas_.height);
  glUseProgram(clear_program_.id());
  std::vector<std::pair<int, std::vector<std::pair<int, int>>>> forgotten;
  for (int id : part_ids) {
    const photometry::AtlasPartLayout* layout = atlas_.Find(id);
    if (layout == nullptr) continue;
    const MeshBuffers& buffers = cache_.Mesh(layout->mesh);
    glBindVertexArray(buffers.vertex_array);
    glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
    forgotten.push_back({id, {{0, layout->mesh->triangle_count()}}});
    seen_parts_.erase(id);
  }
  glBindVertexArray(0);
  // Only these parts' texels change (their rectangles reach into neighbouring charts, whose texels are left
  // as they are), and none of their charts holds a seen texel to infer from.
  ResolveRects(forgotten, 0, /*own_texels_only=*/true);
}

void AtlasRenderer::ResolveRects(const std::vector<std::pair<int, std::vector<std::pair<int, int>>>>& parts,
                                 int infer_radius, bool own_texels_only) {
  BeginTextureSpace(display_framebuffer_, atlas_.width, atlas_.height);
  BindResolveTextures();
  for (const GlProgram* pass : {&resolve_rects_program_, &infer_rects_program_}) {
    if (pass == &infer_rects_program_) {
      if (infer_radius == 0) break;
      glProgramUniform1i(pass->id(), pass->Uniform("u_infer_radius"), infer_radius);
    }
    glUseProgram(pass->id());
    for (const auto& [part_id, runs] : parts) {
      glUniform1ui(pass->Uniform("u_only_owner"), own_texels_only ? static_cast<GLuint>(Owner(part_id)) : 0u);
      const MeshBuffers& buffers = cache_.Mesh(resolve_rects_.at(part_id));
      glBindVertexArray(buffers.vertex_array);
      MultiDraw(runs, 6);
    }
  }
  glBindVertexArray(0);
}

Status AtlasRenderer::Resolve(int infer_radius) {
  BeginTextureSpace(display_framebuffer_, atlas_.width, atlas_.height);
  glUseProgram(resolve_program_.id());
  BindResolveTextures();
  glBindVertexArray(empty_vertex_array_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  if (infer_radius > 0) {
    glUseProgram(infer_program_.id());
    glProgramUniform1i(infer_program_.id(), infer_program_.Uniform("u_infer_radius"), infer_radius);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glBindVertexArray(0);
  return OkStatus();
}

Status AtlasRenderer::DrawVisibility(const model::SceneSnapshot& snapshot, const RenderCamera& camera) {
  const int vw = camera.model.width;
  const int vh = camera.model.height;
  if (visibility_framebuffer_ == 0 || visibility_width_ != vw || visibility_height_ != vh) {
    glDeleteTextures(1, &visibility_texture_);
    glDeleteRenderbuffers(1, &visibility_depth_);
    glDeleteFramebuffers(1, &visibility_framebuffer_);
    visibility_framebuffer_ = 0;
    visibility_texture_ = MakeTexture(GL_R32F, vw, vh, GL_NEAREST);
    glCreateRenderbuffers(1, &visibility_depth_);
    glNamedRenderbufferStorage(visibility_depth_, GL_DEPTH_COMPONENT32F, vw, vh);
    glCreateFramebuffers(1, &visibility_framebuffer_);
    glNamedFramebufferTexture(visibility_framebuffer_, GL_COLOR_ATTACHMENT0, visibility_texture_, 0);
    glNamedFramebufferRenderbuffer(visibility_framebuffer_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, visibility_depth_);
    if (glCheckNamedFramebufferStatus(visibility_framebuffer_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      return Error(ErrorCode::kInternal, "the " + SizeText(vw, vh) + " atlas visibility framebuffer is incomplete");
    }
    visibility_width_ = vw;
    visibility_height_ = vh;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, visibility_framebuffer_);
  glViewport(0, 0, vw, vh);
  const GLfloat far[4] = {std::numeric_limits<float>::infinity(), 0.0f, 0.0f, 0.0f};
  glClearNamedFramebufferfv(visibility_framebuffer_, GL_COLOR, 0, far);
  const GLfloat depth = 0.0f;
  glClearNamedFramebufferfv(visibility_framebuffer_, GL_DEPTH, 0, &depth);
  SetModelDrawState(/*cull_back_faces=*/false);
  glUseProgram(depth_program_.id());
  const Eigen::Matrix4d clip_from_camera = ClipFromCamera(camera.model, camera.near_plane, camera.far_plane);
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  for (const model::PosedPart& part : snapshot.parts) {
    if (part.mesh == nullptr || part.mesh->triangles.empty()) continue;
    const Eigen::Matrix4d camera_from_part = (camera_from_world * part.world_from_part).ToMatrix();
    SetMatrix(depth_program_, "u_clip_from_part", clip_from_camera * camera_from_part);
    SetZRow(depth_program_, camera_from_part);
    const MeshBuffers& buffers = cache_.Mesh(part.mesh);
    glBindVertexArray(buffers.vertex_array);
    glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  return OkStatus();
}

Status AtlasRenderer::Bake(const SourceImage& source, const model::SceneSnapshot& snapshot_at_capture,
                           const AtlasBakeOptions& options) {
  PRESIGHT_TRY(BeginBake(source, snapshot_at_capture, options));
  FinishBake();
  return OkStatus();
}

void AtlasRenderer::FinishBake() {
  while (bake_pending()) ContinueBake(std::numeric_limits<int64_t>::max());
}

void AtlasRenderer::ContinueBake(int64_t texels) {
  if (accumulate_next_ < bake_parts_.size()) {
    // First every chart's accumulation, so that each resolve reads the accumulation this bake leaves.
    Accumulate(texels);
    return;
  }
  if (pending_part_ == baked_runs_.size()) {
    // Then the parts whose fill gain moved, one a step.
    if (regain_next_ < regain_parts_.size()) ResolveParts({regain_parts_[regain_next_++]});
    return;
  }
  slice_.clear();
  int64_t taken = 0;
  const model::TriangleMesh* rects = nullptr;
  int rects_of = -1;
  while (pending_part_ < baked_runs_.size() && (slice_.empty() || taken < texels)) {
    const auto& [part_id, runs] = baked_runs_[pending_part_];
    const auto& [first, count] = runs[pending_run_];
    const int chart = first + pending_offset_;
    if (rects_of != part_id) {
      rects = resolve_rects_.at(part_id).get();
      rects_of = part_id;
    }
    taken += ChartTexels(*rects, chart);
    if (slice_.empty() || slice_.back().first != part_id) {
      slice_.emplace_back(part_id, std::vector<std::pair<int, int>>{});
    }
    std::vector<std::pair<int, int>>& slice_runs = slice_.back().second;
    if (!slice_runs.empty() && slice_runs.back().first + slice_runs.back().second == chart) {
      ++slice_runs.back().second;
    } else {
      slice_runs.emplace_back(chart, 1);
    }
    if (++pending_offset_ == count) {
      pending_offset_ = 0;
      if (++pending_run_ == runs.size()) {
        pending_run_ = 0;
        ++pending_part_;
      }
    }
  }
  // Each texel ends as the last slice whose rectangles hold it leaves it: resolved, then inferred over,
  // both from the accumulation alone, so the slices give the atlas one resolve over all of them gives.
  if (!slice_.empty()) ResolveRects(slice_, pending_infer_radius_);
}

Status AtlasRenderer::BeginBake(const SourceImage& source, const model::SceneSnapshot& snapshot_at_capture,
                                const AtlasBakeOptions& options) {
  FinishBake();
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_TRY(ValidateSourceImage(source, "atlas"));
  RenderCamera visibility_camera;
  visibility_camera.model = CoveringPinholeCamera(source.camera);
  visibility_camera.world_from_camera = source.world_from_camera;
  visibility_camera.near_plane = source.near_plane;
  visibility_camera.far_plane = source.far_plane;
  PRESIGHT_TRY(visibility_camera.Validate());

  // The image, with the mask in alpha.
  const int width = source.image.width();
  const int height = source.image.height();
  if (source_texture_ == 0 || source_width_ != width || source_height_ != height) {
    glDeleteTextures(1, &source_texture_);
    source_texture_ = MakeTexture(GL_RGBA8, width, height, GL_LINEAR);
    source_width_ = width;
    source_height_ = height;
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
  glTextureSubImage2D(source_texture_, 0, 0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, scratch_rgba_.data);
  PRESIGHT_TRY(DrawVisibility(snapshot_at_capture, visibility_camera));

  // The charts of every part in view, to be blended into the accumulation (Accumulate).
  bake_camera_ = source.camera;
  bake_visibility_ = visibility_camera.model;
  bake_near_plane_ = source.near_plane;
  bake_options_ = options;
  const Rigid3 camera_from_world = source.world_from_camera.Inverse();
  const CameraModel& v = visibility_camera.model;
  parts_baked_ = 0;
  charts_baked_ = 0;
  baked_runs_.clear();
  bake_parts_.clear();
  for (const model::PosedPart& part : snapshot_at_capture.parts) {
    if (std::find(options.untextured_part_ids.begin(), options.untextured_part_ids.end(), part.part_id) !=
        options.untextured_part_ids.end()) {
      continue;
    }
    const photometry::AtlasPartLayout* layout = atlas_.Find(part.part_id);
    const auto source_mesh = source_mesh_of_part_.find(part.part_id);
    if (layout == nullptr || source_mesh == source_mesh_of_part_.end() || source_mesh->second != part.mesh.get()) {
      continue;
    }
    const Rigid3 camera_from_part = camera_from_world * part.world_from_part;
    if (!MayBeInView(part.mesh->Bounds(), camera_from_part, v, source.near_plane)) continue;
    if (options.cull_charts) {
      VisibleRuns(*layout, camera_from_part, v, source.near_plane);
      if (runs_.empty()) continue;
    } else {
      runs_.assign(1, {0, layout->mesh->triangle_count()});
    }
    const model::TriangleMesh& rects = *resolve_rects_.at(part.part_id);
    BakePart baked{layout, camera_from_part, part.world_from_part, 0};
    for (const auto& [first, count] : runs_) {
      charts_baked_ += count;
      for (int chart = first; chart < first + count; ++chart) baked.texels += ChartTexels(rects, chart);
    }
    bake_parts_.push_back(baked);
    baked_runs_.emplace_back(part.part_id, runs_);
    ++parts_baked_;
  }
  // The parts whose fill gain moved: resolved again after the bake's own charts (their own texels).
  for (const auto& [id, runs] : baked_runs_) seen_parts_.insert(id);
  regain_parts_ = TakeFillGainChanges();
  regain_next_ = 0;
  ++bakes_;
  accumulate_next_ = 0;
  pending_part_ = 0;
  pending_run_ = 0;
  pending_offset_ = 0;
  pending_infer_radius_ = options.infer_radius;
  if (inferred_radius_ && *inferred_radius_ != options.infer_radius) inferred_mixed_ = true;
  inferred_radius_ = options.infer_radius;
  if (!options.cull_charts) {
    Accumulate(std::numeric_limits<int64_t>::max());
    pending_part_ = baked_runs_.size();
    regain_next_ = regain_parts_.size();  // the whole atlas is resolved
    inferred_mixed_ = false;
    return Resolve(options.infer_radius);
  }
  // The accumulation, then the texels the drawn charts can change, by ContinueBake.
  return OkStatus();
}

int64_t AtlasRenderer::ChartTexels(const model::TriangleMesh& rects, int chart) const {
  // The chart's rectangle: corners 0 and 2 of its four (atlas coordinates).
  const Eigen::Vector3f extent = rects.positions[4 * chart + 2] - rects.positions[4 * chart];
  return static_cast<int64_t>(std::abs(extent.x()) * atlas_.width * std::abs(extent.y()) * atlas_.height) + 1;
}

void AtlasRenderer::Accumulate(int64_t texels) {
  // new = (w c, w) + older_weight old, over the charts of the next parts.
  const AtlasBakeOptions& options = bake_options_;
  BeginTextureSpace(accumulation_framebuffer_, atlas_.width, atlas_.height);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendColor(0.0f, 0.0f, 0.0f, static_cast<float>(options.older_weight));
  glBlendFunc(GL_ONE, GL_CONSTANT_ALPHA);
  const GlProgram& bake = bake_program_;
  glUseProgram(bake.id());
  const CameraModel& c = bake_camera_;
  const CameraModel& v = bake_visibility_;
  const Distortion& d = c.distortion;
  glUniform4f(bake.Uniform("u_intrinsics"), static_cast<float>(c.fx), static_cast<float>(c.fy),
              static_cast<float>(c.cx), static_cast<float>(c.cy));
  glUniform4f(bake.Uniform("u_size"), static_cast<float>(c.width), static_cast<float>(c.height), 1.0f / c.width,
              1.0f / c.height);
  glUniform4f(bake.Uniform("u_radial"), static_cast<float>(d.k1), static_cast<float>(d.k2), static_cast<float>(d.k3),
              0.0f);
  glUniform4f(bake.Uniform("u_rational"), static_cast<float>(d.k4), static_cast<float>(d.k5), static_cast<float>(d.k6),
              0.0f);
  glUniform2f(bake.Uniform("u_tangential"), static_cast<float>(d.p1), static_cast<float>(d.p2));
  glUniform4f(bake.Uniform("u_visibility_intrinsics"), static_cast<float>(v.fx), static_cast<float>(v.fy),
              static_cast<float>(v.cx), static_cast<float>(v.cy));
  glUniform2f(bake.Uniform("u_visibility_size"), static_cast<float>(v.width), static_cast<float>(v.height));
  glUniform4f(bake.Uniform("u_depth_test"), static_cast<float>(options.depth_tolerance),
              static_cast<float>(options.depth_tolerance_relative), static_cast<float>(bake_near_plane_),
              static_cast<float>(options.min_cos_angle));
  glUniform1i(bake.Uniform("u_margin"), options.occluder_margin);
  glUniform1i(bake.Uniform("u_sharp"), options.sharp_lookup ? 1 : 0);
  glBindTextureUnit(0, source_texture_);
  glBindTextureUnit(1, visibility_texture_);
  int64_t taken = 0;
  while (accumulate_next_ < bake_parts_.size() && (taken == 0 || taken < texels)) {
    const BakePart& part = bake_parts_[accumulate_next_];
    SetMatrix(bake, "u_source_from_part", part.camera_from_part.ToMatrix());
    SetRelighting(bake, part.layout->part_id, part.world_from_part);
    const MeshBuffers& buffers = cache_.Mesh(part.layout->mesh);
    glBindVertexArray(buffers.vertex_array);
    MultiDraw(baked_runs_[accumulate_next_].second, 3);
    taken += part.texels;
    ++accumulate_next_;
  }
  glBindVertexArray(0);
  glDisable(GL_BLEND);
}

void AtlasRenderer::VisibleRuns(const photometry::AtlasPartLayout& layout, const Rigid3& camera_from_part,
                                const CameraModel& view, double near_plane) {
  // The bake shader discards a texel behind the near plane, one whose projection falls outside the
  // visibility map (u < 0, u > width, v < 0, v > height: half-spaces through the camera centre) and one
  // whose interpolated normal n = sum b_i n_i faces away from its point p = sum b_j p_j (dot(n, p) > 0
  // whenever every dot(n_i, p_j) > 0). A triangle is skipped when all its vertices fail one test: each
  // test is linear along the triangle, so then every texel of it fails too.
  runs_.clear();
  const model::TriangleMesh& mesh = *layout.mesh;
  const Eigen::Matrix3d rotation = camera_from_part.rotation().toRotationMatrix();
  const Eigen::Vector3d translation = camera_from_part.translation();
  const double fx = view.fx, fy = view.fy, cx = view.cx, cy = view.cy;
  const double w = view.width, h = view.height;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    Eigen::Vector3d p[3], n[3];
    int behind = 0, left = 0, right = 0, top = 0, bottom = 0;
    for (int k = 0; k < 3; ++k) {
      p[k] = rotation * mesh.positions[tri[k]].cast<double>() + translation;
      n[k] = rotation * mesh.normals[tri[k]].cast<double>();
      behind += p[k].z() <= near_plane;
      left += fx * p[k].x() + cx * p[k].z() < 0.0;
      right += fx * p[k].x() + (cx - w) * p[k].z() > 0.0;
      top += fy * p[k].y() + cy * p[k].z() < 0.0;
      bottom += fy * p[k].y() + (cy - h) * p[k].z() > 0.0;
    }
    bool visible = behind < 3 && left < 3 && right < 3 && top < 3 && bottom < 3;
    if (visible) {
      bool away = true;
      for (int i = 0; i < 3 && away; ++i) {
        for (int j = 0; j < 3 && away; ++j) away = n[i].dot(p[j]) > 1e-9 * p[j].norm();
      }
      visible = !away;
    }
    if (!visible) continue;
    if (!runs_.empty() && runs_.back().first + runs_.back().second == t) {
      ++runs_.back().second;
    } else {
      runs_.emplace_back(t, 1);
    }
  }
}

void AtlasRenderer::CutOccluded(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera,
                                int target_pixels) {
  // The occluder: of the faces of the closed parts the batch draws, the one with the largest hidden image. A face
  // whose image cannot be large enough (at most its area times fx fy / z^2 at its nearest vertex) is not tried.
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const Eigen::Vector3d centre = camera.world_from_camera.translation();
  const double min_occluder_pixels = kMinOccluderImageFraction * target_pixels;
  std::optional<HiddenRegion> region;
  int occluder = 0;
  for (const DrawItem& item : draw_items_) {
    if (!item.batched) continue;
    const int id = snapshot_now.parts[item.index].part_id;
    for (const PlanarFace& face : batch_geometry_.at(id).faces) {
      if (!(face.normal.dot(centre - face.outline[0]) > 0.0)) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3d& p : face.outline) nearest = std::min(nearest, (camera_from_world * p).z());
      if (!(nearest > camera.near_plane) ||
          face.area * camera.model.fx * camera.model.fy / (nearest * nearest) < min_occluder_pixels) {
        continue;
      }
      std::optional<HiddenRegion> behind =
          HiddenRegion::Behind(face.outline, face.normal, camera, kOcclusionMarginPx, kOcclusionDepthMargin);
      if (behind && behind->image_area() >= min_occluder_pixels &&
          (!region || behind->image_area() > region->image_area())) {
        region = std::move(behind);
        occluder = id;
      }
    }
  }
  if (!region) return;
  for (const DrawItem& item : draw_items_) {
    const int id = snapshot_now.parts[item.index].part_id;
    if (!item.batched || id == occluder) continue;
    const BatchGeometry& geometry = batch_geometry_.at(id);
    if (region->ContainsAll(geometry.corners.data(), 8)) {
      occluded_parts_.push_back(id);
      continue;
    }
    // The batch's others (walls, floors: open meshes drawn without culling, after the closed ones) are cut where
    // wholly behind the face's plane; the closed parts are drawn nearest first, and drawing one cut out of that
    // order costs more than the cut saves.
    if (item.cull || !region->BeyondFace(geometry.corners.data(), 8) || region->MissesAll(geometry.corners.data(), 8) ||
        BoundsImageArea(geometry.corners, camera) < kMinReceiverImageFraction * target_pixels) {
      continue;
    }
    const std::size_t start = cut_vertices_.size();
    const CutResult cut = CutAway(geometry.triangles, *region, cut_vertices_, cut_scratch_);
    if (!(cut.removed_area > 0.0)) {
      cut_vertices_.resize(start);
      continue;
    }
    cut_parts_.push_back(id);
    cut_area_ += cut.removed_area;
  }
}

Result<const GlProgram*> AtlasRenderer::DrawProgram(int variant) {
  GlProgram& program = draw_programs_[variant];
  if (program.id() != 0) return &program;
  const bool fill = (variant & kDrawFill) != 0;
  const bool surface = (variant & kDrawSurface) != 0;
  const bool relight = (variant & kDrawRelight) != 0;
  const bool constant = (variant & kDrawConstant) != 0;
  const bool moving = (variant & kDrawMoving) != 0;
  const std::string prelude =
      StringPrintf(
          "#version 450 core\n#define FILL_WITH_MODEL %d\n#define SURFACE %d\n#define RELIGHT %d\n#define CONSTANT "
          "%d\n#define MOVING %d\n#define MOVING_SLOTS %d\n",
          fill, surface, relight, constant, moving, std::max(1, moving_slots_)) +
      LampTerms();
  const std::string vertex = std::string(kRelightGlsl) + kDrawVertexShader;
  const std::string name = StringPrintf("atlas draw (fill %d, surface %d, relight %d, constant %d, moving %d)", fill,
                                        surface, relight, constant, moving);
  PRESIGHT_ASSIGN_OR_RETURN(program, GlProgram::Build(name, prelude, vertex.c_str(), kDrawFragmentShader));
  glProgramUniform1i(program.id(), program.Uniform("u_atlas"), 0);
  if (relight) UploadLamps(program);
  return &program;
}

Status AtlasRenderer::Draw(const model::SceneSnapshot& snapshot_now, const RenderCamera& camera,
                           const DrawOptions& draw, bool fill_untextured_with_model, RenderTarget& target) {
  PRESIGHT_TRY(camera.Validate());
  if (camera.model.width != target.width() || camera.model.height != target.height()) {
    return Error(ErrorCode::kInvalidArgument, "camera image size " + SizeText(camera.model.width, camera.model.height) +
                                                  " differs from the render target size " +
                                                  SizeText(target.width(), target.height()));
  }
  if (draw.write_ids) {
    for (const model::PosedPart& part : snapshot_now.parts) {
      if (part.mesh == nullptr) continue;
      const photometry::AtlasPartLayout* layout = atlas_.Find(part.part_id);
      const int triangles = layout != nullptr ? layout->mesh->triangle_count() : part.mesh->triangle_count();
      if (part.part_id > kMaxFacePartId || triangles > kMaxFaceTriangles) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("face ids cannot represent part %d with %d triangles (at most part %d and %d "
                                  "triangles)",
                                  part.part_id, triangles, kMaxFacePartId, kMaxFaceTriangles));
      }
    }
  }
  // Fill gains set since the last bake or draw: the parts whose gain moved are resolved again first.
  if (fill_gains_changed_) ResolveParts(TakeFillGainChanges());
  const int base_variant =
      (fill_untextured_with_model ? kDrawFill : 0) | (draw.write_depth || draw.write_ids ? kDrawSurface : 0);
  const GlProgram* program = nullptr;
  const Eigen::Matrix4d clip_from_camera = ClipFromCamera(camera.model, camera.near_plane, camera.far_plane);
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const Eigen::Matrix4d clip_from_world = clip_from_camera * camera_from_world.ToMatrix();
  draw_order_.clear();
  charts_drawn_ = 0;
  draw_calls_ = 0;
  for (int i = 0; i < static_cast<int>(snapshot_now.parts.size()); ++i) {
    const model::PosedPart& part = snapshot_now.parts[i];
    if (part.mesh == nullptr || part.mesh->triangles.empty()) continue;
    const Eigen::Vector3d centre = camera_from_world * part.world_from_part.translation();
    draw_order_.emplace_back(static_cast<float>(centre.squaredNorm()), i);
  }
  std::sort(draw_order_.begin(), draw_order_.end());
  // What to draw, nearest first: parts outside the view are not sent to the rasterizer at all; the back faces of a
  // closed mesh are hidden behind its front faces, never drawn. A part of the batch is drawn in it while it is where
  // the batch holds it.
  const bool batching = draw_batching_ && !batch_parts_.empty() && (base_variant & kDrawSurface) == 0;
  draw_items_.clear();
  for (const auto& [distance, index] : draw_order_) {
    const model::PosedPart& part = snapshot_now.parts[index];
    const Rigid3 camera_from_part = camera_from_world * part.world_from_part;
    if (draw_culling_ && !MayBeInView(part.mesh->Bounds(), camera_from_part, camera.model, camera.near_plane)) continue;
    const photometry::AtlasPartLayout* layout = atlas_.Find(part.part_id);
    const auto source_mesh = source_mesh_of_part_.find(part.part_id);
    const bool in_atlas =
        layout != nullptr && source_mesh != source_mesh_of_part_.end() && source_mesh->second == part.mesh.get();
    DrawItem item;
    item.index = index;
    item.layout = in_atlas ? layout : nullptr;
    item.relit = in_atlas && Moved(part.part_id, part.world_from_part);
    item.camera_from_part = camera_from_part;
    item.cull = draw.cull_back_faces || (draw_culling_ && in_atlas && closed_parts_.count(part.part_id) != 0);
    const auto batched = batching && in_atlas ? batch_parts_.find(part.part_id) : batch_parts_.end();
    if (batched != batch_parts_.end()) {
      item.batched = !item.relit && SamePose(batched->second.world_from_part, part.world_from_part);
      item.moving = !item.batched && batched->second.slot >= 0;
      if (item.moving) StoreMatrix(part.world_from_part.ToMatrix(), &moving_matrices_[16 * batched->second.slot]);
    }
    draw_items_.push_back(item);
  }
  // The moved parts first (the moving batch, relit: the arm, mostly in front of what it works on), then the parts
  // drawn alone, then the batched ones in two calls, closed meshes (back faces culled) and then the others (walls,
  // floors: behind them), each group nearest first: a call for each run of batched parts between two drawn alone
  // cost llvmpipe about 15 us of the main thread each.
  occluded_parts_.clear();
  cut_parts_.clear();
  cut_vertices_.clear();
  cut_area_ = 0.0;
  if (batching && draw_occlusion_cut_) CutOccluded(snapshot_now, camera, target.width() * target.height());
  std::stable_sort(draw_items_.begin(), draw_items_.end(), [](const DrawItem& a, const DrawItem& b) {
    const auto rank = [](const DrawItem& item) {
      if (item.moving) return item.cull ? 0 : 1;
      return !item.batched ? 2 : (item.cull ? 3 : 4);
    };
    return rank(a) < rank(b);
  });
  // The moving parts' matrices, before the clear (a clear recorded before a buffer is written runs as a pass of its
  // own); new storage each frame, so that the write does not wait for a frame that reads the old.
  if (!draw_items_.empty() && draw_items_.front().moving) {
    glNamedBufferData(moving_uniform_buffer_, static_cast<GLsizeiptr>(moving_matrices_.size() * sizeof(float)),
                      moving_matrices_.data(), GL_STREAM_DRAW);
  }
  target.BindAndClear(draw.clear_srgb, draw.write_depth, draw.write_ids);
  bool culling = draw.cull_back_faces;
  SetModelDrawState(culling);
  glBindTextureUnit(0, display_);
  auto set_culling = [&culling](bool cull) {
    if (cull == culling) return;
    if (cull) {
      glEnable(GL_CULL_FACE);
    } else {
      glDisable(GL_CULL_FACE);
    }
    culling = cull;
  };
  auto use = [&](int variant) -> Status {
    PRESIGHT_ASSIGN_OR_RETURN(const GlProgram* wanted, DrawProgram(variant));
    if (wanted != program) {
      program = wanted;
      glUseProgram(program->id());
      glUniform3f(program->Uniform("u_clear"), draw.clear_srgb.x(), draw.clear_srgb.y(), draw.clear_srgb.z());
    }
    return OkStatus();
  };
  float matrix[16];
  // The cut parts (the batch's open meshes), in the world as the batch, before the rest of them.
  bool cut_drawn = cut_vertices_.empty();
  auto draw_cut = [&]() -> Status {
    if (cut_drawn) return OkStatus();
    cut_drawn = true;
    PRESIGHT_TRY(use(base_variant));
    StoreMatrix(clip_from_world, matrix);
    glUniformMatrix4fv(program->Uniform("u_clip_from_part"), 1, GL_FALSE, matrix);
    set_culling(false);
    glNamedBufferData(cut_vertex_buffer_, static_cast<GLsizeiptr>(cut_vertices_.size() * sizeof(CutVertex)),
                      cut_vertices_.data(), GL_STREAM_DRAW);
    glBindVertexArray(cut_vertex_array_);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(cut_vertices_.size()));
    charts_drawn_ += static_cast<int>(cut_vertices_.size() / 3);
    ++draw_calls_;
    return OkStatus();
  };
  const std::vector<model::Material>* materials = snapshot_now.materials.get();
  for (std::size_t item = 0; item < draw_items_.size();) {
    const DrawItem& first = draw_items_[item];
    if (first.batched && !first.cull) PRESIGHT_TRY(draw_cut());
    if (first.batched || first.moving) {
      // A run of batched parts, or of moving ones, with the same face culling and relighting: one call.
      std::size_t end = item;
      batch_runs_.clear();
      for (; end < draw_items_.size() && draw_items_[end].batched == first.batched &&
             draw_items_[end].moving == first.moving && draw_items_[end].cull == first.cull &&
             draw_items_[end].relit == first.relit;
           ++end) {
        const int id = snapshot_now.parts[draw_items_[end].index].part_id;
        // Behind the occluder: left out, or drawn cut (draw_cut) before the batch's open meshes.
        if (first.batched && (Contains(occluded_parts_, id) || Contains(cut_parts_, id))) continue;
        const BatchPart& part = batch_parts_.at(id);
        batch_runs_.emplace_back(part.first_index / 3, part.index_count / 3);
        charts_drawn_ += part.index_count / 3;
      }
      item = end;
      if (batch_runs_.empty()) continue;
      PRESIGHT_TRY(use(first.moving ? base_variant | kDrawMoving | (first.relit ? kDrawRelight : 0) : base_variant));
      StoreMatrix(clip_from_world, matrix);
      glUniformMatrix4fv(program->Uniform("u_clip_from_part"), 1, GL_FALSE, matrix);
      set_culling(first.cull);
      if (first.moving) {
        glBindBufferBase(GL_UNIFORM_BUFFER, 0, moving_uniform_buffer_);
        glBindVertexArray(moving_vertex_array_);
      } else {
        glBindVertexArray(batch_vertex_array_);
      }
      MultiDraw(batch_runs_, 3);
      ++draw_calls_;
      continue;
    }
    ++item;
    const model::PosedPart& part = snapshot_now.parts[first.index];
    const bool in_atlas = first.layout != nullptr;
    const bool relit = first.relit;
    const int variant = base_variant | (in_atlas ? 0 : kDrawConstant) | (relit ? kDrawRelight : 0);
    PRESIGHT_TRY(use(variant));
    const Eigen::Matrix4d m = first.camera_from_part.ToMatrix();
    StoreMatrix(clip_from_camera * m, matrix);
    glUniformMatrix4fv(program->Uniform("u_clip_from_part"), 1, GL_FALSE, matrix);
    if ((variant & kDrawSurface) != 0) {
      glUniform4f(program->Uniform("u_camera_z_from_part"), static_cast<float>(m(2, 0)), static_cast<float>(m(2, 1)),
                  static_cast<float>(m(2, 2)), static_cast<float>(m(2, 3)));
      glUniform1i(program->Uniform("u_part_id"), part.part_id);
      glUniform1i(program->Uniform("u_face_base"),
                  draw.write_ids && part.part_id >= 1 ? (part.part_id << kFaceTriangleBits) : 0);
    }
    if (relit) SetRelighting(*program, part.part_id, part.world_from_part);
    if (!in_atlas) {
      Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);
      if (materials != nullptr && part.material >= 0 && part.material < static_cast<int>(materials->size())) {
        albedo = (*materials)[part.material].albedo;
      }
      // The model's colour, with the part's fill gain where the model fills what no image saw.
      Eigen::Vector3f colour(LinearToSrgb(albedo.x()), LinearToSrgb(albedo.y()), LinearToSrgb(albedo.z()));
      if ((variant & kDrawFill) != 0)
        colour = colour.cwiseProduct(FillGain(part.part_id)).cwiseMin(1.0f).cwiseMax(0.0f);
      glUniform3f(program->Uniform("u_constant"), colour.x(), colour.y(), colour.z());
    }
    set_culling(first.cull);
    const MeshBuffers& buffers = cache_.Mesh(in_atlas ? first.layout->mesh : part.mesh);
    glBindVertexArray(buffers.vertex_array);
    charts_drawn_ += buffers.index_count / 3;
    glDrawElements(GL_TRIANGLES, buffers.index_count, GL_UNSIGNED_INT, nullptr);
    ++draw_calls_;
  }
  PRESIGHT_TRY(draw_cut());
  glBindVertexArray(0);
  ++frames_;
  return OkStatus();
}

Result<std::pair<Image, Mask>> AtlasRenderer::ReadAtlas() const {
  cv::Mat rgba(atlas_.height, atlas_.width, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(display_, 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rgba.total() * 4), rgba.data);
  Image colour(atlas_.width, atlas_.height, PixelFormat::kRgb8);
  cv::Mat rgb = colour.mat();
  const int from_to[6] = {0, 0, 1, 1, 2, 2};
  cv::mixChannels(&rgba, 1, &rgb, 1, from_to, 3);
  cv::Mat alpha;
  cv::extractChannel(rgba, alpha, 3);
  Mask textured(cv::Mat(alpha > kSeenAlpha));  // seen (1), not inferred (1/2)
  return std::make_pair(std::move(colour), std::move(textured));
}

cv::Mat AtlasRenderer::ReadTexelOwners() const {
  cv::Mat owners(atlas_.height, atlas_.width, CV_16UC1);
  cv::Mat redirect(atlas_.height, atlas_.width, CV_16UC2);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(owner_, 0, GL_RED_INTEGER, GL_UNSIGNED_SHORT, static_cast<GLsizei>(owners.total() * 2),
                    owners.data);
  glGetTextureImage(redirect_, 0, GL_RG_INTEGER, GL_UNSIGNED_SHORT, static_cast<GLsizei>(redirect.total() * 4),
                    redirect.data);
  cv::Mat parts(owners.size(), CV_32SC1);
  for (int y = 0; y < owners.rows; ++y)
    for (int x = 0; x < owners.cols; ++x) {
      // The owner of the texel it takes its colour from (itself in a chart; the nearest chart texel in a gutter).
      const cv::Vec<uint16_t, 2> from = redirect.at<cv::Vec<uint16_t, 2>>(y, x);
      const int owner = from[0] < owners.cols && from[1] < owners.rows ? owners.at<uint16_t>(from[1], from[0]) : 0;
      parts.at<int32_t>(y, x) =
          owner == 0 || owner > static_cast<int>(atlas_.parts.size()) ? 0 : atlas_.parts[owner - 1].part_id;
    }
  return parts;
}

AtlasStats AtlasRenderer::stats() const {
  AtlasStats s;
  s.width = atlas_.width;
  s.height = atlas_.height;
  s.bakes = bakes_;
  s.frames = frames_;
  s.parts_baked = parts_baked_;
  s.charts_baked = charts_baked_;
  s.charts_drawn = charts_drawn_;
  s.draw_calls = draw_calls_;
  s.charts = charts_;
  s.gain_resolves = gain_resolves_;
  s.occupancy = atlas_.occupancy;
  s.occluded_parts = static_cast<int>(occluded_parts_.size());
  s.cut_parts = static_cast<int>(cut_parts_.size());
  s.cut_area = cut_area_;
  return s;
}

}  // namespace presight::render
