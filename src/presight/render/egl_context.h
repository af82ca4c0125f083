// A headless OpenGL 4.5 core context through EGL.
//
// presight renders off-screen on every machine: with a GPU driver where there is one, with Mesa's
// llvmpipe on CPU-only machines. EglContext tries, in order, the surfaceless platform
// (EGL_MESA_platform_surfaceless), the device platform (EGL_EXT_platform_device, one display per
// GPU) and the default display, and asks for an OpenGL 4.5 core profile context that renders
// without a window surface (EGL_KHR_surfaceless_context): all drawing goes to framebuffer objects.
// A window target (GLFW) uses the same GL code on top of its own context.
//
// OpenGL entry points are loaded by libepoxy, so no GL header other than <epoxy/gl.h> is needed.
// A context is current on one thread at a time; MakeCurrent() binds it to the calling thread.
#pragma once

#include <memory>
#include <string>

#include "presight/util/status.h"

namespace presight::render {

struct EglContextOptions {
  int gl_major = 4;
  int gl_minor = 5;
  bool debug = false;  // a debug context (GL_KHR_debug messages)
  // Pin the software rasterizer's threads one to a core (PinSoftwareRasterizerThreads).
  bool pin_rasterizer_threads = true;
};

// What the context runs on, for `presight info` and reports.
struct GlInfo {
  std::string platform;  // "surfaceless", "device", "default"
  std::string egl_version;
  std::string vendor;
  std::string renderer;               // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version;                // e.g. "4.5 (Core Profile) Mesa 22.3.6"
  int rasterizer_threads_pinned = 0;  // PinSoftwareRasterizerThreads when the context was made
};

// Pins each of this process's llvmpipe rasterizer threads ("llvmpipe-N") to one core of those the process may
// run on, thread N to the N-th (modulo their number), and returns how many it pinned (0 under a GPU driver,
// which has no such threads). A frame's tiles are shared out among these threads and the frame ends when all
// are done, so two of them on one core while another core idles doubles the frame: left to itself the
// scheduler sometimes wakes both on the same core after a wait and keeps them there for the whole frame
// (docs/benchmarks.md: about half of a session's frames at 1280x720 on two cores took 12-13 ms instead of 8).
// Other threads still run on every core. Threads it cannot pin are left as they are.
int PinSoftwareRasterizerThreads();

class EglContext {
 public:
  // Creates the context and makes it current on the calling thread. kUnavailable with the reason
  // (which step failed, with the EGL error code) when this machine cannot provide one.
  static Result<std::unique_ptr<EglContext>> CreateHeadless(const EglContextOptions& options = {});

  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  Status MakeCurrent();
  const GlInfo& info() const { return info_; }

 private:
  EglContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  GlInfo info_;
};

}  // namespace presight::render
