// AccuracyMonitor: presight's live, honest measure of its own picture.
//
// When the real image taken at time t arrives (late), the predictive display renders its prediction for
// t from that camera's pose and hands both to the monitor, together with the part-id image of the
// model rendered from the same camera (which surface each pixel shows) and the pixels that the
// prediction could texture. The monitor computes
//   - PSNR and SSIM of the prediction against the real image over the valid pixels;
//   - per surface (part id) the mean absolute and RMS residual in 8-bit grey levels;
// and keeps a history per surface: a surface whose mean absolute residual stays above
// `changed_threshold` for `changed_after` consecutive observations (each with at least
// `min_pixels` pixels) is flagged as changed: the model or its texture no longer matches the world,
// and the flag is the input for texture replacement and model updates. A surface that matches again
// for `changed_after` observations loses its flag.
//
// The figures are published as AccuracyReport values (one per real image).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight::predict {

struct AccuracyMonitorOptions {
  double changed_threshold = 25.0;  // mean |prediction - real| in grey levels that counts as "differs"
  int changed_after = 3;            // consecutive observations
  int64_t min_pixels = 50;          // a surface seen by fewer pixels is not judged
  double psnr_peak = 255.0;
};

struct SurfaceAccuracy {
  int part_id = 0;
  int64_t pixel_count = 0;
  double mean_absolute_error = 0.0;  // grey levels
  double rms_error = 0.0;
  bool changed = false;  // the flag after this observation
};

struct AccuracyReport {
  double time = 0.0;     // [s] the real image's time
  double psnr_db = 0.0;  // over valid pixels
  double ssim = 0.0;
  int64_t valid_pixels = 0;
  std::vector<SurfaceAccuracy> surfaces;  // by part id
  std::vector<int> newly_changed;         // part ids flagged by this observation
  std::vector<int> changed;               // every part id flagged now
};

class AccuracyMonitor {
 public:
  explicit AccuracyMonitor(AccuracyMonitorOptions options = {});

  // Compares `prediction` with `real` (kRgb8 or kGrey8, the same size and format) over the pixels of
  // `valid` (nullptr: all). `part_ids` (kLabel32, same size) names the surface of each pixel; 0 is not
  // a surface. Errors (kInvalidArgument) for mismatched sizes or formats; the history is unchanged then.
  Result<AccuracyReport> Observe(double time, const Image& prediction, const Image& real, const Image& part_ids,
                                 const Mask* valid = nullptr);

  bool IsChanged(int part_id) const;
  // Forgets a surface's history and flag (after its texture was replaced or the model updated).
  void Reset(int part_id);
  const std::vector<AccuracyReport>& history() const { return history_; }

 private:
  struct SurfaceState {
    int above = 0;  // consecutive observations above the threshold
    int below = 0;  // consecutive observations below it while flagged
    bool changed = false;
  };
  AccuracyMonitorOptions options_;
  std::map<int, SurfaceState> surfaces_;
  std::vector<AccuracyReport> history_;
};

}  // namespace presight::predict
