// Speed of the simulated work cell's renderer (presight::sim::Renderer) on the built-in `workcell`:
// the light-map build (direct light and path-traced interreflection, once per lighting key), then the
// warm-cache stereo pair (left and right, 640x480, one sample per pixel) and the ray rate.
// Prints the cache build time, the median and p90 of the stereo pair over the frames, and Mrays/s, for
// primary rays traced in packets (the default) and one at a time (the reference path), alternating pair
// by pair in this process, and the speed-up; `paths` = packets or single times only that one (for
// profiling). Then the arm moves and the light maps update incrementally: the texels recomputed and the
// time against the full build.
//
//   sim_render_bench [frames=20] [texel_size=0.04] [indirect_samples=12] [threads=0] [paths=both]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "presight/model/scene.h"
#include "presight/model/workcell.h"
#include "presight/sim/renderer.h"
#include "presight/util/clock.h"

namespace {

// CPU time of this process, all threads [s].
double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  presight::sim::RenderOptions options;
  if (argc > 2) options.lighting.texel_size = std::atof(argv[2]);
  if (argc > 3) options.lighting.indirect_samples = std::atoi(argv[3]);
  if (argc > 4) options.threads = std::atoi(argv[4]);
  const std::string paths_arg = argc > 5 ? argv[5] : "both";
  if (paths_arg != "both" && paths_arg != "packets" && paths_arg != "single") {
    std::fprintf(stderr, "sim_render_bench: paths = '%s' must be both, packets or single\n", paths_arg.c_str());
    return 2;
  }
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
  // One untimed pair per path warms the ray tables; the two paths must agree.
  presight::sim::RenderOptions scalar_options = options;
  scalar_options.packets = false;
  presight::sim::RenderOptions packet_options = options;
  packet_options.packets = true;
  int differing_ids = 0;
  double max_radiance_difference = 0.0;
  for (const char* camera : {"left", "right"}) {
    renderer.SetOptions(scalar_options);
    auto scalar = renderer.RenderCamera(*snapshot, camera);
    renderer.SetOptions(packet_options);
    auto packet = renderer.RenderCamera(*snapshot, camera);
    if (!scalar.ok() || !packet.ok()) {
      std::fprintf(stderr, "sim_render_bench: %s\n", (scalar.ok() ? packet.error() : scalar.error()).message().c_str());
      return 1;
    }
    differing_ids += cv::countNonZero(scalar->part_ids.mat() != packet->part_ids.mat());
    max_radiance_difference =
        std::max(max_radiance_difference, cv::norm(scalar->radiance.mat(), packet->radiance.mat(), cv::NORM_INF));
  }
  // Pixels may differ where two parts' faces coincide (the same depth; either hit is right).
  std::printf("packets vs one ray at a time: %d pixels with another part, max radiance difference %.3g\n",
              differing_ids, max_radiance_difference);
  // The two paths alternate pair by pair, so that load from other processes falls on both alike.
  struct PathTimes {
    const char* name;
    presight::sim::RenderOptions options;
    std::vector<double> pair_ms;
    int64_t rays = 0;
    double seconds = 0.0;
    double cpu_seconds = 0.0;  // process CPU time (all threads), less sensitive to other processes' load
  };
  PathTimes paths[2] = {{"packets (rtcIntersect16)", packet_options, {}, 0, 0.0, 0.0},
                        {"one ray at a time (rtcIntersect1)", scalar_options, {}, 0, 0.0, 0.0}};
  const bool run[2] = {paths_arg != "single", paths_arg != "packets"};
  for (int i = 0; i < frames; ++i) {
    for (int p = 0; p < 2; ++p) {
      if (!run[p]) continue;
      PathTimes& path = paths[p];
      renderer.SetOptions(path.options);
      const int64_t rays_before = renderer.scene().rays_traced();
      const double cpu_before = CpuSeconds();
      presight::Stopwatch pair;
      for (const char* camera : {"left", "right"}) {
        auto frame = renderer.RenderCamera(*snapshot, camera);
        if (!frame.ok()) return 1;
      }
      const double seconds = pair.ElapsedSeconds();
      path.pair_ms.push_back(seconds * 1e3);
      path.seconds += seconds;
      path.cpu_seconds += CpuSeconds() - cpu_before;
      path.rays += renderer.scene().rays_traced() - rays_before;
    }
  }
  double medians[2];
  for (int p = 0; p < 2; ++p) {
    PathTimes& path = paths[p];
    if (!run[p]) continue;
    std::sort(path.pair_ms.begin(), path.pair_ms.end());
    medians[p] = path.pair_ms[path.pair_ms.size() / 2];
    std::printf(
        "stereo pair 640x480 (warm cache, 1 spp), %s: median %.1f ms, p90 %.1f ms over %d pairs; "
        "%.2f rays per pixel, %.2f Mrays/s (whole frame time); CPU %.1f ms per pair\n",
        path.name, medians[p], path.pair_ms[std::min(path.pair_ms.size() - 1, path.pair_ms.size() * 9 / 10)], frames,
        static_cast<double>(path.rays) / (frames * 2.0 * 640 * 480), path.rays * 1e-6 / path.seconds,
        path.cpu_seconds * 1e3 / frames);
  }
  if (run[0] && run[1]) {
    std::printf("speed-up of packets over one ray at a time (medians): %.2fx\n", medians[1] / medians[0]);
  }

  // The arm moves (elbow by 0.1 rad): the light maps update incrementally, against the full build above.
  presight::model::SceneState moved_state = scene->InitialState();
  moved_state.robot_q[2] += 0.1;
  auto moved = scene->Snapshot(moved_state);
  if (!moved.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", moved.error().message().c_str());
    return 1;
  }
  presight::Stopwatch update;
  if (const presight::Status s = renderer.Prepare(*moved); !s.ok()) {
    std::fprintf(stderr, "sim_render_bench: %s\n", s.error().message().c_str());
    return 1;
  }
  const double update_s = update.ElapsedSeconds();
  int moved_parts = 0;
  for (std::size_t p = 0; p < moved->parts.size(); ++p) {
    const presight::Rigid3& a = moved->parts[p].world_from_part;
    const presight::Rigid3& b = snapshot->parts[p].world_from_part;
    moved_parts += a.translation() == b.translation() && a.rotation().coeffs() == b.rotation().coeffs() ? 0 : 1;
  }
  std::printf(
      "arm moved (elbow +0.1 rad, %d parts moved): %s light-map update of %lld of %lld texels in %.2f s "
      "(%.1f Mrays), %.1fx faster than the full build\n",
      moved_parts, renderer.lighting().incremental_updates() > 0 ? "incremental" : "full",
      static_cast<long long>(renderer.lighting().last_update_texels()),
      static_cast<long long>(renderer.lighting().texel_count()), update_s, renderer.lighting().build_rays() * 1e-6,
      build_s / update_s);
  return 0;
}
