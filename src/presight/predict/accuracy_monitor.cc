#include "presight/predict/accuracy_monitor.h"

#include <algorithm>

#include "presight/image/quality.h"
#include "presight/util/text.h"

namespace presight::predict {

AccuracyMonitor::AccuracyMonitor(AccuracyMonitorOptions options) : options_(options) {}

Result<AccuracyReport> AccuracyMonitor::Observe(double time, const Image& prediction, const Image& real,
                                                const Image& part_ids, const Mask* valid) {
  if (part_ids.format() != PixelFormat::kLabel32 || part_ids.width() != real.width() ||
      part_ids.height() != real.height()) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("accuracy monitor: part ids must be label32 %s, got %s %s",
                                                           SizeText(real.width(), real.height()).c_str(),
                                                           std::string(PixelFormatName(part_ids.format())).c_str(),
                                                           SizeText(part_ids.width(), part_ids.height()).c_str()));
  }
  AccuracyReport report;
  report.time = time;
  PRESIGHT_ASSIGN_OR_RETURN(report.psnr_db, Psnr(prediction, real, valid, options_.psnr_peak));
  PRESIGHT_ASSIGN_OR_RETURN(const SsimResult ssim, Ssim(prediction, real, SsimOptions{}, valid));
  report.ssim = ssim.ssim;
  report.valid_pixels = valid != nullptr ? valid->CountValid() : static_cast<int64_t>(real.width()) * real.height();
  PRESIGHT_ASSIGN_OR_RETURN(const auto residuals, RegionResiduals(prediction, real, part_ids, valid));

  for (const auto& [part_id, residual] : residuals) {
    if (part_id == 0) continue;
    SurfaceAccuracy surface;
    surface.part_id = part_id;
    surface.pixel_count = residual.pixel_count;
    surface.mean_absolute_error = residual.mean_absolute_error;
    surface.rms_error = residual.rms_error;
    SurfaceState& state = surfaces_[part_id];
    if (residual.pixel_count >= options_.min_pixels) {
      if (residual.mean_absolute_error > options_.changed_threshold) {
        ++state.above;
        state.below = 0;
        if (!state.changed && state.above >= options_.changed_after) {
          state.changed = true;
          report.newly_changed.push_back(part_id);
        }
      } else {
        state.above = 0;
        if (state.changed && ++state.below >= options_.changed_after) {
          state.changed = false;
          state.below = 0;
        }
      }
    }
    surface.changed = state.changed;
    report.surfaces.push_back(surface);
  }
  for (const auto& [part_id, state] : surfaces_) {
    if (state.changed) report.changed.push_back(part_id);
  }
  history_.push_back(report);
  return report;
}

bool AccuracyMonitor::IsChanged(int part_id) const {
  const auto it = surfaces_.find(part_id);
  return it != surfaces_.end() && it->second.changed;
}

void AccuracyMonitor::Reset(int part_id) {
  surfaces_.erase(part_id);
}

}  // namespace presight::predict
