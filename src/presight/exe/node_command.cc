// `presight site`, `presight link`, `presight operator`: the distributed nodes (node/), each a process
// on its own DDS domain (site and operator) or between the two (link); `presight demo --processes`
// runs all three and evaluates the operator's recording (RunProcessesDemo); `presight eval --replay`
// evaluates a recording.
//
// All three take the session clock (--epoch, --time-scale: node/session_clock.h) and, with
// --security DIR (made by `presight security init DIR`), authenticate and encrypt with the identity
// of their role.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "presight/eval/session_report.h"
#include "presight/eval/session_script.h"
#include "presight/exe/command.h"
#include "presight/exe/node_command.h"
#include "presight/node/link_node.h"
#include "presight/node/operator_node.h"
#include "presight/node/replay.h"
#include "presight/node/site_node.h"
#include "presight/transport/dds.h"
#include "presight/transport/security.h"
#include "presight/util/file.h"
#include "presight/util/text.h"

extern char** environ;

namespace presight::exe {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop.store(true);
}
void CatchSignals() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

struct NodeArguments {
  double epoch = 0.0;  // 0: now
  double time_scale = 1.0;
  std::string security;
  std::string report;  // JSON report file; empty: standard output
};

void AddNodeOptions(CLI::App* app, NodeArguments& a) {
  app->add_option("--epoch", a.epoch, "Wall-clock time of site time 0 [s since the Unix epoch]; 0 = now");
  app->add_option("--time-scale", a.time_scale, "Site seconds per wall second")->capture_default_str();
  app->add_option("--security", a.security, "DDS Security folder made by `presight security init`");
  app->add_option("--report", a.report, "Write the node's JSON report to this file (default: standard output)");
}

Result<node::SessionClock> MakeClock(const NodeArguments& a) {
  node::SessionClock clock;
  clock.epoch = a.epoch > 0.0 ? a.epoch : node::WallNow();
  clock.scale = a.time_scale;
  PRESIGHT_TRY(clock.Validate());
  return clock;
}

Result<std::string> DdsConfig(const NodeArguments& a, const std::string& identity) {
  if (a.security.empty()) return transport::LoopbackConfiguration();
  return transport::SecureLoopbackConfiguration(a.security, identity);
}

int WriteReport(const NodeArguments& a, const std::string& json) {
  if (a.report.empty()) {
    std::printf("%s\n", json.c_str());
    return 0;
  }
  if (Status s = WriteFileAtomically(a.report, json + "\n"); !s.ok()) return ReportError(s.error());
  return 0;
}

Result<transport::LinkConfig> ParseLink(double delay, double jitter, double bandwidth, double loss,
                                        const std::string& outages, uint64_t seed) {
  transport::LinkConfig link;
  link.delay_s = delay;
  link.jitter_s = jitter;
  link.bandwidth_bps = bandwidth;
  link.loss = loss;
  link.seed = seed;
  link.queue_limit_bytes = 0;
  if (!outages.empty()) {
    PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, ParseNumberList(outages, "--outages"));
    if (v.size() % 2 != 0) {
      return Error(ErrorCode::kInvalidArgument, "--outages: give start,end pairs [s of site time]");
    }
    for (std::size_t i = 0; i < v.size(); i += 2) link.outages.push_back({v[i], v[i + 1]});
  }
  PRESIGHT_TRY(link.Validate());
  return link;
}

// Runs `presight <args>` as a child process; returns its pid.
Result<pid_t> Spawn(const std::vector<std::string>& args) {
  std::vector<std::string> argv_strings = {"/proc/self/exe"};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ);
  if (rc != 0)
    return Error(ErrorCode::kUnavailable,
                 StringPrintf("cannot start presight %s: %s", args[0].c_str(), std::strerror(rc)));
  return pid;
}

int WaitFor(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

Result<eval::SessionResult> EvaluateRecording(const std::string& path, const eval::SessionProgress& progress) {
  PRESIGHT_ASSIGN_OR_RETURN(const eval::ReplayInput input, node::ReadReplay(path));
  return eval::EvaluateReplay(input, progress);
}

Result<eval::SessionResult> RunProcessesDemo(const eval::SessionConfig& config, const std::string& out,
                                             const ProcessesDemoOptions& options,
                                             const eval::SessionProgress& progress) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Error(ErrorCode::kIo, "cannot create " + out + ": " + ec.message());
  const double round_trip = config.round_trips.front();
  const double preroll = eval::SessionPreroll(round_trip, config.image_rate, config.survey);
  const double end = preroll + config.duration + 1.0;
  const std::string epoch = StringPrintf("%.6f", node::WallNow() + options.startup_seconds);
  const std::string scale = FormatShortest(options.time_scale);
  const std::string recording = (std::filesystem::path(out) / "session.sqlite").string();
  const std::string site_domain = std::to_string(options.domain);
  const std::string operator_domain = std::to_string(options.domain + 1);
  std::vector<std::string> common = {"--epoch", epoch, "--time-scale", scale};
  if (!options.security.empty()) common.insert(common.end(), {"--security", options.security});
  auto with = [&](std::vector<std::string> a, const std::string& report) {
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), {"--report", (std::filesystem::path(out) / report).string()});
    return a;
  };
  const std::string delay = FormatShortest(round_trip / 2.0);
  PRESIGHT_ASSIGN_OR_RETURN(
      const pid_t site,
      Spawn(with({"site", "--scene", config.scene, "--domain", site_domain, "--duration", FormatShortest(end + 0.5),
                  "--image-rate", FormatShortest(config.image_rate), "--seed", std::to_string(config.seed), "--survey",
                  FormatShortest(config.survey), "--samples-per-pixel", std::to_string(config.camera_samples_per_pixel),
                  "--jpeg-quality", std::to_string(config.jpeg_quality), "--jpeg-chroma",
                  config.jpeg_full_chroma ? "full" : "half"},
                 "site.json")));
  std::vector<std::string> link_args = {"link",
                                        "--site-domain",
                                        site_domain,
                                        "--operator-domain",
                                        operator_domain,
                                        "--duration",
                                        FormatShortest(end + 0.5),
                                        "--delay",
                                        delay,
                                        "--jitter",
                                        FormatShortest(config.jitter),
                                        "--bandwidth",
                                        FormatShortest(config.bandwidth_bps)};
  if (!options.outages.empty()) link_args.insert(link_args.end(), {"--outages", options.outages});
  PRESIGHT_ASSIGN_OR_RETURN(const pid_t link, Spawn(with(link_args, "link.json")));
  PRESIGHT_ASSIGN_OR_RETURN(const pid_t op, Spawn(with({"operator",
                                                        "--scene",
                                                        config.scene,
                                                        "--domain",
                                                        operator_domain,
                                                        "--duration",
                                                        FormatShortest(config.duration),
                                                        "--preroll",
                                                        FormatShortest(preroll),
                                                        "--survey",
                                                        FormatShortest(config.survey),
                                                        "--round-trip",
                                                        FormatShortest(round_trip),
                                                        "--width",
                                                        std::to_string(config.display_width),
                                                        "--height",
                                                        std::to_string(config.display_height),
                                                        "--seed",
                                                        std::to_string(config.seed),
                                                        "--record",
                                                        recording,
                                                        "--overwrite",
                                                        "--eval-rate",
                                                        FormatShortest(config.eval_rate),
                                                        "--image-rate",
                                                        FormatShortest(config.image_rate)},
                                                       "operator.json")));
  const int op_status = WaitFor(op);
  const int link_status = WaitFor(link);
  const int site_status = WaitFor(site);
  if (op_status != 0 || link_status != 0 || site_status != 0) {
    return Error(ErrorCode::kUnavailable, StringPrintf("a node failed: operator exit %d, link exit %d, site exit %d "
                                                       "(their messages are above)",
                                                       op_status, link_status, site_status));
  }
  return EvaluateRecording(recording, progress);
}

void RegisterNodeCommands(CommandRegistry& registry) {
  // presight site
  {
    auto a = std::make_shared<NodeArguments>();
    auto o = std::make_shared<node::SiteOptions>();
    CLI::App* app = registry.AddCommand(
        nullptr, "site", "Run the remote site (the simulated work cell: robot controller and sensor head) on DDS",
        [a, o] {
          CatchSignals();
          auto clock = MakeClock(*a);
          if (!clock.ok()) return ReportError(clock.error());
          o->clock = *clock;
          auto config = DdsConfig(*a, "site");
          if (!config.ok()) return ReportError(config.error());
          o->dds_config = *config;
          auto report = node::RunSite(*o, g_stop);
          if (!report.ok()) return ReportError(report.error());
          return WriteReport(*a, node::SiteReportJson(*report));
        });
    AddNodeOptions(app, *a);
    app->add_option("--scene", o->scene, "Built-in scene or YAML scene file")->capture_default_str();
    app->add_option("--domain", o->domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 230));
    app->add_option("--duration", o->duration, "Site time to run [s]")->capture_default_str();
    app->add_option("--image-rate", o->image_rate, "Camera images per second of site time")->capture_default_str();
    app->add_option("--jpeg-quality", o->jpeg_quality, "Starting JPEG quality")->capture_default_str();
    app->add_option("--jpeg-chroma", o->jpeg_full_chroma, "JPEG colour at full resolution (4:4:4) or half (4:2:0)")
        ->transform(CLI::CheckedTransformer(std::map<std::string, bool>{{"full", true}, {"half", false}}))
        ->default_str("full");
    app->add_option("--image-width", o->image_width, "Send images this wide (0: the camera's size)");
    app->add_option("--seed", o->seed, "Camera noise seed")->capture_default_str();
    app->add_option("--survey", o->survey, "The sensor head's survey sweep at the start [s of site time]; 0 = none")
        ->capture_default_str();
    app->add_option("--samples-per-pixel", o->samples_per_pixel, "Samples per pixel of the camera images")
        ->capture_default_str();
  }
  // presight link
  {
    auto a = std::make_shared<NodeArguments>();
    auto o = std::make_shared<node::LinkOptions>();
    struct LinkArgs {
      double delay = 0.5, jitter = 0.0, bandwidth = 20e6, loss = 0.0, reorder = 0.0;
      double up_bandwidth = 0.0;
      std::string outages;
      uint64_t seed = 1;
    };
    auto l = std::make_shared<LinkArgs>();
    CLI::App* app = registry.AddCommand(
        nullptr, "link", "Run the emulated wide-area link between the site's and the operator's DDS domains",
        [a, o, l] {
          CatchSignals();
          auto clock = MakeClock(*a);
          if (!clock.ok()) return ReportError(clock.error());
          o->clock = *clock;
          auto down = ParseLink(l->delay, l->jitter, l->bandwidth, l->loss, l->outages, l->seed);
          if (!down.ok()) return ReportError(down.error());
          auto up = ParseLink(l->delay, l->jitter, l->up_bandwidth, l->loss, l->outages, l->seed + 1);
          if (!up.ok()) return ReportError(up.error());
          if (l->reorder > 0.0) {
            // Jitter reorders samples, and some are held back one jitter interval more.
            for (transport::LinkConfig* link : {&*down, &*up}) {
              link->preserve_order = false;
              link->reorder_probability = l->reorder;
              if (Status s = link->Validate(); !s.ok()) return ReportError(s.error().WithContext("--reorder"));
            }
          }
          o->downlink = *down;
          o->uplink = *up;
          auto config = DdsConfig(*a, "link");
          if (!config.ok()) return ReportError(config.error());
          o->site_config = *config;
          o->operator_config = *config;
          auto report = node::RunLink(*o, g_stop);
          if (!report.ok()) return ReportError(report.error());
          return WriteReport(*a, node::LinkReportJson(*report));
        });
    AddNodeOptions(app, *a);
    app->add_option("--site-domain", o->site_domain, "The site's DDS domain")->capture_default_str();
    app->add_option("--operator-domain", o->operator_domain, "The operator's DDS domain")->capture_default_str();
    app->add_option("--duration", o->duration, "Site time to run [s]")->capture_default_str();
    app->add_option("--delay", l->delay, "One-way delay [s of site time]")->capture_default_str();
    app->add_option("--jitter", l->jitter, "One-way jitter, standard deviation [s]")->capture_default_str();
    app->add_option("--bandwidth", l->bandwidth, "Downlink rate [bit/s of site time]; 0 = unlimited")
        ->capture_default_str();
    app->add_option("--uplink-bandwidth", l->up_bandwidth, "Uplink rate [bit/s]; 0 = unlimited")->capture_default_str();
    app->add_option("--loss", l->loss, "Packet loss probability, both directions")->capture_default_str();
    app->add_option("--reorder", l->reorder,
                    "Probability that a sample is held back (and samples reordered by the jitter); 0 keeps order")
        ->capture_default_str();
    app->add_option("--outages", l->outages, "Outages of both directions as start,end pairs [s of site time]");
    app->add_option("--seed", l->seed, "Seed of jitter and loss")->capture_default_str();
  }
  // presight operator
  {
    auto a = std::make_shared<NodeArguments>();
    auto o = std::make_shared<node::OperatorOptions>();
    o->session.survey = 0.0;  // as the site's default
    auto round_trip = std::make_shared<double>(1.0);
    CLI::App* app = registry.AddCommand(
        nullptr, "operator",
        "Run the operator's station: the predictive display (headless) on DDS, recording the session",
        [a, o, round_trip] {
          CatchSignals();
          auto clock = MakeClock(*a);
          if (!clock.ok()) return ReportError(clock.error());
          o->clock = *clock;
          o->session.round_trips = {*round_trip};
          auto config = DdsConfig(*a, "operator");
          if (!config.ok()) return ReportError(config.error());
          o->dds_config = *config;
          auto report = node::RunOperator(*o, g_stop);
          if (!report.ok()) return ReportError(report.error());
          return WriteReport(*a, node::OperatorReportJson(*report));
        });
    AddNodeOptions(app, *a);
    app->add_option("--scene", o->session.scene, "Built-in scene or YAML scene file")->capture_default_str();
    app->add_option("--domain", o->domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 230));
    app->add_option("--duration", o->session.duration, "Session time after the pre-roll [s]")->capture_default_str();
    app->add_option("--preroll", o->preroll, "Site time at which the program starts moving [s]")->capture_default_str();
    app->add_option("--survey", o->session.survey, "The sensor head's survey sweep at the start, as the site's [s]")
        ->capture_default_str();
    app->add_option("--round-trip", *round_trip, "Round trip assumed until measured [s]")->capture_default_str();
    app->add_option("--width", o->session.display_width, "Display width [px]")->capture_default_str();
    app->add_option("--height", o->session.display_height, "Display height [px]")->capture_default_str();
    app->add_option("--frame-rate", o->frame_rate, "Display frames per wall second")->capture_default_str();
    app->add_option("--eval-rate", o->session.eval_rate, "Frames per second the replay evaluates")
        ->capture_default_str();
    app->add_option("--image-rate", o->session.image_rate, "The site's image rate (for the replay)")
        ->capture_default_str();
    app->add_option("--seed", o->session.seed, "Seed (pose errors of the local model come from the same one)")
        ->capture_default_str();
    app->add_option("--record", o->record_path, "Record the session to this SQLite file");
    app->add_flag("--overwrite", o->overwrite_recording, "Replace an existing recording");
    app->add_flag("!--no-rearm", o->rearm, "After a deadman stop, do not arm again");
  }
}

}  // namespace presight::exe
