// `presight sim`: the simulated work cell. `scenes` lists the built-in scenes; `render` writes what the
// stereo cameras see at a time, with ground truth; `stripe` writes the laser stripe as the cameras see
// it in 690 nm mode, with the true stripe points.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <system_error>
#include <vector>

#include "presight/exe/command.h"
#include "presight/image/image_io.h"
#include "presight/model/scene.h"
#include "presight/model/workcell.h"
#include "presight/model/world_timeline.h"
#include "presight/sim/renderer.h"
#include "presight/util/clock.h"
#include "presight/util/text.h"

namespace presight::exe {
namespace {

struct SimArguments {
  std::string scene = "workcell";
  double time = 0.0;
  std::string camera = "both";
  std::string out;
  uint64_t seed = 0;
  int samples_per_pixel = 1;
  double texel_size = sim::LightingOptions().texel_size;
  int indirect_samples = sim::LightingOptions().indirect_samples;
  double laser_pan_deg = 0.0;
  std::string laser;
};

nlohmann::json PoseJson(const Rigid3& pose) {
  const Eigen::Matrix4d m = pose.ToMatrix();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) rows.push_back(m(r, c));
  }
  return rows;
}

nlohmann::json CameraJson(const sim::CameraFrame& frame) {
  nlohmann::json j;
  j["name"] = frame.camera;
  j["width"] = frame.model.width;
  j["height"] = frame.model.height;
  j["fx"] = frame.model.fx;
  j["fy"] = frame.model.fy;
  j["cx"] = frame.model.cx;
  j["cy"] = frame.model.cy;
  const Distortion::Vector d = frame.model.distortion.ToVector();
  j["distortion"] = std::vector<double>(d.data(), d.data() + d.size());
  j["world_from_camera"] = PoseJson(frame.world_from_camera);
  j["exposure"] = frame.effects.exposure;
  j["gamma"] = frame.effects.gamma;
  j["noise_sigma"] = frame.effects.noise_sigma;
  j["narrow_band_690nm"] = frame.effects.narrow_band_690nm;
  return j;
}

// Labels as a 16-bit PNG (values above 65535 saturate).
Status WriteLabels(const std::string& path, const Image& labels) {
  cv::Mat wide;
  labels.mat().convertTo(wide, CV_16UC1);
  return WriteDepthMillimetres(path, Image(wide));
}

Status WriteFrame(const std::string& dir, const std::string& prefix, const sim::CameraFrame& frame) {
  PRESIGHT_TRY(WriteImage(dir + "/" + prefix + ".png", frame.image));
  PRESIGHT_ASSIGN_OR_RETURN(const Image depth_mm, DepthMetresToMillimetres(frame.depth));
  PRESIGHT_TRY(WriteDepthMillimetres(dir + "/" + prefix + "_depth_mm.png", depth_mm));
  PRESIGHT_TRY(WriteLabels(dir + "/" + prefix + "_part_ids.png", frame.part_ids));
  PRESIGHT_TRY(WriteLabels(dir + "/" + prefix + "_object_ids.png", frame.object_ids));
  return OkStatus();
}

Status MakeOutputDir(const std::string& dir) {
  if (dir.empty()) return Error(ErrorCode::kInvalidArgument, "--out is required");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return Error(ErrorCode::kIo, "cannot create output folder '" + dir + "'" + (ec ? ": " + ec.message() : ""));
  }
  // A probe file: the folder must be writable.
  const std::string probe = dir + "/.presight_write_test";
  {
    std::ofstream out(probe);
    if (!out) return Error(ErrorCode::kIo, "cannot write to output folder '" + dir + "'");
  }
  std::filesystem::remove(probe, ec);
  return OkStatus();
}

Status WriteJson(const std::string& path, const nlohmann::json& json) {
  std::ofstream out(path);
  out << json.dump(2) << "\n";
  if (!out) return Error(ErrorCode::kIo, "cannot write '" + path + "'");
  return OkStatus();
}

nlohmann::json ObjectsJson(const model::Scene& scene, const model::SceneState& state,
                           const model::SceneSnapshot& snapshot) {
  nlohmann::json objects = nlohmann::json::array();
  for (const model::SceneObject& object : scene.objects) {
    const Result<Rigid3> pose = scene.WorldFrom(object.name, state);
    if (!pose.ok()) continue;
    objects.push_back({{"name", object.name}, {"object_id", object.object_id}, {"world_from_object", PoseJson(*pose)}});
  }
  nlohmann::json parts = nlohmann::json::array();
  for (const model::PosedPart& part : snapshot.parts) {
    parts.push_back({{"name", part.name},
                     {"object_id", part.object_id},
                     {"part_id", part.part_id},
                     {"world_from_part", PoseJson(part.world_from_part)}});
  }
  return {{"objects", objects}, {"parts", parts}};
}

sim::RenderOptions OptionsFrom(const SimArguments& a) {
  sim::RenderOptions options;
  options.seed = a.seed;
  options.samples_per_pixel = a.samples_per_pixel;
  options.lighting.texel_size = a.texel_size;
  options.lighting.indirect_samples = a.indirect_samples;
  return options;
}

Status CheckArguments(const SimArguments& a) {
  if (!std::isfinite(a.time)) return Error(ErrorCode::kInvalidArgument, "--time must be finite");
  if (a.samples_per_pixel < 1) return Error(ErrorCode::kInvalidArgument, "--spp must be >= 1");
  if (!(a.texel_size > 0.0) || !std::isfinite(a.texel_size)) {
    return Error(ErrorCode::kInvalidArgument, "--texel-size must be a positive length in metres");
  }
  if (a.indirect_samples < 0) return Error(ErrorCode::kInvalidArgument, "--indirect-samples must be >= 0");
  return OkStatus();
}

int RunRender(const SimArguments& a) {
  if (Status s = CheckArguments(a); !s.ok()) return ReportError(s.error());
  Result<model::Scene> scene = model::LoadSceneArgument(a.scene);
  if (!scene.ok()) return ReportError(scene.error());
  std::vector<std::string> cameras;
  if (a.camera == "both") {
    cameras = {"left", "right"};
  } else {
    cameras = {a.camera};
  }
  for (const std::string& name : cameras) {
    bool found = false;
    std::string known;
    for (const model::CameraSpec& c : scene->cameras) {
      found = found || c.name == name;
      known += (known.empty() ? "" : ", ") + c.name;
    }
    if (!found) {
      return ReportError(Error(ErrorCode::kNotFound, "scene '" + scene->name + "' has no camera '" + name +
                                                         "' (cameras: " + (known.empty() ? "none" : known) + ")"));
    }
  }
  if (Status s = MakeOutputDir(a.out); !s.ok()) return ReportError(s.error());
  model::WorldTimeline timeline(*scene);
  Result<model::SceneState> state = timeline.StateAt(a.time);
  if (!state.ok()) return ReportError(state.error());
  Result<model::SceneSnapshot> snapshot = scene->Snapshot(*state);
  if (!snapshot.ok()) return ReportError(snapshot.error());

  sim::Renderer renderer(OptionsFrom(a));
  Stopwatch prepare;
  if (Status s = renderer.Prepare(*snapshot); !s.ok()) return ReportError(s.error());
  const double prepare_s = prepare.ElapsedSeconds();
  nlohmann::json truth;
  truth["scene"] = scene->name;
  truth["time"] = snapshot->time;
  truth["seed"] = a.seed;
  truth["cameras"] = nlohmann::json::array();
  for (const std::string& name : cameras) {
    Stopwatch watch;
    Result<sim::CameraFrame> frame = renderer.RenderCamera(*snapshot, name);
    if (!frame.ok()) return ReportError(frame.error());
    const double render_s = watch.ElapsedSeconds();
    if (Status s = WriteFrame(a.out, name, *frame); !s.ok()) return ReportError(s.error());
    truth["cameras"].push_back(CameraJson(*frame));
    std::printf("%s: %dx%d rendered in %.3f s -> %s/%s.png\n", name.c_str(), frame->model.width, frame->model.height,
                render_s, a.out.c_str(), name.c_str());
  }
  const nlohmann::json objects = ObjectsJson(*scene, *state, *snapshot);
  truth["objects"] = objects["objects"];
  truth["parts"] = objects["parts"];
  truth["lighting"] = {{"texels", renderer.lighting().texel_count()},
                       {"build_seconds", renderer.lighting().build_seconds()},
                       {"lighting_key", std::to_string(snapshot->lighting_key)}};
  if (Status s = WriteJson(a.out + "/truth.json", truth); !s.ok()) return ReportError(s.error());
  std::printf("lighting cache: %lld texels in %.2f s (scene prepared in %.2f s); truth in %s/truth.json\n",
              static_cast<long long>(renderer.lighting().texel_count()), renderer.lighting().build_seconds(), prepare_s,
              a.out.c_str());
  return 0;
}

int RunStripe(const SimArguments& a) {
  if (Status s = CheckArguments(a); !s.ok()) return ReportError(s.error());
  if (!std::isfinite(a.laser_pan_deg))
    return ReportError(Error(ErrorCode::kInvalidArgument, "--laser-pan must be finite"));
  Result<model::Scene> scene = model::LoadSceneArgument(a.scene);
  if (!scene.ok()) return ReportError(scene.error());
  if (scene->lasers.empty()) {
    return ReportError(Error(ErrorCode::kNotFound, "scene '" + scene->name + "' has no laser"));
  }
  const std::string laser = a.laser.empty() ? scene->lasers.front().name : a.laser;
  if (Status s = MakeOutputDir(a.out); !s.ok()) return ReportError(s.error());
  model::WorldTimeline timeline(*scene);
  Result<model::SceneState> state = timeline.StateAt(a.time);
  if (!state.ok()) return ReportError(state.error());
  state->variables[laser + ".pan"] = a.laser_pan_deg * std::numbers::pi / 180.0;
  Result<model::SceneSnapshot> snapshot = scene->Snapshot(*state);
  if (!snapshot.ok()) return ReportError(snapshot.error());
  std::vector<std::string> cameras;
  for (const char* name : {"left", "right"}) {
    for (const model::PosedCamera& c : snapshot->cameras) {
      if (c.spec.name == name) cameras.push_back(name);
    }
  }
  if (cameras.empty()) {
    for (const model::PosedCamera& c : snapshot->cameras) cameras.push_back(c.spec.name);
  }
  sim::Renderer renderer(OptionsFrom(a));
  nlohmann::json truth;
  truth["scene"] = scene->name;
  truth["time"] = snapshot->time;
  truth["laser"] = laser;
  truth["laser_pan_deg"] = a.laser_pan_deg;
  truth["cameras"] = nlohmann::json::array();
  for (const model::PosedLaser& l : snapshot->lasers) {
    if (l.spec.name == laser) truth["world_from_laser"] = PoseJson(l.world_from_laser);
  }
  for (const std::string& name : cameras) {
    Result<sim::StripeFrame> stripe = renderer.RenderStripe(*snapshot, laser, name);
    if (!stripe.ok()) return ReportError(stripe.error());
    const std::string prefix = "stripe_" + name;
    if (Status s = WriteFrame(a.out, prefix, stripe->frame); !s.ok()) return ReportError(s.error());
    const std::string points_path = a.out + "/" + prefix + "_points.txt";
    std::ofstream points(points_path);
    points << "# true stripe of laser '" << laser << "' in camera '" << name
           << "': row column [px], point in world x y z [m], part id\n";
    for (const sim::StripePoint& p : stripe->points) {
      points << StringPrintf("%d %.6f %.9f %.9f %.9f %d\n", static_cast<int>(p.row), p.column, p.point_in_world.x(),
                             p.point_in_world.y(), p.point_in_world.z(), p.part_id);
    }
    if (!points) return ReportError(Error(ErrorCode::kIo, "cannot write '" + points_path + "'"));
    truth["cameras"].push_back(CameraJson(stripe->frame));
    std::printf("%s: %zu stripe points -> %s/%s.png, %s\n", name.c_str(), stripe->points.size(), a.out.c_str(),
                prefix.c_str(), points_path.c_str());
  }
  if (Status s = WriteJson(a.out + "/stripe.json", truth); !s.ok()) return ReportError(s.error());
  return 0;
}

void AddCommonOptions(CLI::App* app, SimArguments& a) {
  app->add_option("--scene", a.scene, "built-in scene name or YAML scene file")->capture_default_str();
  app->add_option("--time", a.time, "scene time [s]")->capture_default_str();
  app->add_option("--out", a.out, "output folder")->required();
  app->add_option("--seed", a.seed, "seed of camera noise and pixel jitter")->capture_default_str();
  app->add_option("--spp", a.samples_per_pixel, "samples per pixel (antialiasing)")->capture_default_str();
  app->add_option("--texel-size", a.texel_size, "light-map texel size [m]")->capture_default_str();
  app->add_option("--indirect-samples", a.indirect_samples, "paths per texel for interreflection (0 = direct only)")
      ->capture_default_str();
}

}  // namespace

void RegisterSimCommands(CommandRegistry& registry) {
  CLI::App* group = registry.AddGroup(nullptr, "sim", "The simulated work cell: ground-truth camera and laser images");
  registry.AddCommand(group, "scenes", "List the built-in scenes", []() {
    for (const model::BuiltinSceneInfo& info : model::BuiltinScenes()) {
      std::printf("%-12s %s\n", info.name.c_str(), info.description.c_str());
    }
    return 0;
  });
  auto render = std::make_shared<SimArguments>();
  CLI::App* render_app =
      registry.AddCommand(group, "render", "Render the cameras at a time with ground truth (depth, ids, poses)",
                          [render]() { return RunRender(*render); });
  AddCommonOptions(render_app, *render);
  render_app->add_option("--camera", render->camera, "left, right, both, or any camera of the scene")
      ->capture_default_str();
  auto stripe = std::make_shared<SimArguments>();
  CLI::App* stripe_app = registry.AddCommand(
      group, "stripe", "Render the laser stripe in the stereo cameras (690 nm) with the true stripe points",
      [stripe]() { return RunStripe(*stripe); });
  AddCommonOptions(stripe_app, *stripe);
  stripe_app->add_option("--laser-pan", stripe->laser_pan_deg, "pan of the laser's pan-tilt unit [deg]")
      ->capture_default_str();
  stripe_app->add_option("--laser", stripe->laser, "laser name (default: the scene's first)");
}

}  // namespace presight::exe
