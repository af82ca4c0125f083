#include "presight/transport/messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "presight/image/image_io.h"
#include "presight/image/quality.h"
#include "presight/transport/image_messages.h"

namespace presight::transport {
namespace {

SetpointMessage GoodSetpoint() {
  SetpointMessage setpoint;
  setpoint.sequence_number = 7;
  setpoint.site_time = SiteTimeFromSeconds(12.5);
  setpoint.positions = {0.1, -0.2, 0.3, 0.0, 0.5, -0.6};
  setpoint.velocities = std::vector<double>(6, 0.0);
  setpoint.accelerations = std::vector<double>(6, 0.0);
  return setpoint;
}

Image Gradient(int width, int height) {
  Image image(width, height, PixelFormat::kRgb8);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.At<cv::Vec3b>(x, y) = cv::Vec3b(static_cast<uint8_t>(8 * x), static_cast<uint8_t>(8 * y), 100);
    }
  }
  return image;
}

TEST(RosTimeTest, SplitsSecondsAndNanosecondsAndRoundTrips) {
  const SiteTime t(Duration(1'700'000'123'456'789'000LL));
  auto ros = ToRosTime(t);
  ASSERT_TRUE(ros.ok());
  EXPECT_EQ(ros->sec, 1'700'000'123);
  EXPECT_EQ(ros->nanosec, 456'789'000u);
  auto back = FromRosTime(*ros);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, t);
}

TEST(RosTimeTest, NegativeTimesKeepNanosecondsNonNegative) {
  auto ros = ToRosTime(SiteTime(Duration(-1'500'000'000LL)));
  ASSERT_TRUE(ros.ok());
  EXPECT_EQ(ros->sec, -2);
  EXPECT_EQ(ros->nanosec, 500'000'000u);
  EXPECT_EQ(FromRosTime(*ros)->time_since_epoch().count(), -1'500'000'000LL);
}

TEST(RosTimeTest, RejectsOutOfRange) {
  auto ros = ToRosTime(SiteTime(Duration(std::numeric_limits<int64_t>::max())));
  ASSERT_FALSE(ros.ok());
  EXPECT_EQ(ros.error().code(), ErrorCode::kOutOfRange);
  auto bad = FromRosTime(RosTime{1, 1'000'000'000u});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message().find("nanosec"), std::string::npos);
}

TEST(MessagesTest, SetpointNeedsSixFiniteValuesPerQuantity) {
  EXPECT_TRUE(Validate(GoodSetpoint()).ok());
  SetpointMessage five = GoodSetpoint();
  five.positions.pop_back();
  auto status = Validate(five);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("position has 5 values; it must have 6"), std::string::npos)
      << status.error().message();
  SetpointMessage nan = GoodSetpoint();
  nan.accelerations[3] = std::nan("");
  status = Validate(nan);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("acceleration[3] is nan"), std::string::npos) << status.error().message();
}

TEST(MessagesTest, JointStateArraysAreEmptyOrOnePerName) {
  JointStateMessage state;
  state.names = {"a", "b"};
  state.positions = {1.0, 2.0};
  EXPECT_TRUE(Validate(state).ok());
  state.efforts = {1.0};
  auto status = Validate(state);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("effort has 1 values for 2 joint names"), std::string::npos);
  state.efforts.clear();
  state.velocities = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_FALSE(Validate(state).ok());
}

TEST(MessagesTest, OtherValidations) {
  ImageMessage image{Header{}, 2, 3, "rgb8", false, 9, std::vector<uint8_t>(18)};
  EXPECT_TRUE(Validate(image).ok());
  image.data.pop_back();
  EXPECT_NE(Validate(image).error().message().find("data has 17 bytes"), std::string::npos);
  image.encoding = "yuv422";
  EXPECT_NE(Validate(image).error().message().find("unknown encoding 'yuv422'"), std::string::npos);
  EXPECT_FALSE(Validate(CompressedImageMessage{}).ok());
  PoseStampedMessage pose;
  EXPECT_TRUE(Validate(pose).ok());
  pose.orientation_xyzw = {0.0, 0.0, 0.0, 2.0};
  EXPECT_FALSE(Validate(pose).ok());
  EXPECT_FALSE(Validate(TaskRequestMessage{}).ok());
  EXPECT_FALSE(Validate(TaskStatusMessage{1, static_cast<TaskState>(9), ""}).ok());
  EXPECT_EQ(TaskStateName(TaskState::kRefused), "refused");
  AccuracyMessage accuracy{SiteTime{}, std::numeric_limits<double>::infinity(), 1.0, {}};
  EXPECT_TRUE(Validate(accuracy).ok());
  accuracy.ssim = 1.5;
  EXPECT_FALSE(Validate(accuracy).ok());
  CameraInfoMessage info;
  EXPECT_TRUE(Validate(info).ok());
  info.p[11] = std::nan("");
  EXPECT_NE(Validate(info).error().message().find("p[11]"), std::string::npos);
}

TEST(MessagesTest, ModelUpdatesAndTexturePatchesAreChecked) {
  ModelUpdateMessage update{SiteTime{}, "motor", "table", {0.1, 0.2, 0.3}, {0.0, 0.0, 0.0, 1.0}, 0.002, 0.01, "stripe"};
  EXPECT_TRUE(Validate(update).ok());
  update.orientation_xyzw = {0.0, 0.0, 0.0, 0.5};
  EXPECT_NE(Validate(update).error().message().find("unit quaternion"), std::string::npos);
  update.orientation_xyzw = {0.0, 0.0, 0.0, 1.0};
  update.position_sigma = -1.0;
  EXPECT_NE(Validate(update).error().message().find("standard deviations of 'motor'"), std::string::npos);
  update.position_sigma = 0.0;
  update.parent.clear();
  EXPECT_FALSE(Validate(update).ok());

  TexturePatchMessage patch{SiteTime{}, 7, 0, 0, 16, 16, "jpeg", {1, 2, 3}};
  EXPECT_TRUE(Validate(patch).ok());
  patch.width = 0;
  EXPECT_NE(Validate(patch).error().message().find("at least 1x1"), std::string::npos);
  patch.width = 16;
  patch.format = "bmp";
  EXPECT_NE(Validate(patch).error().message().find("jpeg or png"), std::string::npos);
  patch.format = "png";
  patch.data.clear();
  EXPECT_NE(Validate(patch).error().message().find("no data"), std::string::npos);
}

TEST(ImageMessagesTest, JpegMessageDecodesToTheImage) {
  const Image image = Gradient(32, 24);
  auto message = ToJpegMessage(image, Header{SiteTimeFromSeconds(1.0), "camera"}, 95);
  ASSERT_TRUE(message.ok()) << message.error().message();
  EXPECT_EQ(message->format, "jpeg");
  EXPECT_EQ(message->header.frame_id, "camera");
  auto decoded = DecodeCompressedImage(*message);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  ASSERT_EQ(decoded->width(), 32);
  ASSERT_EQ(decoded->height(), 24);
  cv::Mat difference;
  cv::absdiff(decoded->mat(), image.mat(), difference);
  EXPECT_LT(cv::mean(difference)[0], 4.0);  // JPEG at quality 95 on a smooth gradient
  message->format = "rgb8; jpeg compressed bgr8";
  EXPECT_TRUE(DecodeCompressedImage(*message).ok());
  message->format = "webp";
  EXPECT_EQ(DecodeCompressedImage(*message).error().code(), ErrorCode::kInvalidArgument);
  message->format = "jpeg";
  message->data.resize(10);
  EXPECT_EQ(DecodeCompressedImage(*message).error().code(), ErrorCode::kParse);
}

TEST(ImageMessagesTest, FullChromaJpegMessageKeepsColourEdges) {
  Image stripes(32, 24, PixelFormat::kRgb8);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 32; ++x)
      stripes.At<cv::Vec3b>(x, y) = x % 2 == 0 ? cv::Vec3b(200, 40, 60) : cv::Vec3b(40, 60, 230);
  }
  auto half = ToJpegMessage(stripes, Header{}, 95);
  auto full = ToJpegMessage(stripes, Header{}, 95, JpegChroma::kFull);
  ASSERT_TRUE(half.ok() && full.ok());
  EXPECT_EQ(full->format, "jpeg");
  auto from_half = DecodeCompressedImage(*half);
  auto from_full = DecodeCompressedImage(*full);
  ASSERT_TRUE(from_half.ok() && from_full.ok());
  EXPECT_GT(*Psnr(*from_full, stripes), *Psnr(*from_half, stripes) + 10.0);
}

TEST(ImageMessagesTest, PngMessageIsLossless) {
  const Image image = Gradient(16, 8);
  auto message = ToPngMessage(image, Header{});
  ASSERT_TRUE(message.ok());
  auto decoded = DecodeCompressedImage(*message);
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(cv::norm(decoded->mat(), image.mat(), cv::NORM_INF), 0.0);
}

TEST(ImageMessagesTest, RawImageRoundTripsAndBgrIsReordered) {
  const Image image = Gradient(5, 4);
  auto message = ToImageMessage(image, Header{});
  ASSERT_TRUE(message.ok());
  EXPECT_EQ(message->encoding, "rgb8");
  EXPECT_EQ(message->step, 15u);
  auto back = FromImageMessage(*message);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(cv::norm(back->mat(), image.mat(), cv::NORM_INF), 0.0);

  ImageMessage bgr{Header{}, 1, 1, "bgr8", false, 3, {10, 20, 30}};
  auto rgb = FromImageMessage(bgr);
  ASSERT_TRUE(rgb.ok());
  EXPECT_EQ(rgb->At<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));

  ImageMessage depth{Header{}, 1, 2, "16UC1", true, 4, {0x01, 0x02, 0x00, 0xFF}};
  auto mm = FromImageMessage(depth);
  ASSERT_TRUE(mm.ok());
  EXPECT_EQ(mm->format(), PixelFormat::kDepthMm16);
  EXPECT_EQ(mm->At<uint16_t>(0, 0), 0x0102);
  EXPECT_EQ(mm->At<uint16_t>(1, 0), 0x00FF);

  ImageMessage rgba{Header{}, 1, 1, "rgba8", false, 4, {1, 2, 3, 4}};
  EXPECT_EQ(FromImageMessage(rgba).error().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace presight::transport
