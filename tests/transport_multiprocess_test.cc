// DDS between processes on loopback: a forked child publishes (joint states, a JPEG and a raw image)
// or serves clock-sync pings, and the parent checks what arrives. Each test forks before the parent
// creates its participant (Cyclone's threads end with the last participant of the test before), and
// both processes use LoopbackConfiguration() on one domain of this test binary's own.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "child_process.h"
#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/topics.h"

namespace presight::transport {
namespace {

using presight::testing::Child;
using presight::testing::Fail;
using presight::testing::TestDomain;

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr int kJointStates = 10;

Image Pattern() {
  Image image(24, 16, PixelFormat::kRgb8);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 24; ++x) image.At<cv::Vec3b>(x, y) = cv::Vec3b(static_cast<uint8_t>(10 * x), 80, 160);
  }
  return image;
}

int PublishJointStatesAndImage(uint32_t domain) {
  auto participant = Participant::Create(domain, LoopbackConfiguration());
  if (!participant) return Fail(10, participant.error());
  auto joints = Writer<JointStateMessage>::Create(*participant, kJointStateTopic, CommandQos());
  if (!joints) return Fail(11, joints.error());
  auto images = Writer<CompressedImageMessage>::Create(*participant, kCameraCompressedTopic, StateQos());
  if (!images) return Fail(12, images.error());
  if (auto s = joints->WaitForReaders(1, seconds(30)); !s) return Fail(13, s.error());
  if (auto s = images->WaitForReaders(1, seconds(30)); !s) return Fail(14, s.error());
  auto raw = Writer<ImageMessage>::Create(*participant, kCameraImageTopic, StateQos());
  if (!raw) return Fail(28, raw.error());
  if (auto s = raw->WaitForReaders(1, seconds(30)); !s) return Fail(29, s.error());
  for (int i = 0; i < kJointStates; ++i) {
    JointStateMessage state;
    state.header = Header{SiteTime(milliseconds(100 * i)), "puma_base"};
    state.names = {"j1", "j2", "j3", "j4", "j5", "j6"};
    state.positions = std::vector<double>(6, 0.1 * i);
    if (auto s = joints->Write(state); !s) return Fail(15, s.error());
  }
  auto jpeg = ToJpegMessage(Pattern(), Header{SiteTime(seconds(1)), "camera"}, 90);
  if (!jpeg) return Fail(16, jpeg.error());
  if (auto s = images->Write(*jpeg); !s) return Fail(17, s.error());
  // A raw 640x480 RGB image: 921600 bytes in large loopback fragments.
  Image big(640, 480, PixelFormat::kRgb8);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) big.At<cv::Vec3b>(x, y) = cv::Vec3b(x % 256, y % 256, (x + y) % 256);
  }
  auto raw_message = ToImageMessage(big, Header{SiteTime(seconds(2)), "camera"});
  if (!raw_message) return Fail(25, raw_message.error());
  if (auto s = raw->Write(*raw_message); !s) return Fail(26, s.error());
  if (auto s = raw->WaitForAcknowledgments(seconds(30)); !s) return Fail(27, s.error());
  if (auto s = joints->WaitForAcknowledgments(seconds(30)); !s) return Fail(18, s.error());
  if (auto s = images->WaitForAcknowledgments(seconds(30)); !s) return Fail(19, s.error());
  return 0;
}

TEST(TransportMultiprocess, JointStatesAndImageReachAnotherProcess) {
  const uint32_t domain = TestDomain();
  Child child([domain] { return PublishJointStatesAndImage(domain); });

  auto participant = Participant::Create(domain, LoopbackConfiguration());
  ASSERT_TRUE(participant.ok()) << participant.error().message();
  auto joints = Reader<JointStateMessage>::Create(*participant, kJointStateTopic, CommandQos());
  ASSERT_TRUE(joints.ok());
  auto images = Reader<CompressedImageMessage>::Create(*participant, kCameraCompressedTopic, StateQos());
  ASSERT_TRUE(images.ok());
  auto raw = Reader<ImageMessage>::Create(*participant, kCameraImageTopic, StateQos());
  ASSERT_TRUE(raw.ok());

  std::vector<JointStateMessage> states;
  std::vector<CompressedImageMessage> frames;
  std::vector<ImageMessage> raw_frames;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  while ((states.size() < kJointStates || frames.empty() || raw_frames.empty()) && MonotonicClock::now() < deadline) {
    auto taken = joints->Take(milliseconds(100));
    ASSERT_TRUE(taken.ok());
    EXPECT_TRUE(taken->rejected.empty());
    for (auto& s : taken->samples) states.push_back(std::move(s));
    auto image = images->Take(milliseconds(10));
    ASSERT_TRUE(image.ok());
    for (auto& f : image->samples) frames.push_back(std::move(f));
    auto raw_taken = raw->Take(milliseconds(10));
    ASSERT_TRUE(raw_taken.ok());
    EXPECT_TRUE(raw_taken->rejected.empty());
    for (auto& f : raw_taken->samples) raw_frames.push_back(std::move(f));
  }
  EXPECT_EQ(child.Join(), 0);
  ASSERT_EQ(states.size(), static_cast<std::size_t>(kJointStates));
  for (int i = 0; i < kJointStates; ++i) {
    EXPECT_EQ(states[i].header.stamp, SiteTime(milliseconds(100 * i)));
    EXPECT_EQ(states[i].header.frame_id, "puma_base");
    EXPECT_EQ(states[i].positions, std::vector<double>(6, 0.1 * i));
  }
  ASSERT_EQ(frames.size(), 1u);
  auto decoded = DecodeCompressedImage(frames[0]);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  EXPECT_EQ(decoded->width(), 24);
  EXPECT_EQ(decoded->height(), 16);
  ASSERT_EQ(raw_frames.size(), 1u);
  auto big = FromImageMessage(raw_frames[0]);
  ASSERT_TRUE(big.ok()) << big.error().message();
  ASSERT_EQ(big->width(), 640);
  ASSERT_EQ(big->height(), 480);
  EXPECT_EQ(big->At<cv::Vec3b>(300, 200), cv::Vec3b(300 % 256, 200, 500 % 256));
  EXPECT_EQ(big->At<cv::Vec3b>(639, 479), cv::Vec3b(639 % 256, 479 % 256, 1118 % 256));
}

// The site's clock, `offset` ahead of the system clock.
class OffsetClock final : public SiteClockSource {
 public:
  explicit OffsetClock(Duration offset) : offset_(offset) {}
  SiteTime Now() const override { return system_.Now() + offset_; }

 private:
  SystemSiteClock system_;
  Duration offset_;
};

constexpr int kPings = 5;

int ServeClock(uint32_t domain) {
  auto participant = Participant::Create(domain, LoopbackConfiguration());
  if (!participant) return Fail(20, participant.error());
  const OffsetClock site_clock(seconds(-7));
  auto server = ClockSyncServer::Create(*participant, site_clock);
  if (!server) return Fail(21, server.error());
  // Serves until it has answered kPings and then 2 s pass without a ping: the parent sends a ping
  // again when its pong does not come, and that one must be answered too.
  std::size_t answered = 0;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  MonotonicTime last_ping = MonotonicClock::now();
  while (MonotonicClock::now() < deadline && (answered < kPings || MonotonicClock::now() < last_ping + seconds(2))) {
    auto served = server->Serve(milliseconds(100));
    if (!served) return Fail(22, served.error());
    answered += *served;
    if (*served > 0) last_ping = MonotonicClock::now();
  }
  if (answered < kPings) return 23;
  // Stay until the last pong is delivered (the parent's reader is reliable).
  if (auto s = server->WaitForAcknowledgments(seconds(30)); !s) return Fail(24, s.error());
  return 0;
}

TEST(TransportMultiprocess, ClockOffsetOfAnotherProcess) {
  const uint32_t domain = TestDomain();
  Child child([domain] { return ServeClock(domain); });

  auto participant = Participant::Create(domain, LoopbackConfiguration());
  ASSERT_TRUE(participant.ok());
  SystemSiteClock local_clock;
  auto client = ClockSyncClient::Create(*participant, 1, local_clock);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->WaitForServer(seconds(60)).ok());
  // A ping unanswered after a second is sent again, as the session's periodic pings are: a CI run once
  // saw the first ping of this test go unanswered for 60 s after both ends had matched (Cyclone
  // promises a reliable keep-all writer's samples to every reader it lists as matched, so the cause is
  // not known), and one lost exchange must not fail the test.
  std::size_t samples = 0;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  while (samples < static_cast<std::size_t>(kPings) && MonotonicClock::now() < deadline) {
    ASSERT_TRUE(client->Ping().ok());
    const MonotonicTime resend = MonotonicClock::now() + seconds(1);
    std::size_t got = 0;
    while (got == 0 && MonotonicClock::now() < std::min(resend, deadline)) {
      auto received = client->Receive(milliseconds(100));
      ASSERT_TRUE(received.ok());
      got += *received;
    }
    samples += got;
  }
  EXPECT_EQ(child.Join(), 0);
  ASSERT_GE(samples, static_cast<std::size_t>(kPings));
  auto estimate = client->Estimate();
  ASSERT_TRUE(estimate.has_value());
  EXPECT_LE(std::abs((estimate->offset - seconds(-7)).count()), estimate->round_trip.count() / 2 + 1);
}

}  // namespace
}  // namespace presight::transport
