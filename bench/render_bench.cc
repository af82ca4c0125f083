// Frame time of the operator's rasterizer (presight::render::SceneRenderer) on a headless context:
// the projective-textured draw of a work-cell-like scene of about 20k triangles from a display camera
// at 1280x720, textured from one delayed 1280x720 camera image with lens distortion while parts have
// moved since it was taken, and the same view drawn from the texture-space memory (render/atlas_renderer.h:
// the image baked once into the model's texture atlas, then one atlas lookup per pixel), against the
// baseline of a full-screen textured quad (a 1280x720 image drawn to the 1280x720 target) in the same
// process. Each frame ends with glFinish, so the times are
// the whole rendering work. Prints p50, p99 and mean for both and the ratio of the medians.
//
//   render_bench [frames=300] [width=1280] [height=720] [folder for source.png, predicted.png, model.png]
#include <epoxy/gl.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "presight/image/image_io.h"
#include "presight/model/mesh.h"
#include "presight/model/workcell.h"
#include "presight/photometry/texture_atlas.h"
#include "presight/predict/predictive_display.h"
#include "presight/render/atlas_renderer.h"
#include "presight/render/egl_context.h"
#include "presight/render/scene_renderer.h"

namespace {

using presight::CameraModel;
using presight::Image;
using presight::PixelFormat;
using presight::Rigid3;
namespace model = presight::model;
namespace render = presight::render;

struct Timing {
  double p50 = 0.0;
  double p99 = 0.0;
  double mean = 0.0;
  double cpu_mean = 0.0;  // process CPU time per frame, all threads (the driver's included)
  // Until the draw's calls returned, before glFinish: the main thread's part of a frame (llvmpipe bins the
  // whole frame there before its threads shade any pixel).
  double submit_p50 = 0.0;
};

double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * t.tv_sec + 1e-6 * t.tv_nsec;
}

Timing Summarize(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  Timing t;
  t.p50 = ms[ms.size() / 2];
  t.p99 = ms[std::min(ms.size() - 1, static_cast<size_t>(std::ceil(0.99 * ms.size())) - 1)];
  for (double m : ms) t.mean += m / ms.size();
  return t;
}

template <typename Draw>
Timing TimeFrames(int frames, Draw draw) {
  for (int i = 0; i < 10; ++i) draw();  // warm-up: uploads, shader compilation in the driver
  glFinish();
  std::vector<double> ms;
  std::vector<double> submit_ms;
  ms.reserve(frames);
  submit_ms.reserve(frames);
  const double cpu_start = ProcessCpuMs();
  for (int i = 0; i < frames; ++i) {
    const auto start = std::chrono::steady_clock::now();
    draw();
    submit_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    glFinish();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  const double cpu = (ProcessCpuMs() - cpu_start) / frames;
  Timing t = Summarize(std::move(ms));
  t.cpu_mean = cpu;
  t.submit_p50 = Summarize(std::move(submit_ms)).p50;
  return t;
}

Image Procedural(int size, int seed, const cv::Vec3b& base) {
  Image image(size, size, PixelFormat::kRgb8);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-25, 25);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const int brick = ((x / 32 + (y / 16) % 2) % 2) * 20 - ((y % 16 == 0 || x % 32 == 0) ? 60 : 0);
      const int n = noise(rng) + brick;
      image.At<cv::Vec3b>(x, y) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(base[0] + n), cv::saturate_cast<uint8_t>(base[1] + n),
                    cv::saturate_cast<uint8_t>(base[2] + n));
    }
  }
  return image;
}

struct Scene {
  std::vector<model::PosedPart> parts;
  std::shared_ptr<const std::vector<model::Material>> materials;
  std::shared_ptr<const std::vector<model::Texture>> textures;
  int triangles = 0;

  void Add(int id, model::TriangleMesh mesh, int material, const Rigid3& world_from_part) {
    model::PosedPart part;
    part.part_id = id;
    part.object_id = id;
    part.name = "part_" + std::to_string(id);
    triangles += mesh.triangle_count();
    part.mesh = std::make_shared<const model::TriangleMesh>(std::move(mesh));
    part.material = material;
    part.world_from_part = world_from_part;
    parts.push_back(std::move(part));
  }
  model::SceneSnapshot Snapshot() const {
    model::SceneSnapshot snapshot;
    snapshot.parts = parts;
    snapshot.materials = materials;
    snapshot.textures = textures;
    return snapshot;
  }
};

Rigid3 Pose(double roll, double pitch, double yaw, const Eigen::Vector3d& t) {
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())),
                t);
}

// A 6 m x 5 m x 3 m room (z up) with a table, a motor, pipes, elbows, spheres and boxes.
Scene MakeWorkCell() {
  Scene scene;
  std::vector<model::Texture> textures(3);
  textures[0].name = "concrete";
  textures[0].image = Procedural(256, 1, cv::Vec3b(150, 150, 145));
  textures[1].name = "brick";
  textures[1].image = Procedural(256, 2, cv::Vec3b(160, 80, 60));
  textures[2].name = "tiles";
  textures[2].image = Procedural(256, 3, cv::Vec3b(200, 200, 210));
  std::vector<model::Material> materials(6);
  materials[0].albedo = {0.8f, 0.8f, 0.8f}, materials[0].texture = 0, materials[0].uv_scale = 0.5f;
  materials[1].albedo = {0.9f, 0.9f, 0.9f}, materials[1].texture = 1, materials[1].uv_scale = 0.5f;
  materials[2].albedo = {0.9f, 0.9f, 0.9f}, materials[2].texture = 2, materials[2].uv_scale = 1.0f;
  materials[3].albedo = {0.55f, 0.35f, 0.1f};
  materials[4].albedo = {0.2f, 0.3f, 0.6f};
  materials[5].albedo = {0.6f, 0.6f, 0.6f};
  scene.textures = std::make_shared<const std::vector<model::Texture>>(std::move(textures));
  scene.materials = std::make_shared<const std::vector<model::Material>>(std::move(materials));
  const double pi = std::numbers::pi;
  int id = 1;
  scene.Add(id++, model::MakePlane(6.0, 5.0, 12, 10), 0, Pose(0, 0, 0, {0, 0, 0}));                // floor
  scene.Add(id++, model::MakePlane(6.0, 3.0, 12, 6), 1, Pose(pi / 2, 0, 0, {0, 2.5, 1.5}));        // back wall
  scene.Add(id++, model::MakePlane(5.0, 3.0, 10, 6), 2, Pose(pi / 2, 0, pi / 2, {-3.0, 0, 1.5}));  // left wall
  scene.Add(id++, model::MakePlane(5.0, 3.0, 10, 6), 2, Pose(pi / 2, 0, -pi / 2, {3.0, 0, 1.5}));  // right wall
  scene.Add(id++, model::MakeBox({1.6, 0.8, 0.05}), 3, Pose(0, 0, 0, {0.0, 0.8, 0.75}));           // table top
  for (int leg = 0; leg < 4; ++leg) {
    scene.Add(id++, model::MakeBox({0.05, 0.05, 0.72}), 3,
              Pose(0, 0, 0, {leg % 2 ? 0.75 : -0.75, leg / 2 ? 1.15 : 0.45, 0.36}));
  }
  scene.Add(id++, model::MakeCylinder(0.15, 0.4, 64), 4, Pose(0, pi / 2, 0, {0.0, 0.8, 0.93}));    // motor
  scene.Add(id++, model::MakeCylinder(0.16, 0.03, 64), 5, Pose(0, pi / 2, 0, {0.22, 0.8, 0.93}));  // end cap
  for (int i = 0; i < 4; ++i) {
    scene.Add(id++, model::MakeSphere(0.12 + 0.03 * i, 52), 5 - i % 2, Pose(0, 0, 0, {-2.0 + 1.3 * i, -1.5, 0.2}));
  }
  for (int i = 0; i < 8; ++i) {  // pipes along the back wall
    scene.Add(id++, model::MakeCylinder(0.05, 5.0, 48), 5, Pose(0, pi / 2, 0, {0.0, 2.4, 0.5 + 0.3 * i}));
  }
  for (int i = 0; i < 4; ++i) {  // elbows
    scene.Add(id++, model::MakeTorusSection(0.3, 0.05, pi / 2, 32, 24), 5,
              Pose(pi / 2, 0, 0, {-2.7, 2.1, 0.6 + 0.5 * i}));
  }
  for (int i = 0; i < 24; ++i) {  // boxes on the floor and the table
    scene.Add(id++, model::MakeBox({0.2, 0.15, 0.1 + 0.02 * (i % 5)}), 3 + i % 3,
              Pose(0, 0, 0.3 * i, {-2.5 + 0.22 * i, -0.5 + 0.1 * (i % 4), 0.05 + 0.01 * (i % 5)}));
  }
  return scene;
}

// An OpenCV camera at `position` looking at `target`, with z up in the world.
Rigid3 LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - position).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  return Rigid3(r, position);
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  const int width = argc > 2 ? std::atoi(argv[2]) : 1280;
  const int height = argc > 3 ? std::atoi(argv[3]) : 720;
  const std::string folder = argc > 4 ? argv[4] : "";
  if (frames < 10 || width < 16 || height < 16) {
    std::fprintf(stderr, "usage: render_bench [frames >= 10] [width >= 16] [height >= 16] [folder] [session]\n");
    return 2;
  }
  auto context = render::EglContext::CreateHeadless();
  if (!context.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", context.error().message().c_str());
    return 1;
  }
  auto renderer_or = render::SceneRenderer::Create();
  auto target_or = render::RenderTarget::Create(width, height);
  if (!renderer_or.ok() || !target_or.ok()) {
    std::fprintf(stderr, "render_bench: %s\n",
                 (!renderer_or.ok() ? renderer_or.error() : target_or.error()).message().c_str());
    return 1;
  }
  render::SceneRenderer& renderer = **renderer_or;
  render::RenderTarget& target = **target_or;

  // The built-in work cell when the model module provides it (t_r: initial state; t_p: the arm and the
  // head's pan-tilt unit have moved), else a room of primitives of about the same size.
  model::SceneSnapshot then;
  model::SceneSnapshot now;
  std::string scene_name;
  CameraModel source_camera;
  Rigid3 world_from_source;
  Rigid3 world_from_display;
  auto workcell = model::LoadBuiltinScene("workcell");
  std::optional<model::SceneSnapshot> workcell_then;
  std::optional<model::SceneSnapshot> workcell_now;
  if (workcell.ok()) {
    const model::SceneState state_then = workcell->InitialState();
    model::SceneState state_now = state_then;
    state_now.robot_q += presight::robot::JointVector::Constant(0.08);
    auto snapshot_then = workcell->Snapshot(state_then);
    auto snapshot_now = workcell->Snapshot(state_now);
    if (snapshot_then.ok() && snapshot_now.ok() && snapshot_then->FindCamera("left") != nullptr) {
      workcell_then = std::move(*snapshot_then);
      workcell_now = std::move(*snapshot_now);
    }
  }
  int triangles = 0;
  if (workcell_then) {
    scene_name = "built-in workcell";
    then = *workcell_then;
    now = *workcell_now;
    const model::PosedCamera& left = *then.FindCamera("left");
    source_camera = left.spec.model;
    world_from_source = left.world_from_camera;
    // The operator's head: 5 cm to the right of and 2 cm above the camera at t_r.
    world_from_display = world_from_source * Rigid3::Translation(Eigen::Vector3d(0.05, -0.02, 0.0));
  } else {
    scene_name = "primitive room (workcell unavailable: " +
                 (workcell.ok() ? std::string("no camera 'left'") : workcell.error().message()) + ")";
    Scene scene = MakeWorkCell();
    then = scene.Snapshot();
    now = scene.Snapshot();
    // By t_p the motor's end cap and a few boxes have moved.
    for (model::PosedPart& part : now.parts) {
      if (part.part_id == 11 || part.part_id % 7 == 0) {
        part.world_from_part = Rigid3::Translation(Eigen::Vector3d(0.1, -0.05, 0.02)) * part.world_from_part;
      }
    }
    source_camera.width = 640;
    source_camera.height = 480;
    source_camera.fx = source_camera.fy = 600.0;
    source_camera.cx = 319.5;
    source_camera.cy = 239.5;
    source_camera.distortion.k1 = -0.12;
    source_camera.distortion.k2 = 0.03;
    source_camera.distortion.p1 = 0.0005;
    world_from_source = LookAt({0.3, -2.4, 1.9}, {0.0, 0.8, 0.9});
    world_from_display = LookAt({0.6, -2.3, 1.8}, {0.0, 0.8, 0.9});
  }
  for (const model::PosedPart& part : now.parts) triangles += part.mesh != nullptr ? part.mesh->triangle_count() : 0;

  // The source: the head camera's image at t_r, the model view drawn from it (its lens distortion is not
  // simulated in the image; the lookup through the distortion costs the same).
  render::RenderCamera source_view;
  source_view.model = render::UndistortedCamera(source_camera);
  source_view.world_from_camera = world_from_source;
  source_view.near_plane = 0.05;
  source_view.far_plane = 30.0;
  auto source_target = render::RenderTarget::Create(source_camera.width, source_camera.height);
  if (!source_target.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", source_target.error().message().c_str());
    return 1;
  }
  render::DrawOptions photo_options;
  photo_options.shading = render::Shading::kUnlit;
  if (auto status = renderer.DrawModel(then, source_view, photo_options, **source_target); !status.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", status.error().message().c_str());
    return 1;
  }
  auto photo = (*source_target)->ReadColour();
  render::SourceImage source;
  source.image = *photo;
  source.camera = source_camera;
  source.world_from_camera = world_from_source;
  if (auto status = renderer.SetSource(0, source, then); !status.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", status.error().message().c_str());
    return 1;
  }
  // The display camera at the target size with the source's field of view.
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = source_camera.fx * width / source_camera.width;
  camera.cx = 0.5 * width - 0.5;
  camera.cy = 0.5 * height - 0.5;
  render::RenderCamera display = source_view;
  display.model = camera;
  display.world_from_camera = world_from_display;
  // The quad baseline draws a full-size image.
  Image frame_image(width, height, PixelFormat::kRgb8);
  cv::resize(photo->mat(), frame_image.mat(), frame_image.mat().size());
  // `render_bench FRAMES W H "" session`: only the session's display and the quad (for profiling).
  if (argc > 5 && std::string(argv[5]) == "session" && workcell.ok()) {
    auto shown = presight::predict::PredictiveDisplay::Create(*workcell, {});
    if (!shown.ok() || !renderer.SetImage(frame_image).ok()) return 1;
    // One image received first, as in a session: the atlas holds texels an image saw.
    presight::predict::ReceivedImage received;
    received.image = *photo;
    received.camera = source_camera;
    received.world_from_camera = world_from_source;
    received.joints = workcell->InitialState().robot_q;
    if (auto got = (*shown)->Receive(received); !got.ok()) {
      std::fprintf(stderr, "render_bench: %s\n", got.error().message().c_str());
      return 1;
    }
    bool bad = false;
    const Timing t = TimeFrames(frames, [&] { bad |= !(*shown)->Render(0.0, display, target).ok(); });
    // What the rasterizer shades: llvmpipe runs the fragment shader on whole 4x4 blocks, so a block on a
    // triangle's edge or behind nearer surfaces costs lanes that no pixel shows.
    GLuint queries[2] = {0, 0};
    glGenQueries(2, queries);
    glBeginQuery(GL_FRAGMENT_SHADER_INVOCATIONS_ARB, queries[0]);
    glBeginQuery(GL_SAMPLES_PASSED, queries[1]);
    bad |= !(*shown)->Render(0.0, display, target).ok();
    glEndQuery(GL_SAMPLES_PASSED);
    glEndQuery(GL_FRAGMENT_SHADER_INVOCATIONS_ARB);
    GLuint64 invocations = 0, passed = 0;
    glGetQueryObjectui64v(queries[0], GL_QUERY_RESULT, &invocations);
    glGetQueryObjectui64v(queries[1], GL_QUERY_RESULT, &passed);
    glDeleteQueries(2, queries);
    // The occlusion cut (AtlasRenderer::set_draw_occlusion_cut) off and on, alternated: its CPU work against what
    // the rasterizer saves, and the image either way.
    auto* atlas = const_cast<render::AtlasRenderer*>((*shown)->atlas());
    Timing cut_timing[2];
    if (atlas != nullptr) {
      Image drawn[2];
      for (int rep = 0; rep < 2; ++rep) {
        for (const bool cut : {false, true}) {
          atlas->set_draw_occlusion_cut(cut);
          const Timing c = TimeFrames(frames, [&] { bad |= !(*shown)->Render(0.0, display, target).ok(); });
          if (rep == 0 || c.p50 < cut_timing[cut].p50) cut_timing[cut] = c;
          if (rep == 0) drawn[cut] = *target.ReadColour();
        }
      }
      cv::Mat difference;
      cv::absdiff(drawn[0].mat(), drawn[1].mat(), difference);
      double largest = 0.0;
      cv::minMaxLoc(difference.reshape(1), nullptr, &largest);
      std::printf(
          "occlusion cut off %.2f ms p50 (submit %.2f), on %.2f ms p50 (submit %.2f), best of two alternated; "
          "%d parts left out, %d cut (%.2f m^2 removed); the images differ by at most %.0f\n",
          cut_timing[0].p50, cut_timing[0].submit_p50, cut_timing[1].p50, cut_timing[1].submit_p50,
          atlas->stats().occluded_parts, atlas->stats().cut_parts, atlas->stats().cut_area, largest);
    }
    const Timing q = TimeFrames(frames, [&] { bad |= !renderer.DrawImage(target).ok(); });
    // The arm commanded away from its reference pose: its parts are drawn relit.
    bad |= !(*shown)->AddCommandedJoints(1.0, workcell->InitialState().robot_q.array() + 0.08).ok();
    const Timing moved = TimeFrames(frames, [&] { bad |= !(*shown)->Render(1.0, display, target).ok(); });
    if (bad) return 1;
    std::printf(
        "session display %.2f ms p50 (cpu %.2f; submit %.2f), arm moved %.2f ms p50 (cpu %.2f; submit %.2f), quad "
        "%.2f ms p50 (cpu %.2f)\n",
        t.p50, t.cpu_mean, t.submit_p50, moved.p50, moved.cpu_mean, moved.submit_p50, q.p50, q.cpu_mean);
    if (const render::AtlasRenderer* a = (*shown)->atlas()) {
      std::printf("session atlas %dx%d, scale %.2f, occupancy %.2f, %d charts drawn in %d draw calls (arm moved)\n",
                  a->stats().width, a->stats().height, a->atlas().scale, a->stats().occupancy, a->stats().charts_drawn,
                  a->stats().draw_calls);
    }
    const double pixels = static_cast<double>(width) * height;
    std::printf("fragment shader lanes per pixel %.2f, depth-test passes per pixel %.2f\n", invocations / pixels,
                passed / pixels);
    return 0;
  }

  render::ProjectiveOptions options;
  options.draw.cull_back_faces = false;
  bool failed = false;
  const Timing projective =
      TimeFrames(frames, [&] { failed |= !renderer.DrawProjective(now, display, options, target).ok(); });
  if (!folder.empty()) {
    (void)presight::WriteImage(folder + "/source.png", *photo);
    (void)presight::WriteImage(folder + "/predicted.png", *target.ReadColour());
  }
  auto textured = target.ReadTexturedMask();
  const double textured_fraction =
      textured.ok() ? static_cast<double>(textured->CountValid()) / (static_cast<double>(width) * height) : 0.0;
  // The display configuration: colour only, untextured pixels left for the caller to fill (weight 0),
  // back faces culled (the scene's meshes are closed or seen from their front).
  render::ProjectiveOptions colour_only = options;
  colour_only.draw.write_depth = false;
  colour_only.draw.write_ids = false;
  colour_only.draw.cull_back_faces = true;
  colour_only.fill_untextured_with_model = false;
  const Timing projective_colour =
      TimeFrames(frames, [&] { failed |= !renderer.DrawProjective(now, display, colour_only, target).ok(); });
  // The texture-space memory: the atlas of the scene at the source camera's resolution (texel size =
  // distance / fx, at most 4096x4096), the source baked into it once; then one textured draw per frame.
  std::vector<presight::photometry::AtlasPart> atlas_parts;
  const Rigid3 source_from_world = world_from_source.Inverse();
  for (const model::PosedPart& part : then.parts) {
    if (part.mesh == nullptr || part.mesh->triangles.empty()) continue;
    const double distance =
        std::max(0.3, (source_from_world * part.world_from_part * part.mesh->Bounds().center()).norm());
    atlas_parts.push_back({part.part_id, part.mesh, distance / source_camera.fx, nullptr});
  }
  const auto layout_start = std::chrono::steady_clock::now();
  auto layout = presight::photometry::BuildTextureAtlas(atlas_parts);
  const double layout_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - layout_start).count();
  if (!layout.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", layout.error().message().c_str());
    return 1;
  }
  const presight::photometry::TextureAtlas layout_copy = *layout;
  const auto bake_start = std::chrono::steady_clock::now();
  auto atlas_or = render::AtlasRenderer::Create(std::move(*layout), then);
  if (!atlas_or.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", atlas_or.error().message().c_str());
    return 1;
  }
  render::AtlasRenderer& atlas = **atlas_or;
  glFinish();
  const double create_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - bake_start).count();
  // Bakes with the charts culled on the CPU (the default) and, interleaved, with every chart of every part
  // in view drawn and the whole atlas resolved (the same result).
  std::vector<double> bake_ms, bake_all_ms, bake_spline_ms, bake_inferred_ms;
  render::AtlasBakeOptions inferred;
  inferred.infer_radius = 16;  // predict::AtlasMemoryOptions' default
  render::AtlasBakeOptions all_charts;
  all_charts.cull_charts = false;
  render::AtlasBakeOptions spline;
  spline.sharp_lookup = true;
  int charts_all = 0;
  for (int i = 0; i < 5; ++i) {
    auto start = std::chrono::steady_clock::now();
    failed |= !atlas.Bake(source, then, all_charts).ok();
    glFinish();
    bake_all_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    charts_all = atlas.stats().charts_baked;
    start = std::chrono::steady_clock::now();
    failed |= !atlas.Bake(source, then, {}).ok();
    glFinish();
    bake_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    start = std::chrono::steady_clock::now();
    failed |= !atlas.Bake(source, then, spline).ok();
    glFinish();
    bake_spline_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    start = std::chrono::steady_clock::now();
    failed |= !atlas.Bake(source, then, inferred).ok();
    glFinish();
    bake_inferred_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  const Timing bake_inferred = Summarize(bake_inferred_ms);
  const Timing bake_spline = Summarize(bake_spline_ms);
  const Timing bake = Summarize(bake_ms);
  const Timing bake_all = Summarize(bake_all_ms);
  const Timing atlas_full =
      TimeFrames(frames, [&] { failed |= !atlas.Draw(now, display, options.draw, true, target).ok(); });
  auto atlas_textured = target.ReadTexturedMask();
  const double atlas_textured_fraction =
      atlas_textured.ok() ? static_cast<double>(atlas_textured->CountValid()) / (static_cast<double>(width) * height)
                          : 0.0;
  if (!folder.empty()) (void)presight::WriteImage(folder + "/atlas.png", *target.ReadColour());
  render::DrawOptions atlas_display = options.draw;
  atlas_display.write_ids = false;
  atlas_display.cull_back_faces = true;
  const Timing atlas_colour =
      TimeFrames(frames, [&] { failed |= !atlas.Draw(now, display, atlas_display, true, target).ok(); });
  // The same with the arm's texels relit (render::AtlasRelighting): the arm moved since the image.
  render::AtlasRelighting relighting;
  relighting.enabled = true;
  auto relit_or = render::AtlasRenderer::Create(layout_copy, then, {}, relighting);
  if (!relit_or.ok()) {
    std::fprintf(stderr, "render_bench: %s\n", relit_or.error().message().c_str());
    return 1;
  }
  failed |= !(*relit_or)->Bake(source, then, {}).ok();
  const Timing atlas_relit =
      TimeFrames(frames, [&] { failed |= !(*relit_or)->Draw(now, display, atlas_display, true, target).ok(); });
  const Timing atlas_colour_again =
      TimeFrames(frames, [&] { failed |= !atlas.Draw(now, display, atlas_display, true, target).ok(); });
  // What an operator's display draws: colour alone (untextured pixels filled from the model in the
  // shader, no weight or depth read back).
  render::DrawOptions atlas_colour_only = atlas_display;
  atlas_colour_only.write_depth = false;
  atlas_colour_only.cull_back_faces = false;  // as the display draws: only closed meshes' back faces culled
  const Timing atlas_screen =
      TimeFrames(frames, [&] { failed |= !atlas.Draw(now, display, atlas_colour_only, true, target).ok(); });
  const Image culled_image = *target.ReadColour();
  atlas.set_draw_culling(false);
  const Timing atlas_unculled =
      TimeFrames(frames, [&] { failed |= !atlas.Draw(now, display, atlas_colour_only, true, target).ok(); });
  const double culling_changed =
      static_cast<double>(cv::countNonZero(cv::Mat(culled_image.mat() != target.ReadColour()->mat()).reshape(1))) /
      (3.0 * width * height);
  atlas.set_draw_culling(true);
  // The same frame after the other work of a one-process session between two frames (the simulator's
  // renders and image coding): modelled as 128 MB of memory traffic, which leaves the caches cold.
  std::vector<uint8_t> other_work(size_t{128} << 20);
  double other_ms = 0.0;
  const Timing atlas_cold = TimeFrames(frames, [&] {
    const auto start = std::chrono::steady_clock::now();
    std::fill(other_work.begin(), other_work.end(), static_cast<uint8_t>(other_work[12345] + 1));
    other_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    failed |= !atlas.Draw(now, display, atlas_colour_only, true, target).ok();
  });
  relit_or->reset();

  // The session's display (predict::PredictiveDisplay as presight demo creates it: its own atlas layout,
  // one texel per source pixel per chart, relighting, its draw options) from the same view before any
  // image, and with the display's draw options changed one at a time.
  struct SessionRow {
    std::string name;
    Timing timing;
    int charts = 0;
  };
  std::vector<SessionRow> session_rows;
  if (workcell.ok()) {
    auto session_row = [&](const std::string& name, const presight::predict::DisplayOptions& display_options) {
      auto shown = presight::predict::PredictiveDisplay::Create(*workcell, display_options);
      if (!shown.ok()) {
        std::fprintf(stderr, "render_bench: %s\n", shown.error().message().c_str());
        failed = true;
        return;
      }
      const Timing t = TimeFrames(frames, [&] { failed |= !(*shown)->Render(0.0, display, target).ok(); });
      session_rows.push_back({name, t, (*shown)->atlas() != nullptr ? (*shown)->atlas()->stats().charts_drawn : 0});
    };
    presight::predict::DisplayOptions session;
    session_row("session display (as presight demo)", session);
    presight::predict::DisplayOptions no_ids = session;
    no_ids.projective.draw.write_ids = false;
    session_row("session display, no ids", no_ids);
    presight::predict::DisplayOptions culled = no_ids;
    culled.projective.draw.cull_back_faces = true;
    session_row("session display, no ids, back faces culled", culled);
    presight::predict::DisplayOptions colour = culled;
    colour.projective.draw.write_depth = false;
    session_row("session display, colour only, culled", colour);
    presight::predict::DisplayOptions unlit = colour;
    unlit.atlas.relight_moved_parts = false;
    session_row("session display, colour only, culled, no relighting", unlit);
    presight::predict::DisplayOptions coarse = unlit;
    coarse.atlas.texels_per_pixel = 0.25;
    session_row("the same, 4x coarser texels", coarse);
  }

  render::DrawOptions model_options;
  const Timing model_view =
      TimeFrames(frames, [&] { failed |= !renderer.DrawModel(now, display, model_options, target).ok(); });
  if (!folder.empty()) (void)presight::WriteImage(folder + "/model.png", *target.ReadColour());
  if (!renderer.SetImage(frame_image).ok()) return 1;
  const Timing quad = TimeFrames(frames, [&] { failed |= !renderer.DrawImage(target).ok(); });
  if (failed) {
    std::fprintf(stderr, "render_bench: a draw failed\n");
    return 1;
  }
  const auto info = (*context)->info();
  std::printf("renderer: %s (%s)\n", info.renderer.c_str(), info.version.c_str());
  std::printf("scene: %s, %d parts, %d triangles; source %dx%d; target %dx%d; %d frames each\n", scene_name.c_str(),
              static_cast<int>(now.parts.size()), triangles, source_camera.width, source_camera.height, width, height,
              frames);
  std::printf("%-44s %8s %8s %8s %8s\n", "frame [ms]", "p50", "p99", "mean", "cpu");
  auto row = [](const char* name, const Timing& t) {
    std::printf("%-44s %8.2f %8.2f %8.2f %8.2f\n", name, t.p50, t.p99, t.mean, t.cpu_mean);
  };
  row("projective texture, colour + depth + ids", projective);
  row("projective texture, display (colour only)", projective_colour);
  row("atlas, colour + depth + weight + ids", atlas_full);
  row("atlas, display (colour + depth + weight)", atlas_colour);
  row("atlas, display, moved parts relit", atlas_relit);
  row("atlas, display (again, after the relit one)", atlas_colour_again);
  row("atlas, colour only (an operator's screen)", atlas_screen);
  row("atlas, colour only, nothing culled", atlas_unculled);
  row("atlas, colour only, cold caches (incl. 128 MB fill)", atlas_cold);
  row("model view (hemisphere, textures)", model_view);
  row("full-screen textured quad", quad);
  for (const SessionRow& r : session_rows) {
    row(r.name.c_str(), r.timing);
    std::printf("    (%d charts drawn)\n", r.charts);
  }
  std::printf("the 128 MB fill alone: %.2f ms per frame; culling changed %.4f %% of the colour values\n",
              other_ms / (frames + 10), 100.0 * culling_changed);
  std::printf("pixels textured from the source: %.1f %%\n", 100.0 * textured_fraction);
  std::printf("ratio projective / quad (p50): %.2f (display: %.2f)\n", projective.p50 / quad.p50,
              projective_colour.p50 / quad.p50);
  const render::AtlasStats stats = atlas.stats();
  std::printf(
      "atlas %dx%d (texel sizes scaled by %.2f to fit, occupancy %.2f): layout %.0f ms, create %.0f ms; pixels "
      "textured %.1f %%\n",
      stats.width, stats.height, atlas.atlas().scale, stats.occupancy, layout_ms, create_ms,
      100.0 * atlas_textured_fraction);
  std::printf(
      "bake one image: charts culled %.1f ms p50 (%d of %d charts drawn), every chart of the parts in view %.1f ms "
      "p50 (%d charts): %.1fx\n",
      bake.p50, stats.charts_baked, stats.charts, bake_all.p50, charts_all, bake_all.p50 / bake.p50);
  std::printf("bake one image with the spline lookup: %.1f ms p50 (%.2fx the bilinear)\n", bake_spline.p50,
              bake_spline.p50 / bake.p50);
  std::printf("bake one image inferring unseen texels within 16 texels: %.1f ms p50 (%.2fx without)\n",
              bake_inferred.p50, bake_inferred.p50 / bake.p50);
  std::printf(
      "ratio atlas / quad (p50): %.2f (display: %.2f, colour only: %.2f); projective display / atlas display: "
      "%.1f\n",
      atlas_full.p50 / quad.p50, atlas_colour.p50 / quad.p50, atlas_screen.p50 / quad.p50,
      projective_colour.p50 / atlas_colour.p50);
  return 0;
}
