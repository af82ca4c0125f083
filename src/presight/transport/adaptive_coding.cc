#include "presight/transport/adaptive_coding.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "presight/util/text.h"

namespace presight::transport {

namespace {

// An image whose link time is below this took "no measurable time" (the link was idle and fast).
constexpr double kMinMeasurableTransmitS = 1e-5;

Error InvalidField(std::string_view field, double value, std::string_view rule) {
  return Error(ErrorCode::kInvalidArgument,
               fmt::format("adaptive coding: {} = {} {}", field, FormatShortest(value), rule));
}

Status CheckPositive(std::string_view field, double value) {
  if (!std::isfinite(value) || value <= 0.0) return InvalidField(field, value, "must be positive and finite");
  return OkStatus();
}

}  // namespace

double RelativeJpegSize(int quality) {
  // libjpeg-turbo sizes of textured 640x480 images (noise, gradients and edges), relative to quality
  // 85, measured with EncodeJpeg; linear between the listed qualities.
  static constexpr std::array<std::pair<int, double>, 12> kCurve = {{{1, 0.10},
                                                                     {10, 0.22},
                                                                     {20, 0.32},
                                                                     {30, 0.40},
                                                                     {40, 0.47},
                                                                     {50, 0.53},
                                                                     {60, 0.60},
                                                                     {70, 0.70},
                                                                     {80, 0.85},
                                                                     {85, 1.00},
                                                                     {90, 1.25},
                                                                     {100, 3.00}}};
  quality = std::clamp(quality, 1, 100);
  for (std::size_t i = 1; i < kCurve.size(); ++i) {
    if (quality <= kCurve[i].first) {
      const auto [q0, s0] = kCurve[i - 1];
      const auto [q1, s1] = kCurve[i];
      return s0 + (s1 - s0) * static_cast<double>(quality - q0) / static_cast<double>(q1 - q0);
    }
  }
  return kCurve.back().second;
}

Status AdaptiveCodingConfig::Validate() const {
  PRESIGHT_TRY(CheckPositive("queue_delay_bound_s", queue_delay_bound_s));
  if (!(margin > 0.0 && margin <= 1.0)) return InvalidField("margin", margin, "must be in (0, 1]");
  if (!(min_quality >= 1 && min_quality <= max_quality && max_quality <= 100)) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("adaptive coding: qualities min_quality = {}, max_quality = {} must satisfy 1 <= min <= "
                             "max <= 100",
                             min_quality, max_quality));
  }
  if (quality_step < 1) return InvalidField("quality_step", quality_step, "must be at least 1");
  if (scales.empty()) return Error(ErrorCode::kInvalidArgument, "adaptive coding: scales is empty");
  for (std::size_t i = 0; i < scales.size(); ++i) {
    if (!(scales[i] > 0.0 && scales[i] <= 1.0)) {
      return InvalidField(fmt::format("scales[{}]", i), scales[i], "must be in (0, 1]");
    }
    if (i > 0 && !(scales[i] < scales[i - 1])) {
      return InvalidField(fmt::format("scales[{}]", i), scales[i], "must be smaller than the scale before it");
    }
  }
  if (downscale_quality > upscale_quality) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("adaptive coding: downscale_quality = {} must not exceed upscale_quality = {}",
                             downscale_quality, upscale_quality));
  }
  PRESIGHT_TRY(CheckPositive("initial_bit_rate_bps", initial_bit_rate_bps));
  PRESIGHT_TRY(CheckPositive("min_bit_rate_bps", min_bit_rate_bps));
  PRESIGHT_TRY(CheckPositive("max_bit_rate_bps", max_bit_rate_bps));
  if (min_bit_rate_bps > max_bit_rate_bps) {
    return InvalidField("min_bit_rate_bps", min_bit_rate_bps, "must not exceed max_bit_rate_bps");
  }
  if (!(std::isfinite(rate_growth_per_s) && rate_growth_per_s >= 1.0)) {
    return InvalidField("rate_growth_per_s", rate_growth_per_s, "must be finite and at least 1");
  }
  PRESIGHT_TRY(CheckPositive("capacity_window_s", capacity_window_s));
  if (!(loss_backoff > 0.0 && loss_backoff <= 1.0))
    return InvalidField("loss_backoff", loss_backoff, "must be in (0, 1]");
  PRESIGHT_TRY(CheckPositive("loss_timeout_s", loss_timeout_s));
  PRESIGHT_TRY(CheckPositive("skip_queue_fraction", skip_queue_fraction));
  PRESIGHT_TRY(CheckPositive("initial_frame_interval_s", initial_frame_interval_s));
  PRESIGHT_TRY(CheckPositive("initial_bytes_per_frame", initial_bytes_per_frame));
  return OkStatus();
}

AdaptiveImageCoder::AdaptiveImageCoder(AdaptiveCodingConfig config)
    : config_(std::move(config)),
      rate_bps_(std::clamp(config_.initial_bit_rate_bps, config_.min_bit_rate_bps, config_.max_bit_rate_bps)),
      frame_interval_s_(config_.initial_frame_interval_s),
      bytes_at_max_quality_(config_.scales.size()) {
  PRESIGHT_CHECK(config_.Validate().ok());
}

Result<AdaptiveImageCoder> AdaptiveImageCoder::Create(AdaptiveCodingConfig config) {
  PRESIGHT_TRY(config.Validate());
  return AdaptiveImageCoder(std::move(config));
}

double AdaptiveImageCoder::PredictedBytes(int quality, int scale_index) const {
  const double relative = RelativeJpegSize(quality) / RelativeJpegSize(config_.max_quality);
  const auto& known = bytes_at_max_quality_[static_cast<std::size_t>(scale_index)];
  if (known) return *known * relative;
  // Not sent at this scale yet: from the nearest scale that was, with bytes ~ scale^1.5 (smaller
  // images keep more detail per pixel than their pixel count says).
  const double scale = config_.scales[static_cast<std::size_t>(scale_index)];
  std::optional<std::size_t> nearest;
  for (std::size_t i = 0; i < bytes_at_max_quality_.size(); ++i) {
    if (!bytes_at_max_quality_[i]) continue;
    const auto distance = [&](std::size_t j) { return std::abs(std::log(config_.scales[j] / scale)); };
    if (!nearest || distance(i) < distance(*nearest)) nearest = i;
  }
  const double reference_bytes =
      nearest ? *bytes_at_max_quality_[*nearest]
              : config_.initial_bytes_per_frame * RelativeJpegSize(config_.max_quality) / RelativeJpegSize(85);
  const double reference_scale = nearest ? config_.scales[*nearest] : 1.0;
  return reference_bytes * std::pow(scale / reference_scale, 1.5) * relative;
}

std::optional<double> AdaptiveImageCoder::Capacity() const {
  std::optional<double> lowest;
  for (const CapacitySample& s : capacity_samples_) {
    if (s.bits_per_s && (!lowest || *s.bits_per_s < *lowest)) lowest = s.bits_per_s;
  }
  return lowest;
}

double AdaptiveImageCoder::PredictedQueueingDelay(double now) const {
  const std::optional<double> capacity = Capacity();
  if (!capacity || !last_link_free_) return 0.0;
  // The images sent since the last receipted one, through a first-in-first-out link of that rate.
  double link_free = *last_link_free_;
  for (const Sent& s : in_flight_) link_free = std::max(link_free, s.time) + 8.0 * s.bytes / *capacity;
  return std::max(0.0, link_free - now);
}

void AdaptiveImageCoder::DeclareLost(std::size_t count, double now) {
  if (count == 0) return;
  counts_.images_lost += count;
  for (std::size_t i = 0; i < count; ++i) in_flight_.pop_front();
  // At most one back-off per round trip: the losses of one congestion episode come together.
  const double round_trip = propagation_delay_s_ ? 2.0 * *propagation_delay_s_ + config_.queue_delay_bound_s : 1.0;
  if (now - last_loss_backoff_ >= round_trip) {
    rate_bps_ = std::max(config_.min_bit_rate_bps, rate_bps_ * config_.loss_backoff);
    last_loss_backoff_ = now;
    last_rate_update_ = now;
    rate_updated_ = true;
  }
}

void AdaptiveImageCoder::RaiseRateTowards(double target, double now) {
  target = std::clamp(target, config_.min_bit_rate_bps, config_.max_bit_rate_bps);
  if (target <= rate_bps_) {
    rate_bps_ = target;
  } else {
    const double dt = rate_updated_ ? std::max(0.0, now - last_rate_update_) : 0.0;
    rate_bps_ = std::min(target, rate_bps_ * std::pow(config_.rate_growth_per_s, dt));
  }
  last_rate_update_ = now;
  rate_updated_ = true;
}

CodingChoice AdaptiveImageCoder::Choose(SiteTime now) {
  const double t = Seconds(now);
  if (last_choose_) {
    const double dt = std::clamp(t - *last_choose_, 1e-3, 1.0);
    frame_interval_s_ = 0.8 * frame_interval_s_ + 0.2 * dt;
  }
  last_choose_ = t;

  // Images whose receipt is long overdue were lost.
  if (propagation_delay_s_) {
    std::size_t overdue = 0;
    while (overdue < in_flight_.size() &&
           in_flight_[overdue].time + *propagation_delay_s_ + config_.loss_timeout_s < t) {
      ++overdue;
    }
    DeclareLost(overdue, t);
  }

  const double budget = rate_bps_ * frame_interval_s_ / 8.0;
  const int scale_count = static_cast<int>(config_.scales.size());
  const auto best_quality = [&](int scale_index) -> std::optional<int> {
    for (int q = config_.max_quality; q > config_.min_quality - config_.quality_step; q -= config_.quality_step) {
      const int quality = std::max(q, config_.min_quality);
      if (PredictedBytes(quality, scale_index) <= budget) return quality;
    }
    return std::nullopt;
  };
  CodingChoice choice;
  bool chosen = false;
  for (int i = 0; i < scale_count && !chosen; ++i) {
    const int needed = i < scale_index_ ? config_.upscale_quality : config_.downscale_quality;
    const std::optional<int> quality = best_quality(i);
    if (quality && *quality >= needed) {
      choice.scale_index = i;
      choice.quality = *quality;
      chosen = true;
    }
  }
  if (!chosen) {
    choice.scale_index = scale_count - 1;
    choice.quality = best_quality(scale_count - 1).value_or(config_.min_quality);
  }
  scale_index_ = choice.scale_index;
  choice.scale = config_.scales[static_cast<std::size_t>(choice.scale_index)];

  if (PredictedQueueingDelay(t) > config_.skip_queue_fraction * config_.queue_delay_bound_s) {
    choice.send = false;
    ++counts_.images_skipped;
  }
  return choice;
}

void AdaptiveImageCoder::OnSent(SiteTime image_time, uint32_t bytes, const CodingChoice& choice) {
  ++counts_.images_sent;
  in_flight_.push_back({Seconds(image_time), bytes});
  const int scale_index = std::clamp(choice.scale_index, 0, static_cast<int>(config_.scales.size()) - 1);
  const double at_max_quality =
      static_cast<double>(bytes) * RelativeJpegSize(config_.max_quality) / RelativeJpegSize(choice.quality);
  auto& model = bytes_at_max_quality_[static_cast<std::size_t>(scale_index)];
  model = model ? 0.5 * *model + 0.5 * at_max_quality : at_max_quality;
}

Result<bool> AdaptiveImageCoder::OnReceipt(const ImageReceiptMessage& receipt) {
  PRESIGHT_TRY(Validate(receipt));
  const double image_time = Seconds(receipt.image_time);
  const double received = Seconds(receipt.received_time);
  std::size_t index = 0;
  while (index < in_flight_.size() && in_flight_[index].time != image_time) ++index;
  if (index == in_flight_.size()) return false;
  // The images sent before it that have no receipt were lost (the link keeps their order).
  DeclareLost(index, received);
  const Sent sent = in_flight_.front();
  in_flight_.pop_front();
  ++counts_.images_receipted;

  const double latency = received - image_time;
  propagation_delay_s_ = propagation_delay_s_ ? std::min(*propagation_delay_s_, latency) : latency;
  const double link_free = received - *propagation_delay_s_;
  const double start = last_link_free_ ? std::max(image_time, *last_link_free_) : image_time;
  const double transmit = link_free - start;
  CapacitySample sample;
  sample.received = received;
  if (transmit > kMinMeasurableTransmitS) sample.bits_per_s = 8.0 * sent.bytes / transmit;
  capacity_samples_.push_back(sample);
  while (!capacity_samples_.empty() && capacity_samples_.front().received < received - config_.capacity_window_s) {
    capacity_samples_.pop_front();
  }
  last_link_free_ = last_link_free_ ? std::max(*last_link_free_, link_free) : link_free;
  last_queueing_delay_s_ = latency - *propagation_delay_s_;

  const std::optional<double> capacity = Capacity();
  RaiseRateTowards(capacity ? config_.margin * *capacity : config_.max_bit_rate_bps, received);
  return true;
}

AdaptiveCodingEstimate AdaptiveImageCoder::Estimate(SiteTime now) const {
  AdaptiveCodingEstimate estimate = counts_;
  estimate.bit_rate_bps = rate_bps_;
  estimate.capacity_bps = Capacity();
  estimate.propagation_delay_s = propagation_delay_s_;
  estimate.last_queueing_delay_s = last_queueing_delay_s_;
  estimate.predicted_queueing_delay_s = PredictedQueueingDelay(Seconds(now));
  return estimate;
}

Result<ScaledImage> ScaleImageAndCamera(const Image& image, const CameraModel& camera, double scale) {
  if (!std::isfinite(scale) || scale <= 0.0) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("scaling an image: scale {} must be positive and finite", FormatShortest(scale)));
  }
  if (image.empty()) return Error(ErrorCode::kInvalidArgument, "scaling an image: the image is empty");
  if (image.width() != camera.width || image.height() != camera.height) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("scaling an image: the image is {} but its camera model is {}",
                             SizeText(image.width(), image.height()), SizeText(camera.width, camera.height)));
  }
  if (scale == 1.0) return ScaledImage{image, camera};
  const double width = std::nearbyint(image.width() * scale);
  const double height = std::nearbyint(image.height() * scale);
  if (!(width >= 1.0 && height >= 1.0 && width <= 1e9 && height <= 1e9)) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("scaling an image: {} by {} gives {} x {} pixels", SizeText(image.width(), image.height()),
                             FormatShortest(scale), FormatShortest(width), FormatShortest(height)));
  }
  const cv::Size size(static_cast<int>(width), static_cast<int>(height));
  const double sx = size.width / static_cast<double>(image.width());
  const double sy = size.height / static_cast<double>(image.height());
  PRESIGHT_ASSIGN_OR_RETURN(CameraModel scaled_camera, camera.Scaled(sx, sy));
  cv::Mat resized;
  cv::resize(image.mat(), resized, size, 0.0, 0.0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return ScaledImage{Image(std::move(resized)), std::move(scaled_camera)};
}

}  // namespace presight::transport
