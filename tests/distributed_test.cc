// presight's distributed operation end to end: `presight demo --processes` runs the site, the link and
// the operator as three processes over DDS (loopback only), with a link outage in the middle of the
// arm's motion, and evaluates the operator's recording; then `presight eval --replay` evaluates the
// recording again. What it checks: delivery between the processes; the deadman (the arm at rest within
// 100 ms of site time after the last setpoint, and the wall time it took); no replay after the outage
// (the first setpoint applied afterwards comes after the operator armed again, and the arm holds where
// it stopped); the measured round trip; the report.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "presight/testing/testing.h"
#include "run_command.h"

namespace presight::testing {
namespace {

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in, nullptr, false);
}

TEST(Distributed, ProcessesSurviveAnOutageWithoutReplayingStaleCommands) {
  const std::filesystem::path dir = std::filesystem::path(TempDir()) / "demo";
  // One sample per pixel keeps the site's camera light on this machine.
  const std::filesystem::path config = std::filesystem::path(TempDir()) / "session.yaml";
  {
    std::ofstream out(config);
    out << "camera_samples_per_pixel: 1\ntruth_samples_per_pixel: 1\n";
  }
  // Round trip 1 s (0.5 s each way); without the survey sweep the program moves from 1.5 s; the outage
  // cuts both directions for 0.5 s of site time while the arm moves.
  const CommandOutput r = RunPresight(
      "demo --processes --duration 4 --width 160 --height 90 --survey 0 --outages 2.5,3.0 "
      "--domain 70 --config " +
      config.string() + " --out " + dir.string());
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "report.html"));
  EXPECT_TRUE(std::filesystem::exists(dir / "metrics.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "session.sqlite"));

  const nlohmann::json site = ReadJson(dir / "site.json");
  const nlohmann::json op = ReadJson(dir / "operator.json");
  const nlohmann::json link = ReadJson(dir / "link.json");
  ASSERT_FALSE(site.is_discarded() || op.is_discarded() || link.is_discarded());

  // Delivery: setpoints applied at the site, images shown by the operator, round trip measured.
  EXPECT_GT(site["setpoints"]["applied"].get<int>(), 200) << site.dump(2);
  EXPECT_GT(site["images"]["sent"].get<int>(), 5);
  EXPECT_GT(op["images_received"].get<int>(), 3) << op.dump(2);
  EXPECT_GT(op["receive_ms_p50"].get<double>(), 0.0) << op.dump(2);
  // The display takes an image in steps with frames in between: a step is part of an image's work.
  EXPECT_GT(op["receive_step_ms_p50"].get<double>(), 0.0) << op.dump(2);
  EXPECT_LE(op["receive_step_ms_p50"].get<double>(), op["receive_ms_p50"].get<double>()) << op.dump(2);
  EXPECT_TRUE(op.contains("frames_missed")) << op.dump(2);
  // Each image the site sent reaches the display at most once, baked or dropped for a newer one.
  EXPECT_LE(op["images_received"].get<int>() + op["images_skipped"].get<int>(), site["images"]["sent"].get<int>())
      << op.dump(2);
  EXPECT_NEAR(op["round_trip_s"].get<double>(), 1.0, 0.1);
  EXPECT_GT(link["uplink"]["outage_drops"].get<int>(), 0) << link.dump(2);

  // The deadman stop of the outage: the stream's last setpoint is stamped about 3.0 s (the last one
  // sent before the outage began, 0.5 s ahead of its sending time).
  const nlohmann::json* outage_stop = nullptr;
  for (const nlohmann::json& stop : site["deadman_stops"]) {
    const double last = stop["last_setpoint_time"].get<double>();
    if (last > 2.4 && last < 3.2) outage_stop = &stop;
  }
  ASSERT_NE(outage_stop, nullptr) << site.dump(2);
  EXPECT_LE((*outage_stop)["stop_after_s"].get<double>(), 0.1) << outage_stop->dump(2);
  EXPECT_GE((*outage_stop)["stop_after_s"].get<double>(), 0.0);
  EXPECT_GE((*outage_stop)["wall_seconds"].get<double>(), 0.0);
  // No replay: what is applied after the stop was sent after the operator armed again.
  ASSERT_FALSE((*outage_stop)["first_setpoint_after"].is_null()) << outage_stop->dump(2);
  EXPECT_GT((*outage_stop)["first_setpoint_after"].get<double>(), (*outage_stop)["stopped_time"].get<double>() + 0.5);
  EXPECT_GE(op["rearms"].get<int>(), 1);
  const auto held = (*outage_stop)["q_at_rest"].get<std::vector<double>>();
  const auto final_q = site["final_q"].get<std::vector<double>>();
  ASSERT_EQ(held.size(), 6u);
  ASSERT_EQ(final_q.size(), 6u);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(final_q[j], held[j], 0.02) << "joint " << j + 1;

  // The report's table, and the recording evaluated again offline.
  const nlohmann::json metrics = ReadJson(dir / "metrics.json");
  ASSERT_FALSE(metrics.is_discarded());
  const CommandOutput replay = RunPresight("eval --replay " + (dir / "session.sqlite").string() + " --json");
  ASSERT_EQ(replay.exit_status, 0) << replay.err;
  const nlohmann::json table = nlohmann::json::parse(replay.out, nullptr, false);
  ASSERT_FALSE(table.is_discarded()) << replay.out;
  EXPECT_NE(replay.out.find("presight"), std::string::npos) << replay.out;
}

TEST(Distributed, BadArgumentsAreRefusedWithTheirCause) {
  CommandOutput r = RunPresight("link --site-domain 3 --operator-domain 3 --duration 1");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("must differ"), std::string::npos) << r.err;
  r = RunPresight("link --site-domain 3 --operator-domain 4 --outages 1,2,3");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--outages"), std::string::npos) << r.err;
  r = RunPresight("site --time-scale 0 --duration 1");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("time scale"), std::string::npos) << r.err;
  const std::filesystem::path missing = std::filesystem::path(TempDir()) / "missing.sqlite";
  r = RunPresight("eval --replay " + missing.string());
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;
  // A file that is not a recording.
  const std::filesystem::path bogus = std::filesystem::path(TempDir()) / "bogus.sqlite";
  std::ofstream(bogus) << "not a recording";
  r = RunPresight("eval --replay " + bogus.string());
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("bogus.sqlite"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace presight::testing
