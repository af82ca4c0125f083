#include "presight/render/egl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <dirent.h>
#include <sched.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string_view>
#include <vector>

namespace presight::render {
namespace {

std::string EglErrorName(EGLint error) {
  switch (error) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    default: {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "EGL error 0x%04x", static_cast<unsigned>(error));
      return buffer;
    }
  }
}

Error EglFailure(std::string_view step) {
  return Error(ErrorCode::kUnavailable, std::string(step) + " failed (" + EglErrorName(eglGetError()) + ")");
}

bool HasExtension(const char* extensions, std::string_view name) {
  if (extensions == nullptr) return false;
  std::string_view all(extensions);
  std::size_t pos = 0;
  while ((pos = all.find(name, pos)) != std::string_view::npos) {
    const bool starts = pos == 0 || all[pos - 1] == ' ';
    const bool ends = pos + name.size() == all.size() || all[pos + name.size()] == ' ';
    if (starts && ends) return true;
    pos += name.size();
  }
  return false;
}

// One display per candidate platform, best first.
struct Candidate {
  EGLDisplay display;
  const char* platform;
};

std::vector<Candidate> CandidateDisplays() {
  std::vector<Candidate> candidates;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (HasExtension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) candidates.push_back({d, "surfaceless"});
  }
  if (HasExtension(client, "EGL_EXT_platform_device") && HasExtension(client, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[8];
    EGLint count = 0;
    if (eglQueryDevicesEXT(8, devices, &count) == EGL_TRUE) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY) candidates.push_back({d, "device"});
      }
    }
  }
  EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d != EGL_NO_DISPLAY) candidates.push_back({d, "default"});
  return candidates;
}

std::string GlString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s != nullptr ? s : "";
}

}  // namespace

int PinSoftwareRasterizerThreads() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0) return 0;
  std::vector<int> cores;
  for (int core = 0; core < CPU_SETSIZE; ++core) {
    if (CPU_ISSET(core, &allowed)) cores.push_back(core);
  }
  if (cores.empty()) return 0;
  DIR* tasks = opendir("/proc/self/task");
  if (tasks == nullptr) return 0;
  int pinned = 0;
  while (const dirent* entry = readdir(tasks)) {
    const std::string tid = entry->d_name;
    if (tid.empty() || tid[0] == '.') continue;
    std::ifstream comm("/proc/self/task/" + tid + "/comm");
    std::string name;
    if (!std::getline(comm, name)) continue;
    int index = -1;
    char rest = 0;
    if (std::sscanf(name.c_str(), "llvmpipe-%d%c", &index, &rest) != 1 || index < 0) continue;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cores[static_cast<std::size_t>(index) % cores.size()], &one);
    if (sched_setaffinity(static_cast<pid_t>(std::atoi(tid.c_str())), sizeof(one), &one) == 0) ++pinned;
  }
  closedir(tasks);
  return pinned;
}

Result<std::unique_ptr<EglContext>> EglContext::CreateHeadless(const EglContextOptions& options) {
  const std::vector<Candidate> candidates = CandidateDisplays();
  if (candidates.empty()) return EglFailure("finding an EGL display");
  Error last(ErrorCode::kUnavailable, "no EGL display could be initialized");
  for (const Candidate& candidate : candidates) {
    EGLint major = 0;
    EGLint minor = 0;
    if (eglInitialize(candidate.display, &major, &minor) != EGL_TRUE) {
      last = EglFailure(std::string("eglInitialize on the ") + candidate.platform + " platform");
      continue;
    }
    const char* display_extensions = eglQueryString(candidate.display, EGL_EXTENSIONS);
    if (!HasExtension(display_extensions, "EGL_KHR_surfaceless_context")) {
      last = Error(ErrorCode::kUnavailable,
                   std::string("the ") + candidate.platform + " EGL display lacks EGL_KHR_surfaceless_context");
      eglTerminate(candidate.display);
      continue;
    }
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
      last = EglFailure("eglBindAPI(EGL_OPENGL_API)");
      eglTerminate(candidate.display);
      continue;
    }
    const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE,
                                        EGL_OPENGL_BIT,
                                        EGL_SURFACE_TYPE,
                                        0,
                                        EGL_RED_SIZE,
                                        8,
                                        EGL_GREEN_SIZE,
                                        8,
                                        EGL_BLUE_SIZE,
                                        8,
                                        EGL_NONE};
    EGLConfig config = nullptr;
    EGLint config_count = 0;
    if (eglChooseConfig(candidate.display, config_attributes, &config, 1, &config_count) != EGL_TRUE ||
        config_count == 0) {
      // Some drivers list no config without a surface type; fall back to no config at all.
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                         options.gl_major,
                                         EGL_CONTEXT_MINOR_VERSION,
                                         options.gl_minor,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_CONTEXT_OPENGL_DEBUG,
                                         options.debug ? EGL_TRUE : EGL_FALSE,
                                         EGL_NONE};
    EGLContext context = eglCreateContext(candidate.display, config, EGL_NO_CONTEXT, context_attributes);
    if (context == EGL_NO_CONTEXT) {
      last = EglFailure("creating an OpenGL " + std::to_string(options.gl_major) + "." +
                        std::to_string(options.gl_minor) + " core context on the " + candidate.platform + " platform");
      eglTerminate(candidate.display);
      continue;
    }
    if (eglMakeCurrent(candidate.display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE) {
      last = EglFailure("eglMakeCurrent without a surface");
      eglDestroyContext(candidate.display, context);
      eglTerminate(candidate.display);
      continue;
    }
    std::unique_ptr<EglContext> result(new EglContext());
    result->display_ = candidate.display;
    result->context_ = context;
    result->info_.platform = candidate.platform;
    result->info_.egl_version = std::to_string(major) + "." + std::to_string(minor);
    result->info_.vendor = GlString(GL_VENDOR);
    result->info_.renderer = GlString(GL_RENDERER);
    result->info_.version = GlString(GL_VERSION);
    if (options.pin_rasterizer_threads) result->info_.rasterizer_threads_pinned = PinSoftwareRasterizerThreads();
    return result;
  }
  return last;
}

EglContext::~EglContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

Status EglContext::MakeCurrent() {
  if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE) {
    return EglFailure("eglMakeCurrent");
  }
  return OkStatus();
}

}  // namespace presight::render
