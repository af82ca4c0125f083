// The `presight` command as a user meets it: help, version, info, and errors that name their cause.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "presight/testing/testing.h"
#include "run_command.h"

namespace presight::testing {
namespace {

// `presight demo` with a configuration file that holds `yaml`.
CommandOutput DemoWithConfig(const std::string& yaml) {
  const std::string dir = TempDir();
  const std::string path = dir + "/demo.yaml";
  {
    std::ofstream out(path);
    out << yaml;
  }
  return RunPresight("demo --config " + path + " --out " + dir + "/out");
}

TEST(Cli, HelpListsCommands) {
  const CommandOutput r = RunPresight("--help");
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("info"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("demo"), std::string::npos) << r.out;
}

TEST(Cli, VersionPrintsVersion) {
  const CommandOutput r = RunPresight("--version");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_EQ(r.out.rfind("presight 0.", 0), 0u) << r.out;
}

TEST(Cli, UnknownCommandIsAUsageError) {
  const CommandOutput r = RunPresight("frobnicate");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos) << r.err;
}

TEST(Cli, InfoReportsBuildAndHeadlessOpenGl) {
  const CommandOutput r = RunPresight("info --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_FALSE(info["version"].get<std::string>().empty());
  EXPECT_TRUE(info["dependencies"].contains("OpenCV"));
  // This machine renders headless through EGL (Mesa llvmpipe); a regression here breaks rendering.
  EXPECT_TRUE(info["headless_opengl"]["available"].get<bool>()) << info.dump(2);
  EXPECT_FALSE(info["headless_opengl"]["renderer"].get<std::string>().empty());
  // llvmpipe's rasterizer threads are pinned one to a core; a GPU driver has none.
  if (info["headless_opengl"]["renderer"].get<std::string>().find("llvmpipe") != std::string::npos) {
    EXPECT_GT(info["headless_opengl"]["rasterizer_threads_pinned"].get<int>(), 0) << info.dump(2);
  }
  const CommandOutput text = RunPresight("info");
  EXPECT_EQ(text.exit_status, 0);
  EXPECT_NE(text.out.find("headless OpenGL: yes"), std::string::npos) << text.out;
}

TEST(Cli, MalformedConfigurationNamesFileLineAndKey) {
  const std::string dir = TempDir();
  const std::string path = dir + "/demo.yaml";
  {
    std::ofstream out(path);
    out << "# a demo configuration with a mistake on line 3\n"
           "duration: 2\n"
           "jpeg_quality: high\n";
  }
  const CommandOutput r = RunPresight("demo --config " + path + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find(path + ":3: key 'jpeg_quality': expected an integer, got 'high'"), std::string::npos) << r.err;
  // One clear line, no stack trace, no abort.
  EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Aborted"), std::string::npos) << r.err;
}

TEST(Cli, RightImagesFasterThanTheLeftAreRefused) {
  const CommandOutput r = DemoWithConfig("duration: 2\nimage_rate: 10\nright_image_rate: 20\n");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("right_image_rate = 20 must be in [0, image_rate] Hz"), std::string::npos) << r.err;
}

TEST(Cli, MisspeltConfigurationKeyIsNamed) {
  const CommandOutput r = DemoWithConfig("duration: 2\nround_trip: 1.0\n");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("round_trip"), std::string::npos) << r.err;
}

// The main job end to end at reduced size: a short session of the work cell at 320x240 with a 1 s round
// trip. The display must beat the delayed video and the depth reprojection. The survey sweep before the
// task shows the memory the work area to either side; at 4:3 the operator's head still looks past the
// top and bottom of every image, so the untextured fraction is only bounded here; the full session's
// figures are in docs/benchmarks.md.
TEST(Cli, DemoRunsTheClosedLoopEndToEnd) {
  const std::string dir = TempDir();
  const CommandOutput r = RunPresight("demo --duration 2 --width 320 --height 240 --delays 1 --out " + dir);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  std::ifstream in(dir + "/metrics.json");
  ASSERT_TRUE(in.good());
  const auto metrics = nlohmann::json::parse(in);
  ASSERT_EQ(metrics["round_trips"].size(), 1u);
  const auto& rt = metrics["round_trips"][0];
  EXPECT_EQ(rt["round_trip_s"].get<double>(), 1.0);
  EXPECT_GT(rt["images_received"].get<int>(), 10);
  EXPECT_EQ(rt["frames"].size(), 11u);  // 2 s at 5 Hz, both ends
  const auto& d0 = rt["methods"]["D0"];
  const auto& d2 = rt["methods"]["D2"];
  const auto& presight = rt["methods"]["presight"];
  EXPECT_GT(presight["psnr_db"].get<double>(), d0["psnr_db"].get<double>() + 3.0) << rt["methods"].dump(2);
  EXPECT_GT(presight["psnr_db"].get<double>(), d2["psnr_db"].get<double>()) << rt["methods"].dump(2);
  EXPECT_GT(presight["ssim"].get<double>(), d0["ssim"].get<double>()) << rt["methods"].dump(2);
  EXPECT_LT(presight["untextured_fraction"].get<double>(), 0.15) << rt["methods"].dump(2);
  // Inferred pixels are counted apart; only presight infers.
  EXPECT_GE(presight["inferred_fraction"].get<double>(), 0.0);
  EXPECT_LT(presight["untextured_fraction"].get<double>() + presight["inferred_fraction"].get<double>(), 1.0);
  EXPECT_EQ(d2["inferred_fraction"].get<double>(), 0.0);
  EXPECT_GT(rt["frame_ms_p50"].get<double>(), 0.0);
  // The quad of the frame-time target, timed beside every frame and again alone after the session.
  for (const auto& frame : rt["frames"]) EXPECT_GT(frame["quad_ms"].get<double>(), 0.0);
  // The main thread's part of each frame is part of the frame.
  for (const auto& frame : rt["frames"]) {
    EXPECT_GT(frame["submit_ms"].get<double>(), 0.0);
    EXPECT_LE(frame["submit_ms"].get<double>(), frame["presight_ms"].get<double>());
  }
  EXPECT_GT(metrics["quad_ms_p50"].get<double>(), 0.0);
  EXPECT_GT(metrics["quad_alone_ms_p50"].get<double>(), 0.0);
  EXPECT_GT(rt["receive_ms_p50"].get<double>(), 0.0);
  EXPECT_GE(rt["receive_ms_p99"].get<double>(), rt["receive_ms_p50"].get<double>());
  EXPECT_FALSE(metrics["pose_errors"].empty());
  for (const char* file : {"report.html", "metrics.json", "vendor/vega-lite.min.js"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;
  }
  int frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir + "/frames"))
    frames += entry.path().extension() == ".png";
  EXPECT_EQ(frames, 3 * 6);  // three sample frames: truth, four methods, presight's untextured pixels marked
}

TEST(Cli, EvalPrintsTheTableAsJson) {
  const CommandOutput r = RunPresight("eval --duration 1 --width 160 --height 120 --delays 0.2,1 --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto table = nlohmann::json::parse(r.out);
  ASSERT_EQ(table["delays"].size(), 2u);
  EXPECT_EQ(table["delays"][0]["round_trip_s"].get<double>(), 0.2);
  for (const char* method : {"D0", "D1", "D2", "presight"}) {
    const auto& m = table["delays"][1]["methods"][method];
    EXPECT_TRUE(m.contains("psnr_db")) << method;
    EXPECT_TRUE(m.contains("ssim")) << method;
    EXPECT_TRUE(m.contains("untextured_fraction")) << method;
    EXPECT_TRUE(m.contains("inferred_fraction")) << method;
  }
  EXPECT_GT(table["delays"][1]["methods"]["presight"]["frame_ms_p99"].get<double>(), 0.0);
  EXPECT_GT(table["quad_ms_p50"].get<double>(), 0.0);
  EXPECT_GT(table["quad_alone_ms_p50"].get<double>(), 0.0);
}

TEST(Cli, EvalRefusesBadDelays) {
  const CommandOutput r = RunPresight("eval --delays 0.5,fast --json");
  EXPECT_NE(r.exit_status, 0);
  EXPECT_NE(r.err.find("--delays"), std::string::npos) << r.err;
}

TEST(Cli, MissingConfigurationFile) {
  const CommandOutput r = RunPresight("demo --config /nonexistent/demo.yaml");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("'/nonexistent/demo.yaml' does not exist"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace presight::testing
