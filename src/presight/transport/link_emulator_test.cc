#include "presight/transport/link_emulator.h"

#include <gtest/gtest.h>

#include <string>

namespace presight::transport {
namespace {

TEST(LinkEmulatorTest, FixedDelayWithoutBandwidthLimit) {
  LinkConfig config;
  config.delay_s = 0.5;
  LinkEmulator link(config);
  const PacketFate fate = link.Send(1.0, 1000);
  ASSERT_EQ(fate.kind, PacketFate::Kind::kDelivered);
  EXPECT_DOUBLE_EQ(fate.arrival, 1.5);
}

TEST(LinkEmulatorTest, BandwidthSerializesPacketsFirstInFirstOut) {
  LinkConfig config;
  config.delay_s = 0.1;
  config.bandwidth_bps = 8e6;  // 1 byte per microsecond
  LinkEmulator link(config);
  const PacketFate a = link.Send(0.0, 100000);  // 0.1 s on the wire
  const PacketFate b = link.Send(0.0, 100000);  // waits for a
  const PacketFate c = link.Send(0.5, 1000);    // link idle again
  EXPECT_NEAR(a.arrival, 0.2, 1e-12);
  EXPECT_NEAR(b.arrival, 0.3, 1e-12);
  EXPECT_NEAR(c.arrival, 0.5 + 0.001 + 0.1, 1e-12);
}

TEST(LinkEmulatorTest, QueueLimitDropsTheTail) {
  LinkConfig config;
  config.delay_s = 0.0;
  config.bandwidth_bps = 8e3;  // 1000 bytes per second
  config.queue_limit_bytes = 2500;
  LinkEmulator link(config);
  EXPECT_EQ(link.Send(0.0, 1000).kind, PacketFate::Kind::kDelivered);  // on the wire at once
  EXPECT_EQ(link.Send(0.0, 1000).kind, PacketFate::Kind::kDelivered);  // waits (1000 queued)
  EXPECT_EQ(link.Send(0.0, 1000).kind, PacketFate::Kind::kDelivered);  // waits (2000 queued)
  EXPECT_EQ(link.Send(0.0, 1000).kind, PacketFate::Kind::kQueueFull);
  // By t = 2.5 s two packets have left the queue.
  EXPECT_EQ(link.Send(2.5, 1000).kind, PacketFate::Kind::kDelivered);
  EXPECT_EQ(link.statistics().queue_drops, 1u);
}

TEST(LinkEmulatorTest, OutageDropsPacketsOnTheWireDuringIt) {
  LinkConfig config;
  config.delay_s = 0.2;
  config.outages = {{1.0, 2.0}};
  LinkEmulator link(config);
  EXPECT_EQ(link.Send(0.99, 10).kind, PacketFate::Kind::kDelivered);
  EXPECT_EQ(link.Send(1.0, 10).kind, PacketFate::Kind::kOutage);
  EXPECT_EQ(link.Send(1.99, 10).kind, PacketFate::Kind::kOutage);
  EXPECT_EQ(link.Send(2.0, 10).kind, PacketFate::Kind::kDelivered);
  EXPECT_TRUE(link.InOutage(1.5));
  EXPECT_FALSE(link.InOutage(2.0));
  EXPECT_EQ(link.statistics().outage_drops, 2u);
}

TEST(LinkEmulatorTest, LossRateAndDeterminism) {
  LinkConfig config;
  config.loss = 0.2;
  config.jitter_s = 0.01;
  config.seed = 7;
  LinkEmulator a(config);
  LinkEmulator b(config);
  int lost = 0;
  for (int i = 0; i < 5000; ++i) {
    const PacketFate fa = a.Send(i * 0.001, 100);
    const PacketFate fb = b.Send(i * 0.001, 100);
    ASSERT_EQ(fa.kind, fb.kind);
    ASSERT_EQ(fa.arrival, fb.arrival);
    lost += fa.kind == PacketFate::Kind::kLost;
  }
  EXPECT_NEAR(lost / 5000.0, 0.2, 0.02);
}

TEST(LinkEmulatorTest, JitterKeepsOrderUnlessReorderingIsAllowed) {
  LinkConfig config;
  config.delay_s = 0.1;
  config.jitter_s = 0.02;
  LinkEmulator ordered(config);
  config.preserve_order = false;
  config.reorder_probability = 0.3;
  LinkEmulator reordering(config);
  double last_ordered = 0.0, last_reordering = 0.0;
  int inversions = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 0.001;
    const PacketFate o = ordered.Send(t, 10);
    EXPECT_GE(o.arrival, last_ordered);
    EXPECT_GE(o.arrival, t);  // never before it was sent
    last_ordered = o.arrival;
    const PacketFate r = reordering.Send(t, 10);
    inversions += r.arrival < last_reordering;
    last_reordering = std::max(last_reordering, r.arrival);
  }
  EXPECT_GT(inversions, 50);
}

TEST(LinkEmulatorTest, CreateRefusesBadConfigurationNamingTheField) {
  LinkConfig config;
  config.loss = 1.5;
  auto link = LinkEmulator::Create(config);
  ASSERT_FALSE(link.ok());
  EXPECT_NE(link.error().message().find("loss"), std::string::npos);
  config.loss = 0.0;
  config.outages = {{2.0, 1.0}};
  link = LinkEmulator::Create(config);
  ASSERT_FALSE(link.ok());
  EXPECT_NE(link.error().message().find("outage 0"), std::string::npos);
}

TEST(LinkEmulatorTest, BandwidthChangesAtGivenTimes) {
  LinkConfig config;
  config.delay_s = 0.5;
  config.bandwidth_bps = 8e6;                           // 1 byte per microsecond
  config.bandwidth_changes = {{1.0, 8e5}, {2.0, 0.0}};  // ten times slower from 1 s, unlimited from 2 s
  EXPECT_DOUBLE_EQ(config.BandwidthAt(0.5), 8e6);
  EXPECT_DOUBLE_EQ(config.BandwidthAt(1.0), 8e5);
  EXPECT_DOUBLE_EQ(config.BandwidthAt(3.0), 0.0);
  LinkEmulator link(config);
  // Before the change: 10000 bytes take 10 ms.
  EXPECT_NEAR(link.Send(0.0, 10000).arrival, 0.01 + 0.5, 1e-12);
  // Across the change: 50000 bytes from 0.99 s send 10000 by 1.0 s, the other 40000 at 100 kB/s.
  EXPECT_NEAR(link.Send(0.99, 50000).arrival, 1.0 + 0.4 + 0.5, 1e-12);
  // After it: 1000 bytes take 10 ms at the slow rate.
  EXPECT_NEAR(link.Send(1.5, 1000).arrival, 1.5 + 0.01 + 0.5, 1e-12);
  // Across two changes: 80000 bytes from 1.9 s send 10000 by 2.0 s, the rest at once.
  EXPECT_NEAR(link.Send(1.9, 80000).arrival, 2.0 + 0.5, 1e-12);
  EXPECT_NEAR(link.Send(2.5, 1000000).arrival, 2.5 + 0.5, 1e-12);
}

TEST(LinkEmulatorTest, WithoutBandwidthChangesTheRateIsConstant) {
  LinkConfig plain;
  plain.bandwidth_bps = 1e6;
  plain.jitter_s = 0.01;
  plain.seed = 3;
  LinkConfig with_late_change = plain;
  with_late_change.bandwidth_changes = {{1e9, 2e6}};  // long after the packets below
  LinkEmulator a(plain);
  LinkEmulator b(with_late_change);
  for (int i = 0; i < 200; ++i) {
    const PacketFate fa = a.Send(i * 0.01, 1500);
    const PacketFate fb = b.Send(i * 0.01, 1500);
    ASSERT_EQ(fa.kind, fb.kind);
    ASSERT_EQ(fa.arrival, fb.arrival);
  }
}

TEST(LinkEmulatorTest, RefusesUnsortedOrNegativeBandwidthChanges) {
  LinkConfig config;
  config.bandwidth_changes = {{2.0, 1e6}, {1.0, 1e6}};
  auto unsorted = LinkEmulator::Create(config);
  ASSERT_FALSE(unsorted.ok());
  EXPECT_NE(unsorted.error().message().find("sorted"), std::string::npos) << unsorted.error().message();
  config.bandwidth_changes = {{1.0, -5.0}};
  auto negative = LinkEmulator::Create(config);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().message().find("bandwidth change 0"), std::string::npos) << negative.error().message();
}

TEST(DelayLineTest, DeliversPayloadsInArrivalOrder) {
  LinkConfig config;
  config.delay_s = 1.0;
  DelayLine<std::string> line(config);
  line.Send(0.0, "a", 10);
  line.Send(0.5, "b", 10);
  EXPECT_TRUE(line.Receive(0.99).empty());
  auto first = line.Receive(1.0);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].second, "a");
  EXPECT_EQ(*line.NextArrival(), 1.5);
  auto second = line.Receive(10.0);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].second, "b");
  EXPECT_EQ(line.in_flight(), 0u);
}

}  // namespace
}  // namespace presight::transport
