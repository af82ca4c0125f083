#include "presight/render/render_target.h"

#include <epoxy/gl.h>

#include <limits>
#include <string>

namespace presight::render {

int32_t EncodeFaceId(const FaceId& face) {
  PRESIGHT_CHECK(face.part_id >= 1 && face.part_id <= kMaxFacePartId, "face id part " + std::to_string(face.part_id));
  PRESIGHT_CHECK(face.triangle >= 0 && face.triangle < kMaxFaceTriangles,
                 "face id triangle " + std::to_string(face.triangle));
  return static_cast<int32_t>((static_cast<uint32_t>(face.part_id) << kFaceTriangleBits) |
                              static_cast<uint32_t>(face.triangle));
}

std::optional<FaceId> DecodeFaceId(int32_t code) {
  if (code <= 0) return std::nullopt;
  const auto bits = static_cast<uint32_t>(code);
  return FaceId{static_cast<int>(bits >> kFaceTriangleBits), static_cast<int>(bits & (kMaxFaceTriangles - 1))};
}

void FinishGpu() {
  glFinish();
}

void SetModelDrawState(bool cull_back_faces) {
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glDisable(GL_BLEND);
  glFrontFace(GL_CW);
  glCullFace(GL_BACK);
  if (cull_back_faces) {
    glEnable(GL_CULL_FACE);
  } else {
    glDisable(GL_CULL_FACE);
  }
}

Result<std::unique_ptr<RenderTarget>> RenderTarget::Create(int width, int height) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width < 1 || height < 1 || width > max_size || height > max_size) {
    return Error(ErrorCode::kInvalidArgument, "render target size " + SizeText(width, height) +
                                                  " must be at least 1x1 and at most " + SizeText(max_size, max_size));
  }
  std::unique_ptr<RenderTarget> target(new RenderTarget());
  target->width_ = width;
  target->height_ = height;
  glCreateTextures(GL_TEXTURE_2D, 1, &target->colour_);
  glTextureStorage2D(target->colour_, 1, GL_RGBA8, width, height);
  glTextureParameteri(target->colour_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(target->colour_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glCreateTextures(GL_TEXTURE_2D, 1, &target->surface_);
  glTextureStorage2D(target->surface_, 1, GL_RG32F, width, height);
  glCreateTextures(GL_TEXTURE_2D, 1, &target->ids_);
  glTextureStorage2D(target->ids_, 1, GL_RG32I, width, height);
  glCreateRenderbuffers(1, &target->depth_);
  glNamedRenderbufferStorage(target->depth_, GL_DEPTH_COMPONENT32F, width, height);
  glCreateFramebuffers(1, &target->framebuffer_);
  glNamedFramebufferTexture(target->framebuffer_, GL_COLOR_ATTACHMENT0, target->colour_, 0);
  glNamedFramebufferTexture(target->framebuffer_, GL_COLOR_ATTACHMENT1, target->surface_, 0);
  glNamedFramebufferTexture(target->framebuffer_, GL_COLOR_ATTACHMENT2, target->ids_, 0);
  glNamedFramebufferRenderbuffer(target->framebuffer_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, target->depth_);
  const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glNamedFramebufferDrawBuffers(target->framebuffer_, 3, buffers);
  const GLenum status = glCheckNamedFramebufferStatus(target->framebuffer_, GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    return Error(ErrorCode::kInternal, "the " + SizeText(width, height) + " render target is incomplete (status 0x" +
                                           std::to_string(status) + ")");
  }
  return target;
}

RenderTarget::~RenderTarget() {
  glDeleteFramebuffers(1, &framebuffer_);
  glDeleteRenderbuffers(1, &depth_);
  glDeleteTextures(1, &colour_);
  glDeleteTextures(1, &surface_);
  glDeleteTextures(1, &ids_);
}

void RenderTarget::BindAndClear(const Eigen::Vector3f& clear_srgb, bool surface, bool ids) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glViewport(0, 0, width_, height_);
  // The draw buffers are set before the clears, and the clears address them by index: the colour (0), the surface
  // (1) when requested, the ids (2) when requested. Changing the draw buffers after a clear would make llvmpipe run
  // the clear at once, as a pass of its own over the whole target, instead of in each tile as the tile is drawn.
  const GLenum selected[3] = {GL_COLOR_ATTACHMENT0, surface ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE},
                              ids ? GLenum{GL_COLOR_ATTACHMENT2} : GLenum{GL_NONE}};
  glNamedFramebufferDrawBuffers(framebuffer_, 3, selected);
  glDisable(GL_SCISSOR_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  const GLfloat colour[4] = {clear_srgb.x(), clear_srgb.y(), clear_srgb.z(), 0.0f};
  glClearNamedFramebufferfv(framebuffer_, GL_COLOR, 0, colour);
  if (surface) {
    const GLfloat far[4] = {std::numeric_limits<float>::infinity(), 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(framebuffer_, GL_COLOR, 1, far);
  }
  if (ids) {
    const GLint zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferiv(framebuffer_, GL_COLOR, 2, zero);
  }
  const GLfloat depth = 0.0f;
  glClearNamedFramebufferfv(framebuffer_, GL_DEPTH, 0, &depth);
}

Status RenderTarget::ReadColourBytes(unsigned format, cv::Mat& into, const char* what) const {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glNamedFramebufferReadBuffer(framebuffer_, GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ROW_LENGTH, static_cast<GLint>(into.step[0] / into.elemSize()));
  glReadPixels(0, 0, width_, height_, format, GL_UNSIGNED_BYTE, into.data);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    return Error(ErrorCode::kInternal,
                 std::string("reading the ") + what + " of the render target: GL error " + std::to_string(error));
  }
  return OkStatus();
}

Result<Image> RenderTarget::ReadColour() const {
  Image image(width_, height_, PixelFormat::kRgb8);
  cv::Mat pixels = image.mat();
  PRESIGHT_TRY(ReadColourBytes(GL_RGB, pixels, "colour"));
  return image;
}

Result<Image> RenderTarget::ReadChannel(int attachment, int channel, bool integer) const {
  cv::Mat both(height_, width_, integer ? CV_32SC2 : CV_32FC2);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glNamedFramebufferReadBuffer(framebuffer_, GL_COLOR_ATTACHMENT0 + attachment);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  glReadPixels(0, 0, width_, height_, integer ? GL_RG_INTEGER : GL_RG, integer ? GL_INT : GL_FLOAT, both.data);
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    return Error(ErrorCode::kInternal, "reading attachment " + std::to_string(attachment) +
                                           " of the render target: GL error " + std::to_string(error));
  }
  cv::Mat one;
  cv::extractChannel(both, one, channel);
  return Image(one);
}

Result<Image> RenderTarget::ReadDepth() const {
  return ReadChannel(1, 0, false);
}
Result<Image> RenderTarget::ReadTextureWeight() const {
  return ReadChannel(1, 1, false);
}

Status RenderTarget::ReadAlpha(cv::Mat& alpha) const {
  cv::Mat rgba(height_, width_, CV_8UC4);
  PRESIGHT_TRY(ReadColourBytes(GL_RGBA, rgba, "textured mask"));
  cv::extractChannel(rgba, alpha, 3);
  return OkStatus();
}

Result<Mask> RenderTarget::ReadTexturedMask() const {
  cv::Mat alpha;
  PRESIGHT_TRY(ReadAlpha(alpha));
  return Mask(cv::Mat(alpha > kTexturedAlpha));
}
Result<Mask> RenderTarget::ReadSeenMask() const {
  cv::Mat alpha;
  PRESIGHT_TRY(ReadAlpha(alpha));
  return Mask(cv::Mat(alpha > kSeenAlpha));
}
Result<TextureMasks> RenderTarget::ReadTextureMasks() const {
  cv::Mat alpha;
  PRESIGHT_TRY(ReadAlpha(alpha));
  return TextureMasks{Mask(cv::Mat(alpha > kTexturedAlpha)), Mask(cv::Mat(alpha > kSeenAlpha))};
}

Result<Image> RenderTarget::ReadPartIds() const {
  return ReadChannel(2, 0, true);
}
Result<Image> RenderTarget::ReadFaceIds() const {
  return ReadChannel(2, 1, true);
}

}  // namespace presight::render
