#include "presight/eval/session_report.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "presight/eval/charts.h"
#include "presight/eval/html_report.h"
#include "presight/image/image_io.h"
#include "presight/util/file.h"
#include "presight/util/text.h"

namespace presight::eval {
namespace {

constexpr Method kMethods[kMethodCount] = {Method::kD0, Method::kD1, Method::kD2, Method::kPresight};

// JSON has no infinity: identical images (infinite PSNR) are written as null.
nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json ScoreJson(const MethodScore& s) {
  return {{"psnr_db", Number(s.psnr_db)},
          {"ssim", Number(s.ssim)},
          {"untextured_fraction", s.untextured_fraction},
          {"inferred_fraction", s.inferred_fraction}};
}

nlohmann::json ConfigJson(const SessionConfig& c) {
  return {{"scene", c.scene},
          {"duration_s", c.duration},
          {"round_trips_s", c.round_trips},
          {"jitter_s", c.jitter},
          {"bandwidth_bps", c.bandwidth_bps},
          {"image_rate_hz", c.image_rate},
          {"jpeg_quality", c.jpeg_quality},
          {"jpeg_full_chroma", c.jpeg_full_chroma},
          {"eval_rate_hz", c.eval_rate},
          {"display_width", c.display_width},
          {"display_height", c.display_height},
          {"head_motion", c.head_motion},
          {"survey_s", c.survey},
          {"right_image_rate_hz", c.right_image_rate},
          {"camera_samples_per_pixel", c.camera_samples_per_pixel},
          {"truth_samples_per_pixel", c.truth_samples_per_pixel},
          {"inject_pose_errors", c.inject_pose_errors},
          {"seed", c.seed}};
}

std::string Fixed(double v, int digits) {
  return std::isfinite(v) ? StringPrintf("%.*f", digits, v) : std::string("inf");
}

}  // namespace

std::string SessionMetricsJson(const SessionResult& result) {
  nlohmann::json root;
  root["config"] = ConfigJson(result.config);
  root["renderer"] = result.renderer;
  root["wall_seconds"] = result.wall_seconds;
  root["quad_ms_p50"] = result.quad_ms_p50;
  root["quad_alone_ms_p50"] = result.quad_alone_ms_p50;
  nlohmann::json round_trips = nlohmann::json::array();
  for (const RoundTripResult& rt : result.round_trips) {
    nlohmann::json j;
    j["round_trip_s"] = rt.round_trip;
    j["images_sent"] = rt.images_sent;
    j["images_received"] = rt.images_received;
    j["images_lost"] = rt.images_lost;
    j["frame_ms_p50"] = rt.frame_ms_p50;
    j["frame_ms_p99"] = rt.frame_ms_p99;
    j["receive_ms_p50"] = rt.receive_ms_p50;
    j["receive_ms_p99"] = rt.receive_ms_p99;
    for (Method m : kMethods) j["methods"][MethodName(m)] = ScoreJson(rt.mean[static_cast<int>(m)]);
    nlohmann::json frames = nlohmann::json::array();
    for (const FrameRecord& f : rt.frames) {
      nlohmann::json fj = {{"t_p", f.t_p},
                           {"image_age_s", Number(f.t_p - f.image_time)},
                           {"presight_ms", f.presight_ms},
                           {"quad_ms", f.quad_ms},
                           {"submit_ms", f.submit_ms}};
      for (Method m : kMethods) fj[MethodName(m)] = ScoreJson(f.scores[static_cast<int>(m)]);
      frames.push_back(fj);
    }
    j["frames"] = frames;
    nlohmann::json accuracy = nlohmann::json::array();
    for (const predict::AccuracyReport& a : rt.accuracy) {
      accuracy.push_back({{"time", a.time}, {"psnr_db", Number(a.psnr_db)}, {"ssim", a.ssim}, {"changed", a.changed}});
    }
    j["accuracy"] = accuracy;
    round_trips.push_back(j);
  }
  root["round_trips"] = round_trips;
  nlohmann::json errors = nlohmann::json::array();
  for (const predict::InjectedPoseError& e : result.pose_errors) {
    errors.push_back(
        {{"object", e.object}, {"translation_m", e.translation}, {"rotation_deg", e.rotation * 180.0 / M_PI}});
  }
  root["pose_errors"] = errors;
  root["events"] = result.events;
  return root.dump(2) + "\n";
}

std::string SessionTableJson(const SessionResult& result) {
  nlohmann::json table = nlohmann::json::array();
  for (const RoundTripResult& rt : result.round_trips) {
    nlohmann::json row = {{"round_trip_s", rt.round_trip}};
    for (Method m : kMethods) row["methods"][MethodName(m)] = ScoreJson(rt.mean[static_cast<int>(m)]);
    row["methods"]["presight"]["frame_ms_p50"] = rt.frame_ms_p50;
    row["methods"]["presight"]["frame_ms_p99"] = rt.frame_ms_p99;
    row["methods"]["presight"]["receive_ms_p50"] = rt.receive_ms_p50;
    row["methods"]["presight"]["receive_ms_p99"] = rt.receive_ms_p99;
    table.push_back(row);
  }
  return nlohmann::json(
             {{"delays", table}, {"quad_ms_p50", result.quad_ms_p50}, {"quad_alone_ms_p50", result.quad_alone_ms_p50}})
             .dump(2) +
         "\n";
}

Status WriteSessionReport(const SessionResult& result, const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir / "frames", error);
  if (error) return Error(ErrorCode::kIo, "cannot create '" + (dir / "frames").string() + "': " + error.message());
  PRESIGHT_TRY(WriteFileAtomically((dir / "metrics.json").string(), SessionMetricsJson(result)));

  HtmlReport report("presight: predictive display against delayed video");
  const SessionConfig& c = result.config;
  report.AddParagraph(StringPrintf(
      "Scene %s, %.1f s evaluated at %.1f Hz, display %dx%d, camera images at %.1f Hz (JPEG quality %d), "
      "downlink %s, jitter %.0f ms; %zu pose errors injected into the local model. Renderer: %s. Wall time %.0f s.",
      c.scene.c_str(), c.duration, c.eval_rate, c.display_width, c.display_height, c.image_rate, c.jpeg_quality,
      c.bandwidth_bps > 0 ? StringPrintf("%.1f Mbit/s", c.bandwidth_bps / 1e6).c_str() : "unlimited", 1e3 * c.jitter,
      result.pose_errors.size(), result.renderer.c_str(), result.wall_seconds));

  if (!result.round_trips.empty()) {
    const RoundTripResult& main = result.round_trips.front();
    report.AddHeading(StringPrintf("Frames at %.1f s round trip", main.round_trip));
    for (std::size_t i = 0; i < result.samples.size(); ++i) {
      const SampleFrame& s = result.samples[i];
      std::vector<ReportImage> row;
      const std::string stem = StringPrintf("frames/t%05.2f", s.t_p);
      PRESIGHT_TRY(WriteImage((dir / (stem + "_truth.png")).string(), s.truth));
      row.push_back({stem + "_truth.png", StringPrintf("truth, t = %.2f s", s.t_p)});
      for (Method m : kMethods) {
        const std::string file = stem + "_" + MethodName(m) + ".png";
        PRESIGHT_TRY(WriteImage((dir / file).string(), s.methods[static_cast<int>(m)]));
        row.push_back({file, MethodName(m)});
      }
      // Where presight showed no image's texture (the model's own colour), in magenta; where it
      // inferred one from seen points beside, in cyan.
      if (!s.presight_textured.empty()) {
        Image marked = s.methods[static_cast<int>(Method::kPresight)].Clone();
        const double pixels = static_cast<double>(marked.width()) * marked.height();
        double inferred = 0.0;
        if (!s.presight_seen.empty()) {
          cv::Mat guessed;
          cv::bitwise_and(s.presight_textured.mat(), s.presight_seen.mat() == 0, guessed);
          marked.mat().setTo(cv::Scalar(0, 255, 255), guessed);
          inferred = static_cast<double>(cv::countNonZero(guessed)) / pixels;
        }
        marked.mat().setTo(cv::Scalar(255, 0, 255), s.presight_textured.mat() == 0);
        const std::string file = stem + "_presight_untextured.png";
        PRESIGHT_TRY(WriteImage((dir / file).string(), marked));
        row.push_back(
            {file, StringPrintf("presight, untextured in magenta (%.1f %%), inferred in cyan (%.1f %%)",
                                100.0 * (1.0 - static_cast<double>(s.presight_textured.CountValid()) / pixels),
                                100.0 * inferred)});
      }
      report.AddImages(row);
    }

    std::vector<std::vector<std::string>> rows;
    for (const RoundTripResult& rt : result.round_trips) {
      for (Method m : kMethods) {
        const MethodScore& s = rt.mean[static_cast<int>(m)];
        rows.push_back({Fixed(rt.round_trip, 1), MethodName(m), Fixed(s.psnr_db, 2), Fixed(s.ssim, 4),
                        Fixed(100.0 * s.untextured_fraction, 2),
                        m == Method::kPresight ? Fixed(100.0 * s.inferred_fraction, 2) : "",
                        m == Method::kPresight ? Fixed(rt.frame_ms_p50, 2) + " / " + Fixed(rt.frame_ms_p99, 2) : ""});
      }
    }
    report.AddHeading("Means");
    report.AddTable(
        {"round trip [s]", "method", "PSNR [dB]", "SSIM", "untextured [%]", "inferred [%]", "frame p50 / p99 [ms]"},
        rows);

    std::vector<SeriesPoint> psnr, ssim;
    for (const FrameRecord& f : main.frames) {
      for (Method m : kMethods) {
        psnr.push_back({MethodName(m), f.t_p, f.scores[static_cast<int>(m)].psnr_db});
        ssim.push_back({MethodName(m), f.t_p, f.scores[static_cast<int>(m)].ssim});
      }
    }
    report.AddHeading("Quality over time");
    PRESIGHT_TRY(report.AddChart(LineChartSpec("PSNR against the truth", "t_p [s]", "PSNR [dB]", psnr)));
    PRESIGHT_TRY(report.AddChart(LineChartSpec("SSIM against the truth", "t_p [s]", "SSIM", ssim)));

    std::vector<SeriesPoint> by_delay_psnr, by_delay_ssim;
    for (const RoundTripResult& rt : result.round_trips) {
      for (Method m : kMethods) {
        by_delay_psnr.push_back({MethodName(m), rt.round_trip, rt.mean[static_cast<int>(m)].psnr_db});
        by_delay_ssim.push_back({MethodName(m), rt.round_trip, rt.mean[static_cast<int>(m)].ssim});
      }
    }
    report.AddHeading("Quality against round trip");
    PRESIGHT_TRY(report.AddChart(LineChartSpec("mean PSNR", "round trip [s]", "PSNR [dB]", by_delay_psnr, true)));
    PRESIGHT_TRY(report.AddChart(LineChartSpec("mean SSIM", "round trip [s]", "SSIM", by_delay_ssim, true)));

    std::vector<double> ms;
    for (const FrameRecord& f : main.frames) ms.push_back(f.presight_ms);
    report.AddHeading("Frame time");
    report.AddParagraph(
        StringPrintf("presight's display draw at %dx%d: p50 %.2f ms, p99 %.2f ms; a full-screen "
                     "textured quad in the same context, timed beside each frame as the frame is: %.2f ms p50 "
                     "(ratio %.2f); the quad drawn 30 times in a row after the session: %.2f ms.",
                     c.display_width, c.display_height, main.frame_ms_p50, main.frame_ms_p99, result.quad_ms_p50,
                     result.quad_ms_p50 > 0 ? main.frame_ms_p50 / result.quad_ms_p50 : 0.0, result.quad_alone_ms_p50));
    PRESIGHT_TRY(report.AddChart(HistogramSpec("presight frame time", "frame time [ms]", ms, 1.0)));

    std::vector<SeriesPoint> monitor;
    for (const predict::AccuracyReport& a : main.accuracy) monitor.push_back({"monitor", a.time, a.psnr_db});
    report.AddHeading("Online accuracy monitor");
    report.AddParagraph(
        "When a real image arrives, the display predicts it from the same camera and compares (PSNR over the pixels "
        "it could texture); surfaces whose residual stays high are flagged as changed and lose their older texture.");
    PRESIGHT_TRY(report.AddChart(LineChartSpec("prediction of each arriving image", "t_r [s]", "PSNR [dB]", monitor)));
  }
  if (!result.events.empty()) {
    report.AddHeading("Task events at the site");
    std::vector<std::vector<std::string>> rows;
    for (const std::string& e : result.events) rows.push_back({e});
    report.AddTable({"event"}, rows);
  }
  return report.Write(dir);
}

}  // namespace presight::eval
