#include "presight/render/window_target.h"

#include <epoxy/gl.h>
// GLFW after epoxy, without its own GL header.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <string>

#include "presight/render/egl_context.h"

namespace presight::render {
namespace {

std::string LastGlfwError() {
  const char* description = nullptr;
  const int code = glfwGetError(&description);
  if (code == GLFW_NO_ERROR) return "no GLFW error reported";
  return description != nullptr ? description : "GLFW error " + std::to_string(code);
}

int g_windows = 0;

}  // namespace

Result<std::unique_ptr<WindowTarget>> WindowTarget::Create(const WindowOptions& options) {
  if (options.width < 1 || options.height < 1) {
    return Error(ErrorCode::kInvalidArgument,
                 "window size " + SizeText(options.width, options.height) + " must be at least 1x1");
  }
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((display == nullptr || *display == '\0') && (wayland == nullptr || *wayland == '\0')) {
    return Error(ErrorCode::kUnavailable, "no display to open a window on (DISPLAY and WAYLAND_DISPLAY are unset)");
  }
  if (g_windows == 0 && glfwInit() != GLFW_TRUE) {
    return Error(ErrorCode::kUnavailable, "glfwInit failed: " + LastGlfwError());
  }
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (window == nullptr) {
    const std::string reason = LastGlfwError();
    if (g_windows == 0) glfwTerminate();
    return Error(ErrorCode::kUnavailable, "opening a " + SizeText(options.width, options.height) +
                                              " window with an OpenGL 4.5 core context failed: " + reason);
  }
  ++g_windows;
  glfwMakeContextCurrent(window);
  glfwSwapInterval(options.vsync ? 1 : 0);
  PinSoftwareRasterizerThreads();
  std::unique_ptr<WindowTarget> target(new WindowTarget());
  target->window_ = window;
  return target;
}

WindowTarget::~WindowTarget() {
  if (window_ != nullptr) {
    glfwDestroyWindow(static_cast<GLFWwindow*>(window_));
    if (--g_windows == 0) glfwTerminate();
  }
}

void WindowTarget::MakeCurrent() {
  glfwMakeContextCurrent(static_cast<GLFWwindow*>(window_));
}

bool WindowTarget::ShouldClose() {
  glfwPollEvents();
  return glfwWindowShouldClose(static_cast<GLFWwindow*>(window_)) == GLFW_TRUE;
}

int WindowTarget::framebuffer_width() const {
  int width = 0;
  int height = 0;
  glfwGetFramebufferSize(static_cast<GLFWwindow*>(window_), &width, &height);
  return width;
}

int WindowTarget::framebuffer_height() const {
  int width = 0;
  int height = 0;
  glfwGetFramebufferSize(static_cast<GLFWwindow*>(window_), &width, &height);
  return height;
}

Status WindowTarget::Present(const RenderTarget& target) {
  const int width = framebuffer_width();
  const int height = framebuffer_height();
  glNamedFramebufferReadBuffer(target.framebuffer(), GL_COLOR_ATTACHMENT0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  // Destination rows reversed: the target's first row is the top of the image.
  glBlitNamedFramebuffer(target.framebuffer(), 0, 0, 0, target.width(), target.height(), 0, height, width, 0,
                         GL_COLOR_BUFFER_BIT,
                         target.width() == width && target.height() == height ? GL_NEAREST : GL_LINEAR);
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    return Error(ErrorCode::kInternal, "blitting the render target to the window: GL error " + std::to_string(error));
  }
  glfwSwapBuffers(static_cast<GLFWwindow*>(window_));
  return OkStatus();
}

}  // namespace presight::render
