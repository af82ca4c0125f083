#include "presight/transport/adaptive_coding.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "presight/image/test_pattern.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/link_emulator.h"

namespace presight::transport {
namespace {

constexpr double kDelayS = 0.5;
constexpr double kBoundS = 0.2;
constexpr double kFrameIntervalS = 0.1;  // 10 Hz
constexpr double kHighBandwidth = 20e6;
constexpr double kLowBandwidth = 1e6;
constexpr double kDropAtS = 5.0;
constexpr double kSettleS = 2.0;

// The camera-like test picture: JPEG sizes behave as for a real work-cell image.
Image MakeTexturedImage() {
  return CameraTestPattern();
}

CameraModel MakeCamera() {
  CameraModel camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 520.0;
  camera.cx = 319.5;
  camera.cy = 239.5;
  return camera;
}

// JPEG sizes of the picture at (quality, scale index), coded once each with the real encoder.
class Coder {
 public:
  explicit Coder(const AdaptiveCodingConfig& config) : image_(MakeTexturedImage()), scales_(config.scales) {}
  uint32_t Bytes(int quality, int scale_index) {
    const auto key = std::make_pair(quality, scale_index);
    auto it = bytes_.find(key);
    if (it != bytes_.end()) return it->second;
    auto scaled = ScaleImageAndCamera(image_, MakeCamera(), scales_[static_cast<std::size_t>(scale_index)]);
    EXPECT_TRUE(scaled.ok());
    auto message = ToJpegMessage(scaled->image, Header{}, quality);
    EXPECT_TRUE(message.ok());
    const auto bytes = static_cast<uint32_t>(message->data.size());
    bytes_.emplace(key, bytes);
    return bytes;
  }

 private:
  Image image_;
  std::vector<double> scales_;
  std::map<std::pair<int, int>, uint32_t> bytes_;
};

struct Delivered {
  double image_time = 0.0;
  double latency = 0.0;
  uint32_t bytes = 0;
  int quality = 0;
  double scale = 0.0;
};

struct RunResult {
  std::vector<Delivered> delivered;
  int images = 0;
  int sent = 0;
};

struct Payload {
  double image_time = 0.0;
  uint32_t bytes = 0;
  int quality = 0;
  double scale = 0.0;
};

// Images at 10 Hz from the site over a link of 0.5 s one-way delay whose rate follows `changes`
// (from 20 Mbit/s); receipts come back over an unlimited link of the same delay. With `adaptive` the
// controller codes each image, otherwise quality 85 at full size.
RunResult RunSession(bool adaptive, std::vector<BandwidthChange> changes, double end_s) {
  AdaptiveCodingConfig config;
  config.queue_delay_bound_s = kBoundS;
  AdaptiveImageCoder controller(config);
  Coder coder(config);
  LinkConfig forward_config;
  forward_config.delay_s = kDelayS;
  forward_config.bandwidth_bps = kHighBandwidth;
  forward_config.bandwidth_changes = std::move(changes);
  forward_config.queue_limit_bytes = 100000;  // the bottleneck's buffer: 40 ms at 20 Mbit/s, 0.8 s at 1 Mbit/s
  DelayLine<Payload> forward(forward_config);
  LinkConfig reverse_config;
  reverse_config.delay_s = kDelayS;
  DelayLine<ImageReceiptMessage> reverse(reverse_config);

  RunResult result;
  const auto operator_receives = [&](double until) {
    for (const auto& [arrival, payload] : forward.Receive(until)) {
      result.delivered.push_back(
          {payload.image_time, arrival - payload.image_time, payload.bytes, payload.quality, payload.scale});
      const ImageReceiptMessage receipt{SiteTimeFromSeconds(payload.image_time), SiteTimeFromSeconds(arrival),
                                        payload.bytes};
      reverse.Send(arrival, receipt, 24);
    }
  };
  const int frames = static_cast<int>(std::lround(end_s / kFrameIntervalS));
  for (int k = 0; k < frames; ++k) {
    const double t = k * kFrameIntervalS;
    operator_receives(t);
    for (const auto& [arrival, receipt] : reverse.Receive(t)) {
      EXPECT_TRUE(controller.OnReceipt(receipt).ok());
    }
    ++result.images;
    CodingChoice choice;
    if (adaptive) choice = controller.Choose(SiteTimeFromSeconds(t));
    if (!choice.send) continue;
    const uint32_t bytes = coder.Bytes(choice.quality, choice.scale_index);
    forward.Send(t, Payload{t, bytes, choice.quality, choice.scale}, bytes);
    if (adaptive) controller.OnSent(SiteTimeFromSeconds(t), bytes, choice);
    ++result.sent;
  }
  operator_receives(end_s + 100.0);
  return result;
}

// The latency bound of the issue: propagation delay + queueing bound + the image's own transmission.
double Bound(const Delivered& d, double bandwidth_bps) {
  return kDelayS + kBoundS + 8.0 * d.bytes / bandwidth_bps + 1e-9;
}

TEST(AdaptiveCodingTest, ImageLatencyStaysBoundedWhenTheLinkDropsTo1Mbit) {
  const RunResult run = RunSession(/*adaptive=*/true, {{kDropAtS, kLowBandwidth}}, 12.0);
  int after_settling = 0;
  double bytes_after_settling = 0.0;
  for (const Delivered& d : run.delivered) {
    SCOPED_TRACE("image taken at " + std::to_string(d.image_time) + " s, " + std::to_string(d.bytes) + " bytes");
    if (d.image_time >= 1.0 && d.image_time < kDropAtS) {
      EXPECT_LE(d.latency, Bound(d, kHighBandwidth));
      EXPECT_EQ(d.scale, 1.0);  // 20 Mbit/s carries full-size images at full quality
      EXPECT_EQ(d.quality, 85);
    }
    if (d.image_time >= kDropAtS + kSettleS) {
      EXPECT_LE(d.latency, Bound(d, kLowBandwidth));
      ++after_settling;
      bytes_after_settling += d.bytes;
    }
  }
  // Images keep coming (at least half the frames of the last 5 s), smaller, within the link's rate.
  EXPECT_GE(after_settling, 25);
  EXPECT_LE(8.0 * bytes_after_settling / 5.0, kLowBandwidth);
}

TEST(AdaptiveCodingTest, FixedCodingBuildsLatencyOrLosesImagesOnTheSameLink) {
  const RunResult run = RunSession(/*adaptive=*/false, {{kDropAtS, kLowBandwidth}}, 12.0);
  double worst_excess = 0.0;
  int after_settling = 0;
  for (const Delivered& d : run.delivered) {
    if (d.image_time < kDropAtS + kSettleS) continue;
    ++after_settling;
    worst_excess = std::max(worst_excess, d.latency - Bound(d, kLowBandwidth));
  }
  // Quality 85 at full size is about 3 Mbit/s: the buffer fills, images wait behind each other and
  // most are dropped.
  EXPECT_GT(worst_excess, 0.2);
  EXPECT_LT(after_settling, 25);
}

TEST(AdaptiveCodingTest, QualityRecoversWhenBandwidthReturns) {
  const RunResult run = RunSession(/*adaptive=*/true, {{kDropAtS, kLowBandwidth}, {10.0, kHighBandwidth}}, 16.0);
  bool reduced = false;
  for (const Delivered& d : run.delivered) {
    if (d.image_time >= 7.0 && d.image_time < 10.0) reduced = reduced || d.scale < 1.0 || d.quality < 60;
    if (d.image_time >= 13.0) {
      SCOPED_TRACE("image taken at " + std::to_string(d.image_time) + " s");
      EXPECT_EQ(d.scale, 1.0);
      EXPECT_EQ(d.quality, 85);
      EXPECT_LE(d.latency, Bound(d, kHighBandwidth));
    }
  }
  EXPECT_TRUE(reduced);
  // Nothing skipped once the link is fast again.
  const int late = static_cast<int>(std::count_if(run.delivered.begin(), run.delivered.end(),
                                                  [](const Delivered& d) { return d.image_time >= 13.0; }));
  EXPECT_EQ(late, 30);
}

TEST(AdaptiveCodingTest, CapacityFromImagesThatQueueBehindEachOther) {
  AdaptiveImageCoder controller{AdaptiveCodingConfig{}};
  // Two 50 kB images sent 1 ms apart over a 2 Mbit/s link of 0.3 s delay: the second queues behind
  // the first and arrives 0.2 s after it (its own transmission).
  const CodingChoice choice = controller.Choose(SiteTimeFromSeconds(0.0));
  controller.OnSent(SiteTimeFromSeconds(0.0), 50000, choice);
  controller.OnSent(SiteTimeFromSeconds(0.001), 50000, choice);
  ASSERT_TRUE(controller.OnReceipt({SiteTimeFromSeconds(0.0), SiteTimeFromSeconds(0.5), 50000}).value());
  ASSERT_TRUE(controller.OnReceipt({SiteTimeFromSeconds(0.001), SiteTimeFromSeconds(0.7), 50000}).value());
  const AdaptiveCodingEstimate estimate = controller.Estimate(SiteTimeFromSeconds(0.7));
  ASSERT_TRUE(estimate.capacity_bps.has_value());
  // 8 x 50000 bits in 0.199 s: the 1 ms is counted as transmission, as the lowest latency so far
  // (0.5 s) includes the first image's own 0.2 s.
  EXPECT_NEAR(*estimate.capacity_bps, 8.0 * 50000 / 0.199, 1.0);
  EXPECT_NEAR(*estimate.propagation_delay_s, 0.5, 1e-9);  // the lowest latency, transmission included
  EXPECT_NEAR(estimate.last_queueing_delay_s, 0.199, 1e-9);
  EXPECT_LE(estimate.bit_rate_bps, 0.8 * *estimate.capacity_bps + 1.0);
  // A receipt of an image never sent, or one already receipted, changes nothing.
  EXPECT_FALSE(controller.OnReceipt({SiteTimeFromSeconds(3.0), SiteTimeFromSeconds(3.5), 10}).value());
  EXPECT_FALSE(controller.OnReceipt({SiteTimeFromSeconds(0.0), SiteTimeFromSeconds(0.5), 50000}).value());
  // A receipt from before its image is refused.
  EXPECT_FALSE(controller.OnReceipt({SiteTimeFromSeconds(5.0), SiteTimeFromSeconds(4.0), 10}).ok());
}

TEST(AdaptiveCodingTest, ImagesWithoutReceiptCountAsLostAndLowerTheRate) {
  AdaptiveImageCoder controller{AdaptiveCodingConfig{}};
  const double rate_before = controller.Estimate(SiteTimeFromSeconds(0.0)).bit_rate_bps;
  const CodingChoice choice = controller.Choose(SiteTimeFromSeconds(0.0));
  for (int i = 0; i < 4; ++i) controller.OnSent(SiteTimeFromSeconds(0.1 * i), 1000, choice);
  // Only the last image arrives: the three before it were lost.
  ASSERT_TRUE(controller.OnReceipt({SiteTimeFromSeconds(0.3), SiteTimeFromSeconds(0.8), 1000}).value());
  const AdaptiveCodingEstimate estimate = controller.Estimate(SiteTimeFromSeconds(0.8));
  EXPECT_EQ(estimate.images_lost, 3u);
  EXPECT_EQ(estimate.images_receipted, 1u);
  EXPECT_LT(estimate.bit_rate_bps, rate_before);
  // An image whose receipt never comes is lost after the timeout.
  controller.OnSent(SiteTimeFromSeconds(1.0), 1000, choice);
  (void)controller.Choose(SiteTimeFromSeconds(1.0 + 0.5 + 3.0 + 0.1));
  EXPECT_EQ(controller.Estimate(SiteTimeFromSeconds(5.0)).images_lost, 4u);
}

TEST(AdaptiveCodingTest, ConfigValidationNamesTheField) {
  AdaptiveCodingConfig config;
  config.margin = 1.5;
  auto bad_margin = AdaptiveImageCoder::Create(config);
  ASSERT_FALSE(bad_margin.ok());
  EXPECT_NE(bad_margin.error().message().find("margin"), std::string::npos);
  config = AdaptiveCodingConfig{};
  config.scales = {1.0, 0.5, 0.75};
  auto bad_scales = AdaptiveImageCoder::Create(config);
  ASSERT_FALSE(bad_scales.ok());
  EXPECT_NE(bad_scales.error().message().find("scales[2]"), std::string::npos);
  EXPECT_TRUE(AdaptiveImageCoder::Create(AdaptiveCodingConfig{}).ok());
}

TEST(ScaleImageAndCameraTest, ProjectionsLandOnTheSameScenePoint) {
  const Image image = MakeTexturedImage();
  const CameraModel camera = MakeCamera();
  auto half = ScaleImageAndCamera(image, camera, 0.5);
  ASSERT_TRUE(half.ok()) << half.error().message();
  EXPECT_EQ(half->image.width(), 320);
  EXPECT_EQ(half->image.height(), 240);
  EXPECT_EQ(half->camera.width, 320);
  EXPECT_DOUBLE_EQ(half->camera.fx, 260.0);
  EXPECT_DOUBLE_EQ(half->camera.cx, 159.5);  // the centre of the image stays the centre
  // A 2x2 block of the full image averages into one pixel of the half image.
  const cv::Vec3b a = image.At<cv::Vec3b>(100, 60);
  const cv::Vec3b b = image.At<cv::Vec3b>(101, 60);
  const cv::Vec3b c = image.At<cv::Vec3b>(100, 61);
  const cv::Vec3b d = image.At<cv::Vec3b>(101, 61);
  const cv::Vec3b h = half->image.At<cv::Vec3b>(50, 30);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(h[ch], (a[ch] + b[ch] + c[ch] + d[ch]) / 4.0, 1.0);

  auto same = ScaleImageAndCamera(image, camera, 1.0);
  ASSERT_TRUE(same.ok());
  EXPECT_TRUE(same->image.SharesPixelsWith(image));
  EXPECT_FALSE(ScaleImageAndCamera(image, camera, 0.0).ok());
  EXPECT_FALSE(ScaleImageAndCamera(image, camera, 1e-4).ok());
  CameraModel other = camera;
  other.width = 1280;
  auto mismatch = ScaleImageAndCamera(image, other, 0.5);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.error().message().find("640x480"), std::string::npos) << mismatch.error().message();
}

}  // namespace
}  // namespace presight::transport
