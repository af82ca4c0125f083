// Speed of the simulated work cell's renderer (presight::sim::Renderer) on the built-in `workcell`:
// the light-map build (direct light and path-traced interreflection, once per lighting key), then the
// warm-cache stereo pair (left and right, 640x480, one sample per pixel) and the ray rate.
// Prints the cache build time, the median and p90 of the stereo pair over the frames, and Mrays/s.
//
//   sim_render_bench [frames=20] [texel_size=0.04] [indirect_samples=12] [threads=0]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "presight/model/scene.h"
#include "presight/model/workcell.h"
#include "presight/sim/renderer.h"
#include "presight/util/clock.h"

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  presight::sim::RenderOptions options;
  if (argc > 2) options.lighting.texel_size = std::atof(argv[2]);
  if (argc > 3) options.lighting.indirect_samples = std::atoi(argv[3]);
  if (argc > 4) options.threads = std::atoi(argv[4]);
  if (const presight::Status s = options.Validate(); !s.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", s.error().message().c_str());
    return 2;
  }
  auto scene = presight::model::LoadBuiltinScene("workcell");
  if (!scene.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", scene.error().message().c_str());
    return 1;
  }
  auto snapshot = scene->Snapshot(scene->InitialState());
  if (!snapshot.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", snapshot.error().message().c_str());
    return 1;
  }
  int triangles = 0;
  for (const auto& part : snapshot->parts) triangles += part.mesh->triangle_count();
  presight::sim::Renderer renderer(options);
  presight::Stopwatch build;
  if (const presight::Status s = renderer.Prepare(*snapshot); !s.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", s.error().message().c_str());
    return 1;
  }
  const double build_s = build.ElapsedSeconds();
  std::printf("workcell: %zu parts, %d triangles, %zu lights\n", snapshot->parts.size(), triangles,
              snapshot->lights.size());
  std::printf(
      "lighting cache: %lld texels (texel %.3f m, %d direct, %d indirect samples) built in %.2f s, "
      "%.1f Mrays, %.2f Mrays/s\n",
      static_cast<long long>(renderer.lighting().texel_count()), options.lighting.texel_size,
      options.lighting.direct_samples, options.lighting.indirect_samples, build_s,
      renderer.lighting().build_rays() * 1e-6, renderer.lighting().build_rays() * 1e-6 / build_s);
  // One untimed pair warms the ray tables.
  for (const char* camera : {"left", "right"}) {
    if (auto f = renderer.RenderCamera(*snapshot, camera); !f.ok()) {
      std::fprintf(stderr, "sim_render_bench: %s\n", f.error().message().c_str());
      return 1;
    }
  }
  std::vector<double> pair_ms;
  const int64_t rays_before = renderer.scene().rays_traced();
  presight::Stopwatch total;
  for (int i = 0; i < frames; ++i) {
    presight::Stopwatch pair;
    for (const char* camera : {"left", "right"}) {
      auto frame = renderer.RenderCamera(*snapshot, camera);
      if (!frame.ok()) return 1;
    }
    pair_ms.push_back(pair.ElapsedSeconds() * 1e3);
  }
  const double total_s = total.ElapsedSeconds();
  const int64_t rays = renderer.scene().rays_traced() - rays_before;
  std::sort(pair_ms.begin(), pair_ms.end());
  std::printf(
      "stereo pair 640x480 (warm cache, 1 spp): median %.1f ms, p90 %.1f ms over %d pairs; "
      "%.2f rays per pixel, %.2f Mrays/s\n",
      pair_ms[pair_ms.size() / 2], pair_ms[std::min(pair_ms.size() - 1, pair_ms.size() * 9 / 10)], frames,
      static_cast<double>(rays) / (frames * 2.0 * 640 * 480), rays * 1e-6 / total_s);
  return 0;
}
