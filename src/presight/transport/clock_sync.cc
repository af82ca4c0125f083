#include "presight/transport/clock_sync.h"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

namespace presight::transport {
namespace {

int64_t NowNs(const SiteClockSource& clock) {
  return clock.Now().time_since_epoch().count();
}

}  // namespace

Duration ClockSample::Offset() const {
  // Halve each difference before adding: no overflow for stamps anywhere in int64's range of times.
  const int64_t forward = t1_ns - t0_ns;
  const int64_t backward = t2_ns - t3_ns;
  return Duration(forward / 2 + backward / 2 + (forward % 2 + backward % 2) / 2);
}

Duration ClockSample::RoundTrip() const {
  return Duration((t3_ns - t0_ns) - (t2_ns - t1_ns));
}

Status ClockSample::Validate() const {
  if (t3_ns < t0_ns || t2_ns < t1_ns || RoundTrip() < Duration::zero()) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("clock sample t0 {} t1 {} t2 {} t3 {} ns is not one exchange (needs t3 >= t0, t2 >= t1 "
                             "and t3 - t0 >= t2 - t1)",
                             t0_ns, t1_ns, t2_ns, t3_ns));
  }
  return OkStatus();
}

std::optional<ClockEstimate> EstimateClockOffset(std::span<const ClockSample> samples) {
  std::optional<ClockEstimate> best;
  std::size_t considered = 0;
  for (const ClockSample& sample : samples) {
    if (!sample.Validate()) continue;
    ++considered;
    const Duration round_trip = sample.RoundTrip();
    if (!best || round_trip < best->round_trip) best = ClockEstimate{sample.Offset(), round_trip, 0};
  }
  if (best) best->samples = considered;
  return best;
}

ClockSyncEstimator::ClockSyncEstimator(std::size_t window) : window_(window) {
  PRESIGHT_CHECK(window >= 1, "a clock-sync window needs at least one sample");
}

Status ClockSyncEstimator::Add(const ClockSample& sample) {
  PRESIGHT_TRY(sample.Validate());
  samples_.push_back(sample);
  while (samples_.size() > window_) samples_.pop_front();
  return OkStatus();
}

std::optional<ClockEstimate> ClockSyncEstimator::Estimate() const {
  const std::vector<ClockSample> samples(samples_.begin(), samples_.end());
  return EstimateClockOffset(samples);
}

// Server

ClockSyncServer::ClockSyncServer(Reader<ClockSyncMessage> pings, Writer<ClockSyncMessage> pongs,
                                 const SiteClockSource& site_clock)
    : pings_(std::move(pings)), pongs_(std::move(pongs)), site_clock_(&site_clock) {}

Result<ClockSyncServer> ClockSyncServer::Create(const Participant& participant, const SiteClockSource& site_clock) {
  PRESIGHT_ASSIGN_OR_RETURN(auto pings, Reader<ClockSyncMessage>::Create(participant, kClockPingTopic, CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto pongs, Writer<ClockSyncMessage>::Create(participant, kClockPongTopic, CommandQos()));
  return ClockSyncServer(std::move(pings), std::move(pongs), site_clock);
}

Result<std::size_t> ClockSyncServer::Serve(Duration timeout) {
  PRESIGHT_ASSIGN_OR_RETURN(Taken<ClockSyncMessage> taken, pings_.Take(timeout));
  const int64_t received_ns = NowNs(*site_clock_);
  std::size_t answered = 0;
  for (ClockSyncMessage& ping : taken.samples) {
    ping.t1_ns = received_ns;
    ping.t2_ns = std::max(received_ns, NowNs(*site_clock_));
    ping.t3_ns = 0;
    PRESIGHT_TRY(pongs_.Write(ping));
    ++answered;
  }
  return answered;
}

// Client

ClockSyncClient::ClockSyncClient(Writer<ClockSyncMessage> pings, Reader<ClockSyncMessage> pongs, uint64_t client_id,
                                 const SiteClockSource& local_clock, std::size_t window)
    : pings_(std::move(pings)),
      pongs_(std::move(pongs)),
      client_id_(client_id),
      local_clock_(&local_clock),
      estimator_(window) {}

Result<ClockSyncClient> ClockSyncClient::Create(const Participant& participant, uint64_t client_id,
                                                const SiteClockSource& local_clock, std::size_t window) {
  if (window == 0) return Error(ErrorCode::kInvalidArgument, "clock-sync window is 0; it must be at least 1");
  PRESIGHT_ASSIGN_OR_RETURN(auto pings, Writer<ClockSyncMessage>::Create(participant, kClockPingTopic, CommandQos()));
  PRESIGHT_ASSIGN_OR_RETURN(auto pongs, Reader<ClockSyncMessage>::Create(participant, kClockPongTopic, CommandQos()));
  return ClockSyncClient(std::move(pings), std::move(pongs), client_id, local_clock, window);
}

Status ClockSyncClient::WaitForServer(Duration timeout) const {
  const MonotonicTime deadline = MonotonicClock::now() + timeout;
  PRESIGHT_TRY(pings_.WaitForReaders(1, timeout));
  return pongs_.WaitForWriters(1, std::max(Duration::zero(), deadline - MonotonicClock::now()));
}

Status ClockSyncClient::Ping() {
  ClockSyncMessage ping;
  ping.client_id = client_id_;
  ping.sequence_number = next_sequence_++;
  ping.t0_ns = NowNs(*local_clock_);
  return pings_.Write(ping);
}

Result<std::size_t> ClockSyncClient::Receive(Duration timeout) {
  PRESIGHT_ASSIGN_OR_RETURN(Taken<ClockSyncMessage> taken, pongs_.Take(timeout));
  const int64_t received_ns = NowNs(*local_clock_);
  std::size_t added = 0;
  for (const ClockSyncMessage& pong : taken.samples) {
    if (pong.client_id != client_id_ || pong.sequence_number >= next_sequence_) continue;
    const ClockSample sample{pong.t0_ns, pong.t1_ns, pong.t2_ns, received_ns};
    if (estimator_.Add(sample)) ++added;
  }
  return added;
}

std::optional<SiteTime> ClockSyncClient::ToSiteTime(SiteTime local) const {
  const std::optional<ClockEstimate> estimate = estimator_.Estimate();
  if (!estimate) return std::nullopt;
  return local + estimate->offset;
}

}  // namespace presight::transport
