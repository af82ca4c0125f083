#include "presight/transport/clock_sync.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <vector>

namespace presight::transport {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr int64_t kMs = 1'000'000;

// An exchange with true offset `offset_ms` (server minus client), leaving the client at `t0_ms`,
// `up_ms` and `down_ms` on the network and `hold_ms` in the server.
ClockSample Exchange(int64_t t0_ms, int64_t offset_ms, int64_t up_ms, int64_t hold_ms, int64_t down_ms) {
  ClockSample s;
  s.t0_ns = t0_ms * kMs;
  s.t1_ns = (t0_ms + up_ms + offset_ms) * kMs;
  s.t2_ns = s.t1_ns + hold_ms * kMs;
  s.t3_ns = (t0_ms + up_ms + hold_ms + down_ms) * kMs;
  return s;
}

TEST(ClockSampleTest, OffsetAndRoundTripOfSymmetricExchange) {
  const ClockSample s = Exchange(1000, 5000, 40, 3, 40);
  EXPECT_EQ(s.Offset(), milliseconds(5000));
  EXPECT_EQ(s.RoundTrip(), milliseconds(80));
  EXPECT_TRUE(s.Validate().ok());
}

TEST(ClockSampleTest, AsymmetryErrsByAtMostHalfTheRoundTrip) {
  const ClockSample s = Exchange(1000, -250, 90, 1, 10);  // slow uplink
  EXPECT_EQ(s.RoundTrip(), milliseconds(100));
  EXPECT_EQ(s.Offset(), milliseconds(-250 + 40));  // (90 - 10) / 2 too high
  EXPECT_LE(std::abs((s.Offset() - milliseconds(-250)).count()), s.RoundTrip().count() / 2);
}

TEST(ClockSampleTest, RejectsStampsOfNoExchange) {
  ClockSample s = Exchange(1000, 0, 10, 1, 10);
  s.t3_ns = s.t0_ns - 1;
  auto status = s.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("not one exchange"), std::string::npos);
  ClockSample server_longer = Exchange(1000, 0, 10, 1, 10);
  server_longer.t2_ns += 100 * kMs;  // server claims more time than the client waited
  EXPECT_FALSE(server_longer.Validate().ok());
}

TEST(ClockEstimateTest, PicksTheSmallestRoundTrip) {
  const std::vector<ClockSample> samples = {
      Exchange(0, 700, 300, 1, 50),      // queued uplink: offset estimate far off
      Exchange(1000, 700, 21, 1, 19),    // the quick one
      Exchange(2000, 700, 120, 1, 400),  // queued downlink
  };
  auto estimate = EstimateClockOffset(samples);
  ASSERT_TRUE(estimate.has_value());
  EXPECT_EQ(estimate->round_trip, milliseconds(40));
  EXPECT_EQ(estimate->offset, milliseconds(701));
  EXPECT_EQ(estimate->samples, 3u);
  EXPECT_FALSE(EstimateClockOffset({}).has_value());
}

TEST(ClockEstimateTest, WindowForgetsOldSamples) {
  ClockSyncEstimator estimator(3);
  ASSERT_TRUE(estimator.Add(Exchange(0, 100, 5, 0, 5)).ok());  // best, but will fall out
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(estimator.Add(Exchange(1000 * i, 200, 30 + i, 0, 30)).ok());
  EXPECT_EQ(estimator.size(), 3u);
  auto estimate = estimator.Estimate();
  ASSERT_TRUE(estimate.has_value());
  EXPECT_EQ(estimate->round_trip, milliseconds(61));
  EXPECT_EQ(estimate->offset, Duration(200 * kMs + kMs / 2));
  ClockSample bad = Exchange(0, 0, 1, 0, 1);
  bad.t2_ns = bad.t1_ns - 1;
  EXPECT_FALSE(estimator.Add(bad).ok());
  EXPECT_EQ(estimator.size(), 3u);
}

// The site's clock runs `offset` ahead of the system clock.
class OffsetClock final : public SiteClockSource {
 public:
  explicit OffsetClock(Duration offset) : offset_(offset) {}
  SiteTime Now() const override { return system_.Now() + offset_; }

 private:
  SystemSiteClock system_;
  Duration offset_;
};

TEST(ClockSyncDdsTest, ClientEstimatesTheServerOffset) {
  const auto domain = static_cast<uint32_t>(getpid() % 200 + 20);
  auto site = Participant::Create(domain, LoopbackConfiguration());
  ASSERT_TRUE(site.ok()) << site.error().message();
  auto station = Participant::Create(domain, LoopbackConfiguration());
  ASSERT_TRUE(station.ok());
  const Duration true_offset = milliseconds(3250);
  OffsetClock site_clock(true_offset);
  SystemSiteClock station_clock;
  auto server = ClockSyncServer::Create(*site, site_clock);
  ASSERT_TRUE(server.ok()) << server.error().message();
  auto client = ClockSyncClient::Create(*station, 42, station_clock, 8);
  ASSERT_TRUE(client.ok()) << client.error().message();
  // A second client: its pongs must not count as the first one's samples.
  auto other = ClockSyncClient::Create(*station, 43, station_clock, 8);
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE(client->WaitForServer(seconds(10)).ok());
  EXPECT_FALSE(client->Estimate().has_value());

  std::size_t samples = 0;
  for (int round = 0; round < 5; ++round) {
    ASSERT_TRUE(client->Ping().ok());
    ASSERT_TRUE(other->Ping().ok());
    std::size_t answered = 0;
    const MonotonicTime deadline = MonotonicClock::now() + seconds(10);
    while (answered < 2 && MonotonicClock::now() < deadline) {
      auto served = server->Serve(milliseconds(100));
      ASSERT_TRUE(served.ok());
      answered += *served;
    }
    ASSERT_EQ(answered, 2u);
    std::size_t got = 0;
    while (got < 1 && MonotonicClock::now() < deadline) {
      auto received = client->Receive(milliseconds(100));
      ASSERT_TRUE(received.ok());
      got += *received;
    }
    ASSERT_EQ(got, 1u);  // only its own pong
    samples += got;
  }
  EXPECT_EQ(samples, 5u);
  auto estimate = client->Estimate();
  ASSERT_TRUE(estimate.has_value());
  EXPECT_EQ(estimate->samples, 5u);
  // The true offset is within half the round trip of the estimate, whatever the delays were.
  EXPECT_LE(std::abs((estimate->offset - true_offset).count()), estimate->round_trip.count() / 2 + 1);
  const SiteTime local = station_clock.Now();
  auto site_time = client->ToSiteTime(local);
  ASSERT_TRUE(site_time.has_value());
  EXPECT_EQ(*site_time - local, estimate->offset);
}

}  // namespace
}  // namespace presight::transport
