// RenderTarget: an off-screen framebuffer of any size that the scene renderer draws into, and the
// read-back of what it holds into images.
//
// Attachments (all width x height, rows stored top image row first, see render_camera.h):
//   0  colour   GL_RGBA8   RGB: sRGB-encoded colour (the shaders encode; no GL sRGB conversion is
//                          involved); A: 1 where an image textured the pixel (projective and atlas
//                          draws, DrawImage), 0 elsewhere (cleared, or the model's own colour), so
//                          that a colour-only draw still tells which pixels are textured
//   1  surface  GL_RG32F   R: z of the surface in the camera frame [m], +infinity where nothing was
//                          drawn; G: the projective-texture weight (0 where no source image textured
//                          the pixel, see scene_renderer.h)
//   2  ids      GL_RG32I   R: part id (0 = nothing); G: face id, part id and triangle index packed
//                          (EncodeFaceId below; 0 = nothing), the "rainbow" image of seed 001 that maps a
//                          pixel of a real image to a face of the model
//   depth       GL_DEPTH_COMPONENT32F, reversed (cleared to 0, GL_GREATER)
//
// Depth read-back uses +infinity (not NaN) for "nothing there": the value sorts behind every surface,
// so min() and comparisons need no special case. The read-back functions allocate their image; they
// are meant for tests, evaluation and texture extraction, not for the display path (which blits).
//
// A context must be current for every call, including the destructor.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight::render {

// Face ids: (part_id << kFaceTriangleBits) | triangle index. Part ids 1..kMaxFacePartId and triangle
// indices 0..kMaxFaceTriangles - 1 are representable; the renderer refuses face ids for others.
inline constexpr int kFaceTriangleBits = 20;
inline constexpr int kMaxFaceTriangles = 1 << kFaceTriangleBits;            // 1048576 triangles per part
inline constexpr int kMaxFacePartId = (1 << (31 - kFaceTriangleBits)) - 1;  // 2047

struct FaceId {
  int part_id = 0;
  int triangle = 0;  // index into the part's TriangleMesh::triangles
  bool operator==(const FaceId&) const = default;
};

// The packed id of a face. Precondition: 1 <= part_id <= kMaxFacePartId, 0 <= triangle <
// kMaxFaceTriangles.
int32_t EncodeFaceId(const FaceId& face);
// The face of a packed id; nullopt for 0 (nothing) and negative values.
std::optional<FaceId> DecodeFaceId(int32_t code);

// Blocks until every OpenGL command issued on the current context has completed (glFinish): frame
// timing measures the whole rendering work with it.
void FinishGpu();

// The fixed state of the model draws: reversed depth (GL_GREATER into [0, 1] clip depth, written), no blending,
// clockwise front faces, back faces culled when `cull_back_faces`.
void SetModelDrawState(bool cull_back_faces);

// 8-bit alpha codes of the atlas: its texels hold 1 (seen), 1/2 (inferred) or 0 (the model's colour), and a
// draw's colour carries their filtered alpha. Above kTexturedAlpha a texel or pixel is seen or inferred (some
// share of it), above kSeenAlpha seen (more than 3/4 of it from texels an image saw).
inline constexpr int kTexturedAlpha = 0;
inline constexpr int kSeenAlpha = 191;

// The pixels of a draw that an image textured (seen or inferred) and, of those, the ones it saw.
struct TextureMasks {
  Mask textured;
  Mask seen;
};

class RenderTarget {
 public:
  // A target of width x height pixels. kInvalidArgument for a size below 1 or above the driver's
  // GL_MAX_RENDERBUFFER_SIZE (the message gives both); kInternal when the driver reports the
  // framebuffer incomplete.
  static Result<std::unique_ptr<RenderTarget>> Create(int width, int height);

  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  unsigned framebuffer() const { return framebuffer_; }  // GLuint
  unsigned colour_texture() const { return colour_; }    // GLuint, attachment 0

  // Binds the framebuffer with the viewport over the whole target, selects which attachments the next
  // draws write (colour always; `surface` and `ids` on request) and clears them: colour to
  // `clear_srgb` (0..1, sRGB-encoded, alpha 0), depth to the far plane, z to +infinity, weight and
  // ids to 0.
  void BindAndClear(const Eigen::Vector3f& clear_srgb, bool surface, bool ids);

  // The read-backs return what the last draw wrote; the z, weight and id channels are current only
  // after a draw that wrote them (DrawOptions::write_depth, write_ids).
  // Colour as kRgb8 (R, G, B, sRGB-encoded), top row first.
  Result<Image> ReadColour() const;
  // Camera-frame z [m] as kFloat32; +infinity where nothing was drawn.
  Result<Image> ReadDepth() const;
  // Projective texture weight as kFloat32 (0 = untextured).
  Result<Image> ReadTextureWeight() const;
  // The pixels an image textured (colour alpha above 0): those of weight > 0 after a draw that wrote
  // the weight, and current after a colour-only draw too. They include the atlas draw's inferred pixels
  // (alpha 1/2, atlas_renderer.h); ReadSeenMask leaves those out (alpha above 3/4 only).
  Result<Mask> ReadTexturedMask() const;
  Result<Mask> ReadSeenMask() const;
  // Both from one read-back.
  Result<TextureMasks> ReadTextureMasks() const;
  // Part ids as kLabel32 (0 = nothing).
  Result<Image> ReadPartIds() const;
  // Packed face ids as kLabel32 (0 = nothing; DecodeFaceId).
  Result<Image> ReadFaceIds() const;

 private:
  RenderTarget() = default;
  Result<Image> ReadChannel(int attachment, int channel, bool integer) const;
  // Reads the colour attachment as 8-bit `format` (GLenum: GL_RGB, GL_RGBA) into `into` (allocated,
  // width x height, its row stride honoured); `what` names it in the error.
  Status ReadColourBytes(unsigned format, cv::Mat& into, const char* what) const;
  Status ReadAlpha(cv::Mat& alpha) const;  // the colour's alpha, CV_8U

  int width_ = 0;
  int height_ = 0;
  unsigned framebuffer_ = 0;
  unsigned colour_ = 0;
  unsigned surface_ = 0;
  unsigned ids_ = 0;
  unsigned depth_ = 0;
};

}  // namespace presight::render
