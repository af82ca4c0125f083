#include "presight/render/egl_context.h"

#include <epoxy/gl.h>
#include <gtest/gtest.h>

#include <dirent.h>
#include <sched.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace presight::render {
namespace {

TEST(EglContext, HeadlessContextRendersIntoAFramebuffer) {
  auto context = EglContext::CreateHeadless();
  ASSERT_TRUE(context.ok()) << context.error().message();
  const GlInfo& info = (*context)->info();
  EXPECT_FALSE(info.renderer.empty());
  GLint major = 0;
  GLint minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  EXPECT_GE(major * 10 + minor, 45) << info.version;

  GLuint renderbuffer = 0;
  GLuint framebuffer = 0;
  glGenRenderbuffers(1, &renderbuffer);
  glBindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, 8, 4);
  glGenFramebuffers(1, &framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, renderbuffer);
  ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), static_cast<GLenum>(GL_FRAMEBUFFER_COMPLETE));
  glViewport(0, 0, 8, 4);
  glClearColor(1.0f, 0.5f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  std::array<unsigned char, 8 * 4 * 4> pixels{};
  glReadPixels(0, 0, 8, 4, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  EXPECT_EQ(pixels[0], 255);
  EXPECT_NEAR(pixels[1], 128, 1);
  EXPECT_EQ(pixels[2], 0);
  EXPECT_EQ(pixels[31 * 4 + 3], 255);
  glDeleteFramebuffers(1, &framebuffer);
  glDeleteRenderbuffers(1, &renderbuffer);
}

// This process's threads named llvmpipe-N: (N, thread id).
std::vector<std::pair<int, int>> RasterizerThreads() {
  std::vector<std::pair<int, int>> threads;
  DIR* tasks = opendir("/proc/self/task");
  if (tasks == nullptr) return threads;
  while (const dirent* entry = readdir(tasks)) {
    if (entry->d_name[0] == '.') continue;
    std::ifstream comm(std::string("/proc/self/task/") + entry->d_name + "/comm");
    std::string name;
    int index = -1;
    if (std::getline(comm, name) && std::sscanf(name.c_str(), "llvmpipe-%d", &index) == 1) {
      threads.emplace_back(index, std::atoi(entry->d_name));
    }
  }
  closedir(tasks);
  return threads;
}

TEST(EglContext, PinsEachSoftwareRasterizerThreadToItsOwnCore) {
  auto context = EglContext::CreateHeadless();
  ASSERT_TRUE(context.ok()) << context.error().message();
  const std::vector<std::pair<int, int>> threads = RasterizerThreads();
  if ((*context)->info().renderer.find("llvmpipe") == std::string::npos || threads.empty()) {
    GTEST_SKIP() << "no software rasterizer threads under " << (*context)->info().renderer;
  }
  EXPECT_EQ((*context)->info().rasterizer_threads_pinned, static_cast<int>(threads.size()));
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(sched_getaffinity(0, sizeof(allowed), &allowed), 0);
  std::vector<int> cores;
  for (int core = 0; core < CPU_SETSIZE; ++core) {
    if (CPU_ISSET(core, &allowed)) cores.push_back(core);
  }
  for (const auto& [index, tid] : threads) {
    cpu_set_t set;
    CPU_ZERO(&set);
    ASSERT_EQ(sched_getaffinity(tid, sizeof(set), &set), 0);
    EXPECT_EQ(CPU_COUNT(&set), 1) << "llvmpipe-" << index;
    EXPECT_TRUE(CPU_ISSET(cores[static_cast<std::size_t>(index) % cores.size()], &set)) << "llvmpipe-" << index;
  }
  // Pinning again finds the same threads and leaves them where they are.
  EXPECT_EQ(PinSoftwareRasterizerThreads(), static_cast<int>(threads.size()));
}

}  // namespace
}  // namespace presight::render
