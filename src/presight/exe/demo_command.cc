// `presight demo`: the main job. A closed-loop session in one process on the built-in work cell: the
// simulated site runs one disassembly step while the operator's head and the sensor head move; images
// come back through an emulated link with a round trip of 1 s (and, for the comparison against delay,
// 0.2, 0.5 and 2 s); presight's predictive display and the baselines D0, D1, D2 are compared frame by
// frame with the simulator's truth (eval/session.h).
//
// It writes DIR/report.html (frames side by side, quality over time and against delay, frame times),
// DIR/metrics.json and DIR/frames/*.png, reports progress, and prints the table of means.
//
// `presight eval --delays 0.2,0.5,1,2 --json` runs the same session and prints the table: for each
// delay and method, mean PSNR, mean SSIM, untextured pixel fraction, and frame time p50/p99 for presight.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "presight/eval/session.h"
#include "presight/eval/session_report.h"
#include "presight/exe/command.h"
#include "presight/exe/node_command.h"
#include "presight/util/config.h"
#include "presight/util/progress.h"
#include "presight/util/text.h"

namespace presight::exe {
namespace {

// Session settings from a YAML file; keys absent keep the defaults.
Status LoadSessionConfig(const std::string& path, eval::SessionConfig& config) {
  if (path.empty()) return OkStatus();
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, ConfigNode::LoadFile(path));
  PRESIGHT_TRY(root.CheckKeys({"scene", "duration", "round_trips", "jitter", "bandwidth_bps", "image_rate",
                               "jpeg_quality", "eval_rate", "display_width", "display_height", "head_motion",
                               "inject_pose_errors", "seed", "sample_frames", "survey", "camera_samples_per_pixel",
                               "truth_samples_per_pixel", "right_image_rate"}));
  PRESIGHT_ASSIGN_OR_RETURN(config.scene, root.GetStringOr("scene", config.scene));
  PRESIGHT_ASSIGN_OR_RETURN(config.duration, root.GetDoubleOr("duration", config.duration));
  if (root.Has("round_trips")) {
    PRESIGHT_ASSIGN_OR_RETURN(config.round_trips, root.GetDoubleList("round_trips"));
  }
  PRESIGHT_ASSIGN_OR_RETURN(config.jitter, root.GetDoubleOr("jitter", config.jitter));
  PRESIGHT_ASSIGN_OR_RETURN(config.bandwidth_bps, root.GetDoubleOr("bandwidth_bps", config.bandwidth_bps));
  PRESIGHT_ASSIGN_OR_RETURN(config.image_rate, root.GetDoubleOr("image_rate", config.image_rate));
  PRESIGHT_ASSIGN_OR_RETURN(const long long quality, root.GetIntOr("jpeg_quality", config.jpeg_quality));
  config.jpeg_quality = static_cast<int>(quality);
  PRESIGHT_ASSIGN_OR_RETURN(config.eval_rate, root.GetDoubleOr("eval_rate", config.eval_rate));
  PRESIGHT_ASSIGN_OR_RETURN(const long long width, root.GetIntOr("display_width", config.display_width));
  PRESIGHT_ASSIGN_OR_RETURN(const long long height, root.GetIntOr("display_height", config.display_height));
  config.display_width = static_cast<int>(width);
  config.display_height = static_cast<int>(height);
  PRESIGHT_ASSIGN_OR_RETURN(config.head_motion, root.GetDoubleOr("head_motion", config.head_motion));
  PRESIGHT_ASSIGN_OR_RETURN(config.survey, root.GetDoubleOr("survey", config.survey));
  PRESIGHT_ASSIGN_OR_RETURN(config.right_image_rate, root.GetDoubleOr("right_image_rate", config.right_image_rate));
  PRESIGHT_ASSIGN_OR_RETURN(config.jpeg_full_chroma, root.GetBoolOr("jpeg_full_chroma", config.jpeg_full_chroma));
  PRESIGHT_ASSIGN_OR_RETURN(config.inject_pose_errors, root.GetBoolOr("inject_pose_errors", config.inject_pose_errors));
  PRESIGHT_ASSIGN_OR_RETURN(const long long seed, root.GetIntOr("seed", static_cast<long long>(config.seed)));
  config.seed = static_cast<uint64_t>(seed);
  PRESIGHT_ASSIGN_OR_RETURN(const long long samples, root.GetIntOr("sample_frames", config.sample_frames));
  config.sample_frames = static_cast<int>(samples);
  PRESIGHT_ASSIGN_OR_RETURN(const long long camera_spp,
                            root.GetIntOr("camera_samples_per_pixel", config.camera_samples_per_pixel));
  PRESIGHT_ASSIGN_OR_RETURN(const long long truth_spp,
                            root.GetIntOr("truth_samples_per_pixel", config.truth_samples_per_pixel));
  config.camera_samples_per_pixel = static_cast<int>(std::clamp(camera_spp, -1LL, 1000LL));
  config.truth_samples_per_pixel = static_cast<int>(std::clamp(truth_spp, -1LL, 1000LL));
  return config.Validate();
}

struct SessionArguments {
  std::string config_path;
  std::optional<double> duration;
  std::optional<int> width;
  std::optional<int> height;
  std::optional<std::string> delays;
  std::optional<std::string> scene;
  std::optional<double> survey;
};

// Defaults, then the file, then the command line.
Result<eval::SessionConfig> MakeConfig(const SessionArguments& args, eval::SessionConfig config) {
  PRESIGHT_TRY(LoadSessionConfig(args.config_path, config));
  if (args.duration) config.duration = *args.duration;
  if (args.width) config.display_width = *args.width;
  if (args.height) config.display_height = *args.height;
  if (args.scene) config.scene = *args.scene;
  if (args.survey) config.survey = *args.survey;
  if (args.delays) {
    PRESIGHT_ASSIGN_OR_RETURN(config.round_trips, ParseNumberList(*args.delays, "--delays"));
  }
  PRESIGHT_TRY(config.Validate());
  return config;
}

// Runs `session` (RunSession, RunProcessesDemo or EvaluateRecording) with a progress bar of frames.
template <typename Fn>
Result<eval::SessionResult> WithProgress(Progress::Mode mode, Fn session) {
  std::unique_ptr<Progress> progress;
  int reported = 0;
  auto result = session([&](int done, int total) {
    if (!progress) progress = std::make_unique<Progress>("session frames", total, mode);
    progress->Advance(done - reported);
    reported = done;
  });
  if (progress) progress->Finish();
  return result;
}

Result<eval::SessionResult> Run(const eval::SessionConfig& config, Progress::Mode mode) {
  return WithProgress(mode, [&](const eval::SessionProgress& p) { return eval::RunSession(config, p); });
}

void AddSessionOptions(CLI::App* app, SessionArguments& args) {
  app->add_option(
      "--config", args.config_path,
      "YAML session settings (scene, duration, round_trips, jitter, bandwidth_bps, image_rate, "
      "jpeg_quality, eval_rate, display_width, display_height, head_motion, inject_pose_errors, seed, "
      "sample_frames, survey, camera_samples_per_pixel, truth_samples_per_pixel, right_image_rate, jpeg_full_chroma)");
  app->add_option("--duration", args.duration, "Evaluated display time [s]")->check(CLI::Range(0.1, 600.0));
  app->add_option("--width", args.width, "Display width [px]")->check(CLI::Range(16, 8192));
  app->add_option("--height", args.height, "Display height [px]")->check(CLI::Range(16, 8192));
  app->add_option("--scene", args.scene, "Built-in scene or YAML scene file");
  app->add_option("--survey", args.survey, "The sensor head's survey sweep before the task [s]; 0 = none (default 3)")
      ->check(CLI::Range(0.0, 60.0));
}

void PrintTable(const eval::SessionResult& result) {
  std::printf("%8s %-9s %9s %8s %11s %9s %16s\n", "RTT [s]", "method", "PSNR dB", "SSIM", "untextured", "inferred",
              "frame p50/p99");
  for (const eval::RoundTripResult& rt : result.round_trips) {
    for (int m = 0; m < eval::kMethodCount; ++m) {
      const eval::MethodScore& s = rt.mean[m];
      std::string frame, inferred;
      if (m == static_cast<int>(eval::Method::kPresight)) {
        inferred = StringPrintf("%.2f%%", 100.0 * s.inferred_fraction);
        frame =
            std::to_string(rt.frame_ms_p50).substr(0, 5) + "/" + std::to_string(rt.frame_ms_p99).substr(0, 5) + " ms";
      }
      std::printf("%8.2f %-9s %9.2f %8.4f %10.2f%% %9s %16s\n", rt.round_trip,
                  eval::MethodName(static_cast<eval::Method>(m)), s.psnr_db, s.ssim, 100.0 * s.untextured_fraction,
                  inferred.c_str(), frame.c_str());
    }
  }
}

}  // namespace

void RegisterDemoCommand(CommandRegistry& registry) {
  auto args = std::make_shared<SessionArguments>();
  auto out = std::make_shared<std::string>("out/demo");
  auto processes = std::make_shared<bool>(false);
  auto distributed = std::make_shared<ProcessesDemoOptions>();
  CLI::App* demo = registry.AddCommand(
      nullptr, "demo",
      "Run the closed-loop work-cell session (1 s round trip and a sweep over delay) and write DIR/report.html and "
      "DIR/metrics.json",
      [args, out, processes, distributed] {
        eval::SessionConfig defaults;
        defaults.round_trips = {1.0, 0.2, 0.5, 2.0};
        if (*processes) defaults.round_trips = {1.0};
        auto config = MakeConfig(*args, defaults);
        if (!config.ok()) return ReportError(config.error());
        if (*processes && config->round_trips.size() != 1) {
          return ReportError(Error(ErrorCode::kInvalidArgument, "--processes runs one round trip (--delays 1)"));
        }
        auto result = *processes ? WithProgress(Progress::Mode::kAuto,
                                                [&](const eval::SessionProgress& p) {
                                                  return RunProcessesDemo(*config, *out, *distributed, p);
                                                })
                                 : Run(*config, Progress::Mode::kAuto);
        if (!result.ok()) return ReportError(result.error());
        if (Status written = eval::WriteSessionReport(*result, *out); !written.ok())
          return ReportError(written.error());
        PrintTable(*result);
        std::printf("report: %s\n", (std::filesystem::path(*out) / "report.html").string().c_str());
        return 0;
      });
  AddSessionOptions(demo, *args);
  demo->add_option("--delays", args->delays, "Round trips [s], the first the main one, e.g. 1,0.2,0.5,2");
  demo->add_option("--out", *out, "Output folder")->capture_default_str();
  demo->add_flag("--processes", *processes,
                 "Run site, link and operator as three processes over DDS and evaluate the operator's recording");
  demo->add_option("--time-scale", distributed->time_scale, "With --processes: site seconds per wall second")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  demo->add_option("--security", distributed->security, "With --processes: a `presight security init` folder");
  demo->add_option("--outages", distributed->outages, "With --processes: link outages, start,end pairs [s]");
  demo->add_option("--domain", distributed->domain,
                   "With --processes: the site's DDS domain (the operator's is the next)")
      ->capture_default_str()
      ->check(CLI::Range(0, 229));

  auto eval_args = std::make_shared<SessionArguments>();
  auto json = std::make_shared<bool>(false);
  auto eval_out = std::make_shared<std::string>();
  auto replay = std::make_shared<std::string>();
  CLI::App* eval_app = registry.AddCommand(
      nullptr, "eval", "Evaluate the predictive display against D0, D1, D2 for several round trips",
      [eval_args, json, eval_out, replay] {
        eval::SessionConfig defaults;
        defaults.round_trips = {0.2, 0.5, 1.0, 2.0};
        defaults.sample_frames = 0;
        auto config = MakeConfig(*eval_args, defaults);
        if (!config.ok()) return ReportError(config.error());
        const Progress::Mode mode = *json ? Progress::Mode::kSilent : Progress::Mode::kAuto;
        auto result = replay->empty() ? Run(*config, mode) : WithProgress(mode, [&](const eval::SessionProgress& p) {
          return EvaluateRecording(*replay, p);
        });
        if (!result.ok()) return ReportError(result.error());
        if (!eval_out->empty()) {
          if (Status written = eval::WriteSessionReport(*result, *eval_out); !written.ok()) {
            return ReportError(written.error());
          }
        }
        if (*json) {
          std::fputs(eval::SessionTableJson(*result).c_str(), stdout);
        } else {
          PrintTable(*result);
        }
        return 0;
      });
  AddSessionOptions(eval_app, *eval_args);
  eval_app->add_option("--delays", eval_args->delays, "Round trips [s], e.g. 0.2,0.5,1,2");
  eval_app->add_flag("--json", *json, "Print the table as JSON");
  eval_app->add_option("--replay", *replay,
                       "Evaluate a session recorded by `presight operator --record` (the session's own settings)");
  eval_app->add_option("--out", *eval_out, "Also write the report into this folder");
}

}  // namespace presight::exe
