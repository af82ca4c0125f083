// `presight info`: build configuration, dependency versions, and whether headless OpenGL works.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>

#include "presight/exe/command.h"
#include "presight/render/egl_context.h"
#include "presight/util/build_info.h"

namespace presight::exe {

void RegisterInfoCommand(CommandRegistry& registry) {
  auto json = std::make_shared<bool>(false);
  CLI::App* app = registry.AddCommand(
      nullptr, "info",
      "Print build configuration, dependency versions and whether headless "
      "OpenGL (EGL) works here",
      [json]() {
        const BuildInfo& build = GetBuildInfo();
        nlohmann::json out;
        out["version"] = build.version;
        out["git_revision"] = build.git_revision;
        out["build_type"] = build.build_type;
        out["compiler"] = build.compiler;
        out["sanitizers"] = build.sanitizers;
        for (const auto& [name, version] : build.dependencies) {
          out["dependencies"][name] = version;
        }
        const auto context = render::EglContext::CreateHeadless();
        nlohmann::json gl;
        gl["available"] = context.ok();
        if (context.ok()) {
          const render::GlInfo& info = (*context)->info();
          gl["platform"] = info.platform;
          gl["egl_version"] = info.egl_version;
          gl["vendor"] = info.vendor;
          gl["renderer"] = info.renderer;
          gl["version"] = info.version;
          gl["rasterizer_threads_pinned"] = info.rasterizer_threads_pinned;
        } else {
          gl["reason"] = context.error().message();
        }
        out["headless_opengl"] = gl;
        if (*json) {
          std::cout << out.dump(2) << "\n";
          return 0;
        }
        std::printf("presight %s (%s), %s build, %s%s\n", build.version.c_str(), build.git_revision.c_str(),
                    build.build_type.c_str(), build.compiler.c_str(), build.sanitizers ? ", sanitizers" : "");
        std::printf("dependencies:\n");
        for (const auto& [name, version] : build.dependencies) {
          std::printf("  %-14s %s\n", name.c_str(), version.c_str());
        }
        if (context.ok()) {
          const render::GlInfo& info = (*context)->info();
          std::printf("headless OpenGL: yes (EGL %s, %s platform)\n  %s\n  %s\n", info.egl_version.c_str(),
                      info.platform.c_str(), info.renderer.c_str(), info.version.c_str());
          if (info.rasterizer_threads_pinned > 0) {
            std::printf("  %d software rasterizer threads, one to a core\n", info.rasterizer_threads_pinned);
          }
        } else {
          std::printf("headless OpenGL: no (%s)\n", context.error().message().c_str());
        }
        return 0;
      });
  app->add_flag("--json", *json, "Print JSON");
}

}  // namespace presight::exe
