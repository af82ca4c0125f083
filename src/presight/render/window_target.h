// WindowTarget: an on-screen window (GLFW) that shows what a SceneRenderer drew into a RenderTarget.
//
// The window owns its own OpenGL 4.5 core context; while it is current, the renderer and its targets
// are created and used exactly as with a headless EglContext (one code path), and Present() blits the
// target's colour to the window (flipping rows: targets hold the top image row first, windows the
// bottom row) and swaps buffers. Only one window is supported per process (GLFW is initialized on the
// first Create and terminated with the last window).
#pragma once

#include <memory>
#include <string>

#include "presight/render/render_target.h"
#include "presight/util/status.h"

namespace presight::render {

struct WindowOptions {
  std::string title = "presight";
  int width = 1280;  // window size in screen coordinates
  int height = 720;
  bool vsync = true;  // swap on vertical blank
};

class WindowTarget {
 public:
  // Opens the window and makes its context current. kUnavailable with the reason when no display is
  // available (DISPLAY and WAYLAND_DISPLAY unset), glfwInit fails or the window/context cannot be
  // made; kInvalidArgument for a size below 1.
  static Result<std::unique_ptr<WindowTarget>> Create(const WindowOptions& options = {});
  ~WindowTarget();
  WindowTarget(const WindowTarget&) = delete;
  WindowTarget& operator=(const WindowTarget&) = delete;

  void MakeCurrent();
  // Whether the user asked to close the window; processes pending window events first.
  bool ShouldClose();
  // The size of the window's framebuffer in pixels.
  int framebuffer_width() const;
  int framebuffer_height() const;
  // Blits `target`'s colour over the whole window (scaled bilinearly when sizes differ) and swaps.
  Status Present(const RenderTarget& target);

 private:
  WindowTarget() = default;
  void* window_ = nullptr;  // GLFWwindow
};

}  // namespace presight::render
