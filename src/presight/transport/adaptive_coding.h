// Bandwidth-adaptive image coding: the site chooses, for every camera image, a JPEG quality and a
// resolution scale so that the image stream fits the link and image latency stays bounded.
//
// The operator answers every image it receives with an ImageReceiptMessage (image_time, received_time
// on the site clock, bytes). The site tells the controller what it sent (OnSent) and what came back
// (OnReceipt), and asks it before coding the next image (Choose). From these it estimates
//
//   propagation delay  d = the lowest latency (received_time - image_time) seen so far
//   queueing delay     q = latency - d of each received image
//   link capacity      C from the time each image occupied the link. The link is first in, first out:
//                      image i started on the wire at max(sent_i, link_free_{i-1}) with
//                      link_free = received_time - d, and took tx_i = received_i - d - start_i, so
//                      C = 8 bytes_i / tx_i. An image that queued behind the one before gives C
//                      exactly (tx_i = received_i - received_{i-1}); an image that found the link
//                      idle gives an upper bound. C is the lowest sample of the last
//                      capacity_window_s of receipts.
//
// and sets the coded bit rate to margin x C (dropping at once; rising at most by rate_growth_per_s per
// second, so quality recovers within seconds when bandwidth returns). An image missing when a later one
// is receipted (or older than loss_timeout_s) was lost: the rate drops to loss_backoff x its value, at
// most once per round trip. The next image's byte budget is rate x the frame interval; a per-scale
// model of JPEG size against quality, learned from the sizes actually sent, picks the largest scale at
// which a quality of at least downscale_quality fits (upscale_quality to go back up a scale), then the
// highest quality that fits.
//
// Queue bound: the controller also replays the images sent since the last receipt through a model of
// the link (rate C, from where the last receipted image left it). When the next image would queue for
// more than skip_queue_fraction x queue_delay_bound_s it is not sent (Choice::send false): the backlog
// drains instead of growing, so that after a drop in bandwidth every delivered image's latency returns
// under d + queue_delay_bound_s + its own transmission time once the images sent before the site
// learnt of the drop have left the link.
//
// Deterministic: no clock is read; every time is passed in (site time, seconds as SiteTime).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/image/image.h"
#include "presight/transport/messages.h"
#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::transport {

struct AdaptiveCodingConfig {
  double queue_delay_bound_s = 0.2;  // the queueing delay to stay under [s]
  double margin = 0.8;               // the coded rate is at most margin x the estimated capacity
  int min_quality = 20;              // JPEG quality range
  int max_quality = 85;
  int quality_step = 5;                        // qualities tried: max_quality, max_quality - step, ...
  std::vector<double> scales{1.0, 0.5, 0.25};  // resolution scales, largest first
  int downscale_quality = 40;                  // below this quality at a scale, use the next smaller scale
  int upscale_quality = 55;                    // quality needed at a larger scale to go back up to it
  double initial_bit_rate_bps = 4e6;           // before any receipt [bit/s]
  double min_bit_rate_bps = 50e3;
  double max_bit_rate_bps = 100e6;
  double rate_growth_per_s = 2.0;          // the rate rises at most by this factor per second
  double capacity_window_s = 0.5;          // receipts whose capacity samples count [s]
  double loss_backoff = 0.7;               // rate factor on a lost image
  double loss_timeout_s = 3.0;             // an image with no receipt for this long after d is lost [s]
  double skip_queue_fraction = 0.5;        // skip an image that would queue longer than this x the bound
  double initial_frame_interval_s = 0.1;   // until Choose has been called twice [s]
  double initial_bytes_per_frame = 40000;  // the size model's guess for max_quality at scale 1 [bytes]

  // Checks ranges: positive finite times and rates, 0 < margin <= 1, 1 <= min_quality <= max_quality
  // <= 100, quality_step >= 1, scales in (0, 1] and decreasing, downscale <= upscale quality, growth
  // >= 1, 0 < loss_backoff <= 1, 0 < skip_queue_fraction. The error names the field and value.
  Status Validate() const;
};

// How to code the next image.
struct CodingChoice {
  bool send = true;     // false: skip this image (the link's backlog would exceed the bound)
  int quality = 85;     // JPEG quality 1..100
  double scale = 1.0;   // resolution scale (one of AdaptiveCodingConfig::scales)
  int scale_index = 0;  // its index in AdaptiveCodingConfig::scales
};

// What the controller believes, for logs and tests.
struct AdaptiveCodingEstimate {
  double bit_rate_bps = 0.0;                  // the coded rate it aims at
  std::optional<double> capacity_bps;         // the link capacity (nullopt: not limiting so far)
  std::optional<double> propagation_delay_s;  // d (nullopt: no receipt yet)
  double last_queueing_delay_s = 0.0;         // q of the last receipted image
  double predicted_queueing_delay_s = 0.0;    // what the next image would wait, by the link model
  uint64_t images_sent = 0;
  uint64_t images_receipted = 0;
  uint64_t images_lost = 0;
  uint64_t images_skipped = 0;
};

class AdaptiveImageCoder {
 public:
  // Precondition: config.Validate() succeeds (use Create for outside configuration).
  explicit AdaptiveImageCoder(AdaptiveCodingConfig config);
  static Result<AdaptiveImageCoder> Create(AdaptiveCodingConfig config);

  // The coding of the image taken now (`now`, non-decreasing over calls). A choice with send false
  // counts the image as skipped; otherwise call OnSent with what was sent.
  CodingChoice Choose(SiteTime now);
  // The image taken at `image_time` was sent with `bytes` coded as `choice` says.
  void OnSent(SiteTime image_time, uint32_t bytes, const CodingChoice& choice);
  // A receipt from the operator. Receipts of images not sent (or already receipted or declared lost)
  // are ignored: false. Error kInvalidArgument for a receipt that fails Validate.
  Result<bool> OnReceipt(const ImageReceiptMessage& receipt);

  const AdaptiveCodingConfig& config() const { return config_; }
  // The estimate as of `now` (the predicted queueing delay depends on it).
  AdaptiveCodingEstimate Estimate(SiteTime now) const;

 private:
  struct Sent {
    double time = 0.0;  // [s], site time
    uint32_t bytes = 0;
  };
  struct CapacitySample {
    double received = 0.0;             // [s]
    std::optional<double> bits_per_s;  // nullopt: the image found the link idle and took no measurable time
  };

  // Predicted bytes of an image at `quality` and scale `scale_index`.
  double PredictedBytes(int quality, int scale_index) const;
  double PredictedQueueingDelay(double now) const;
  void DeclareLost(std::size_t count, double now);
  void RaiseRateTowards(double target, double now);
  std::optional<double> Capacity() const;

  AdaptiveCodingConfig config_;
  double rate_bps_;
  double last_rate_update_ = 0.0;
  bool rate_updated_ = false;
  double last_loss_backoff_ = -1e300;
  std::optional<double> last_choose_;
  double frame_interval_s_;
  int scale_index_ = 0;
  // Bytes of an image at max_quality, per scale, learned from what was sent (nullopt: not seen).
  std::vector<std::optional<double>> bytes_at_max_quality_;
  std::deque<Sent> in_flight_;  // sent, not yet receipted or lost, in send order
  std::optional<double> propagation_delay_s_;
  std::optional<double> last_link_free_;  // when the last receipted image left the link [s]
  std::deque<CapacitySample> capacity_samples_;
  double last_queueing_delay_s_ = 0.0;
  AdaptiveCodingEstimate counts_;
};

// JPEG size at `quality` relative to quality 85 for typical camera images (a fixed curve, learned
// once from textured 640x480 images; the controller scales it by the sizes it sees).
double RelativeJpegSize(int quality);

// An image and the camera model of it, resampled by `scale` (cv::resize with area averaging when
// shrinking, bilinear when enlarging) to round(width scale) x round(height scale) pixels; the model is
// camera.Scaled with the exact factors of the new size, so projections onto the new image match
// (geometry/camera_model.h). `scale` 1 returns both unchanged (pixels shared). Errors
// (kInvalidArgument): a scale that is not positive and finite, an empty image, an image whose size is
// not the camera's, or a size below one pixel.
struct ScaledImage {
  Image image;
  CameraModel camera;
};
Result<ScaledImage> ScaleImageAndCamera(const Image& image, const CameraModel& camera, double scale);

}  // namespace presight::transport
