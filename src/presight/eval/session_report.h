// The outputs of a session (session.h): DIR/metrics.json, DIR/report.html and the frames as PNG files.
//
// metrics.json:
//   {"config": {...}, "renderer": "...", "wall_seconds": s, "quad_ms_p50": ms, "quad_alone_ms_p50": ms,
//    "round_trips": [{"round_trip_s": 1.0, "images_sent": n, "images_received": n, "images_lost": n,
//                     "frame_ms_p50": ms, "frame_ms_p99": ms, "receive_ms_p50": ms, "receive_ms_p99": ms,
//                     "methods": {"D0": {"psnr_db", "ssim", "untextured_fraction", "inferred_fraction"}, "D1": ..,
//                                 "D2": .., "presight": ..},
//                     "frames": [{"t_p", "image_age_s", "presight_ms", "quad_ms", "submit_ms", "D0": {...}, ...}],
//                     "accuracy": [{"time", "psnr_db", "ssim", "changed": [part ids]}]}],
//    "pose_errors": [{"object", "translation_m", "rotation_deg"}], "events": ["..."]}
// report.html: the sample frames side by side (truth, D0, D1, D2, presight), PSNR and SSIM over time,
// quality against round trip, the frame-time histogram, the table of means, and the monitor's figures.
#pragma once

#include <filesystem>
#include <string>

#include "presight/eval/session.h"
#include "presight/util/status.h"

namespace presight::eval {

// The metrics as JSON text (the layout above).
std::string SessionMetricsJson(const SessionResult& result);

// The table of `presight eval --json`: for each round trip and method, mean PSNR, SSIM, untextured and
// inferred fractions, and the frame time p50/p99 for presight, as JSON text.
std::string SessionTableJson(const SessionResult& result);

// Writes metrics.json, report.html (with vendor/ scripts) and frames/*.png into `dir` (created).
// kNotFound when the charting scripts are missing (everything else is written).
Status WriteSessionReport(const SessionResult& result, const std::filesystem::path& dir);

}  // namespace presight::eval
