// Clock synchronisation between the operator station (client) and the site (server), NTP-like.
//
// One exchange gives four stamps: t0 client send, t1 server receive, t2 server send, t3 client
// receive (t0, t3 on the client's clock; t1, t2 on the server's). With symmetric one-way delays,
//
//   offset     = ((t1 - t0) + (t2 - t3)) / 2     server clock minus client clock
//   round_trip = (t3 - t0) - (t2 - t1)           time on the network, server time excluded
//
// and whatever the asymmetry, the true offset lies within round_trip / 2 of the estimate. Queueing
// on a slow link only ever adds delay, so among recent exchanges the one with the smallest round trip
// is the most trustworthy: ClockSyncEstimator keeps the last N samples and reports that one.
//
// ClockSyncServer and ClockSyncClient exchange ClockSyncMessage pings and pongs over two DDS topics
// (kClockPingTopic, kClockPongTopic; reliable, keep all). The client stamps t0 and t3 with its own
// clock and the server t1 and t2 with the site clock; the client's estimate converts its clock to site
// time: site = local + offset.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>

#include "presight/transport/dds.h"
#include "presight/transport/messages.h"
#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::transport {

inline constexpr const char* kClockPingTopic = "rt/presight/clock_sync/ping";
inline constexpr const char* kClockPongTopic = "rt/presight/clock_sync/pong";

// The four stamps of one exchange [ns].
struct ClockSample {
  int64_t t0_ns = 0;  // client send (client clock)
  int64_t t1_ns = 0;  // server receive (server clock)
  int64_t t2_ns = 0;  // server send (server clock)
  int64_t t3_ns = 0;  // client receive (client clock)

  // Server clock minus client clock under symmetric delays.
  Duration Offset() const;
  // Network time of the exchange (t3 - t0) - (t2 - t1).
  Duration RoundTrip() const;
  // Error kInvalidArgument when t3 < t0, t2 < t1 or the round trip is negative (the stamps are not
  // of one exchange); the message gives the four stamps.
  Status Validate() const;
};

// The clock estimate from one sample.
struct ClockEstimate {
  Duration offset{0};       // server clock minus client clock
  Duration round_trip{0};   // of the sample chosen; |true offset - offset| <= round_trip / 2
  std::size_t samples = 0;  // how many samples were considered
};

// The estimate from the sample with the smallest round trip (the earliest of equal ones), or nullopt
// for no samples. Samples that fail Validate are skipped.
std::optional<ClockEstimate> EstimateClockOffset(std::span<const ClockSample> samples);

// Keeps the last `window` valid samples and estimates from them.
class ClockSyncEstimator {
 public:
  // Precondition: window >= 1.
  explicit ClockSyncEstimator(std::size_t window = 16);

  // Adds a sample, dropping the oldest beyond the window. A sample failing Validate is refused with
  // its error and changes nothing.
  Status Add(const ClockSample& sample);
  // EstimateClockOffset over the samples kept.
  std::optional<ClockEstimate> Estimate() const;
  std::size_t size() const { return samples_.size(); }

 private:
  std::size_t window_;
  std::deque<ClockSample> samples_;
};

// Answers pings with pongs, stamping t1 when a ping is taken and t2 just before its pong is written,
// both from `site_clock`.
class ClockSyncServer {
 public:
  // Creates the ping reader and pong writer in `participant`; `site_clock` must outlive the server.
  static Result<ClockSyncServer> Create(const Participant& participant, const SiteClockSource& site_clock);

  // Waits up to `timeout` for pings and answers every one taken; returns how many were answered.
  // Rejected (malformed) pings are skipped. Errors: DDS failures.
  Result<std::size_t> Serve(Duration timeout);
  // Waits until every pong written has been acknowledged by its matched readers (before shutting
  // down, so that the last answers are not lost). Error kTimeout.
  Status WaitForAcknowledgments(Duration timeout) const { return pongs_.WaitForAcknowledgments(timeout); }

 private:
  ClockSyncServer(Reader<ClockSyncMessage> pings, Writer<ClockSyncMessage> pongs, const SiteClockSource& site_clock);

  Reader<ClockSyncMessage> pings_;
  Writer<ClockSyncMessage> pongs_;
  const SiteClockSource* site_clock_;
};

// Sends pings and turns the pongs addressed to it into samples of a ClockSyncEstimator.
class ClockSyncClient {
 public:
  // `client_id` tells this client's pongs from others'; `local_clock` (the client machine's clock,
  // in the same nanosecond units as site time) must outlive the client.
  static Result<ClockSyncClient> Create(const Participant& participant, uint64_t client_id,
                                        const SiteClockSource& local_clock, std::size_t window = 16);

  // Waits until the server's endpoints are matched. Error kTimeout.
  Status WaitForServer(Duration timeout) const;
  // Sends a ping stamped t0 = now on the local clock.
  Status Ping();
  // Waits up to `timeout` for pongs; each pong for this client becomes a sample (t3 = now when
  // taken). Returns how many samples were added; pongs of other clients, of unknown pings, and
  // invalid ones are skipped.
  Result<std::size_t> Receive(Duration timeout);

  // The current estimate (server minus local clock), or nullopt before the first sample.
  std::optional<ClockEstimate> Estimate() const { return estimator_.Estimate(); }
  // Local time converted to site time with the current estimate; nullopt before the first sample.
  std::optional<SiteTime> ToSiteTime(SiteTime local) const;

 private:
  ClockSyncClient(Writer<ClockSyncMessage> pings, Reader<ClockSyncMessage> pongs, uint64_t client_id,
                  const SiteClockSource& local_clock, std::size_t window);

  Writer<ClockSyncMessage> pings_;
  Reader<ClockSyncMessage> pongs_;
  uint64_t client_id_;
  const SiteClockSource* local_clock_;
  uint64_t next_sequence_ = 0;
  ClockSyncEstimator estimator_;
};

}  // namespace presight::transport
