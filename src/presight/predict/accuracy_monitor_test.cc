#include "presight/predict/accuracy_monitor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

namespace presight::predict {
namespace {

// A 64x48 grey-ramp colour image; the left half shows part 1, the right half part 2.
struct Pair {
  Image prediction{64, 48, PixelFormat::kRgb8};
  Image real{64, 48, PixelFormat::kRgb8};
  Image parts{64, 48, PixelFormat::kLabel32};
};

Pair MakePair(int offset_part_1, int offset_part_2) {
  Pair p;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const int value = 60 + x + y;
      const int offset = x < 32 ? offset_part_1 : offset_part_2;
      p.prediction.mat().at<cv::Vec3b>(y, x) = cv::Vec3b(value, value / 2, 255 - value);
      p.real.mat().at<cv::Vec3b>(y, x) = cv::Vec3b(value + offset, value / 2 + offset, 255 - value + offset);
      p.parts.mat().at<int32_t>(y, x) = x < 32 ? 1 : 2;
    }
  }
  return p;
}

TEST(AccuracyMonitorTest, ReportsTheKnownPsnrOfASyntheticPair) {
  AccuracyMonitor monitor;
  const Pair p = MakePair(10, 10);  // every channel of every pixel off by 10: MSE = 100
  auto report = monitor.Observe(1.5, p.prediction, p.real, p.parts);
  ASSERT_TRUE(report.ok()) << report.error().message();
  EXPECT_NEAR(report->psnr_db, 10.0 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
  EXPECT_EQ(report->time, 1.5);
  EXPECT_EQ(report->valid_pixels, 64 * 48);
  ASSERT_EQ(report->surfaces.size(), 2u);
  EXPECT_EQ(report->surfaces[0].part_id, 1);
  EXPECT_NEAR(report->surfaces[0].mean_absolute_error, 10.0, 1e-12);
  EXPECT_GT(report->ssim, 0.5);
  EXPECT_LT(report->ssim, 1.0);
}

TEST(AccuracyMonitorTest, IdenticalImagesScoreInfinitePsnrAndSsimOne) {
  AccuracyMonitor monitor;
  const Pair p = MakePair(0, 0);
  auto report = monitor.Observe(0.0, p.prediction, p.real, p.parts);
  ASSERT_TRUE(report.ok());
  EXPECT_TRUE(std::isinf(report->psnr_db));
  EXPECT_NEAR(report->ssim, 1.0, 1e-9);
}

TEST(AccuracyMonitorTest, FlagsASurfaceWhoseResidualStaysHighAndClearsIt) {
  AccuracyMonitorOptions options;
  options.changed_threshold = 20.0;
  options.changed_after = 3;
  AccuracyMonitor monitor(options);
  const Pair changed = MakePair(0, 60);  // part 2 differs by 60 grey levels
  for (int i = 0; i < 2; ++i) {
    auto r = monitor.Observe(i, changed.prediction, changed.real, changed.parts);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->newly_changed.empty());
  }
  auto third = monitor.Observe(2, changed.prediction, changed.real, changed.parts);
  ASSERT_TRUE(third.ok());
  ASSERT_EQ(third->newly_changed, std::vector<int>{2});
  EXPECT_EQ(third->changed, std::vector<int>{2});
  EXPECT_TRUE(monitor.IsChanged(2));
  EXPECT_FALSE(monitor.IsChanged(1));

  // One matching observation is not enough to clear the flag; three are.
  const Pair matching = MakePair(0, 0);
  for (int i = 0; i < 2; ++i)
    ASSERT_TRUE(monitor.Observe(3 + i, matching.prediction, matching.real, matching.parts).ok());
  EXPECT_TRUE(monitor.IsChanged(2));
  ASSERT_TRUE(monitor.Observe(5, matching.prediction, matching.real, matching.parts).ok());
  EXPECT_FALSE(monitor.IsChanged(2));
  EXPECT_EQ(monitor.history().size(), 6u);
}

TEST(AccuracyMonitorTest, SurfacesSeenByTooFewPixelsAreNotJudged) {
  AccuracyMonitorOptions options;
  options.changed_after = 1;
  options.min_pixels = 64 * 48;  // more than either half
  AccuracyMonitor monitor(options);
  const Pair changed = MakePair(90, 90);
  auto r = monitor.Observe(0, changed.prediction, changed.real, changed.parts);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->changed.empty());
}

TEST(AccuracyMonitorTest, MaskedPixelsDoNotCount) {
  AccuracyMonitor monitor;
  Pair p = MakePair(0, 80);
  Mask left_only(64, 48, false);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 32; ++x) left_only.mat().at<uint8_t>(y, x) = 255;
  auto r = monitor.Observe(0, p.prediction, p.real, p.parts, &left_only);
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_TRUE(std::isinf(r->psnr_db));
  EXPECT_EQ(r->valid_pixels, 32 * 48);
  ASSERT_EQ(r->surfaces.size(), 1u);
  EXPECT_EQ(r->surfaces[0].part_id, 1);
}

TEST(AccuracyMonitorTest, MismatchedInputIsRefusedAndLeavesTheHistoryAlone) {
  AccuracyMonitor monitor;
  const Pair p = MakePair(0, 0);
  Image small(32, 24, PixelFormat::kLabel32);
  auto r = monitor.Observe(0, p.prediction, p.real, small);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message().find("part ids"), std::string::npos);
  Image grey(64, 48, PixelFormat::kGrey8);
  EXPECT_FALSE(monitor.Observe(0, grey, p.real, p.parts).ok());
  EXPECT_TRUE(monitor.history().empty());
}

}  // namespace
}  // namespace presight::predict
