// LinkEmulator: one direction of a wide-area link, emulated (the kernel here has no netem).
//
// A packet sent at time t with n bytes waits for the link to be free (first in, first out), occupies
// it for 8 n / bandwidth seconds, then travels for the one-way delay plus a jitter drawn for it:
//
//   start   = max(t, link_free)         link_free = start + 8 n / bandwidth
//   arrival = link_free + delay + jitter,   jitter ~ N(0, jitter_s) truncated to [-delay, 3 jitter_s]
//
// With `preserve_order` (the default, like a single TCP-free path) a packet never arrives before the
// one sent before it (arrival = max(arrival, previous arrival)); without it, jitter reorders packets,
// and `reorder_probability` additionally holds a packet back by one extra jitter interval. A packet is
// lost with probability `loss`, when the bytes waiting for the link exceed `queue_limit_bytes` (tail
// drop: a slow link does not build unbounded latency), or when its transmission (from start to link_free) overlaps an
// outage [start, end). The link rate may change during a run (`bandwidth_changes`): from each change's
// time on, the rate is its bandwidth, and a packet on the wire across a change takes the exact time the
// two rates give (its bits are sent at the old rate up to the change, the rest at the new one). Times are seconds on
// the caller's clock (simulated or wall); the emulator never reads a clock, so it is deterministic for a given seed and
// sequence of calls.
//
// DelayLine<T> carries payloads through a LinkEmulator: Send() now, Receive() what has arrived by now.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "presight/util/status.h"

namespace presight::transport {

struct Outage {
  double start = 0.0;  // [s]
  double end = 0.0;    // [s], > start
};

// From `time` on, the link rate is `bandwidth_bps` (0 = unlimited), until the next change.
struct BandwidthChange {
  double time = 0.0;           // [s]
  double bandwidth_bps = 0.0;  // [bit/s]
};

struct LinkConfig {
  double delay_s = 0.5;              // one-way propagation delay [s]
  double jitter_s = 0.0;             // standard deviation of the delay's variation [s]
  double bandwidth_bps = 0.0;        // link rate [bit/s]; 0 = unlimited
  double loss = 0.0;                 // probability that a packet is lost, [0, 1]
  double reorder_probability = 0.0;  // with preserve_order false: probability of an extra hold-back
  bool preserve_order = true;
  std::size_t queue_limit_bytes = 0;  // bytes waiting for the link before tail drop; 0 = unlimited
  std::vector<Outage> outages;        // sorted or not; packets overlapping one are lost
  // Changes of the link rate, sorted by time (non-decreasing); before the first one the rate is
  // bandwidth_bps. Empty (the default): the rate never changes.
  std::vector<BandwidthChange> bandwidth_changes;
  std::uint64_t seed = 1;

  // Checks ranges (finite, delay >= 0, jitter >= 0, bandwidth >= 0, probabilities in [0, 1], outages
  // with end > start, bandwidth changes finite, >= 0 and sorted by time); the error names the field
  // and value.
  Status Validate() const;

  // The link rate at `time` [bit/s] (0 = unlimited): bandwidth_bps or the last change at or before it.
  double BandwidthAt(double time) const;
};

// What happened to one packet.
struct PacketFate {
  enum class Kind { kDelivered, kLost, kQueueFull, kOutage };
  Kind kind = Kind::kDelivered;
  double arrival = 0.0;  // [s], for kDelivered
};

struct LinkStatistics {
  std::uint64_t sent = 0;
  std::uint64_t delivered = 0;
  std::uint64_t lost = 0;  // random loss
  std::uint64_t queue_drops = 0;
  std::uint64_t outage_drops = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_delivered = 0;
};

class LinkEmulator {
 public:
  // Precondition: config.Validate() succeeds (use Create for outside configuration).
  explicit LinkEmulator(LinkConfig config);
  static Result<LinkEmulator> Create(LinkConfig config);

  // The fate of a packet of `bytes` sent at `time` (non-decreasing over calls; an earlier time is
  // treated as the latest time seen).
  PacketFate Send(double time, std::size_t bytes);

  // True when `time` lies in an outage.
  bool InOutage(double time) const;

  const LinkConfig& config() const { return config_; }
  const LinkStatistics& statistics() const { return statistics_; }

 private:
  double Jitter();
  // When the last bit of `bytes` leaves the link if its first bit goes at `start`.
  double TransmitEnd(double start, std::size_t bytes) const;

  LinkConfig config_;
  std::mt19937_64 rng_;
  double last_send_ = 0.0;
  double link_free_ = 0.0;
  double last_arrival_ = 0.0;
  // (time the packet leaves the queue, bytes) of packets still waiting, for the queue limit.
  std::deque<std::pair<double, std::size_t>> waiting_;
  std::size_t waiting_bytes_ = 0;
  LinkStatistics statistics_;
};

// Payloads through an emulated link.
template <typename T>
class DelayLine {
 public:
  explicit DelayLine(LinkConfig config) : link_(std::move(config)) {}

  // Sends `payload` of `bytes` at `time`; returns its fate (the payload is kept only if delivered).
  PacketFate Send(double time, T payload, std::size_t bytes) {
    const PacketFate fate = link_.Send(time, bytes);
    if (fate.kind == PacketFate::Kind::kDelivered) {
      auto it = in_flight_.end();
      while (it != in_flight_.begin() && std::prev(it)->first > fate.arrival) --it;
      in_flight_.insert(it, {fate.arrival, std::move(payload)});
    }
    return fate;
  }

  // Payloads that have arrived by `time`, in arrival order, with their arrival times.
  std::vector<std::pair<double, T>> Receive(double time) {
    std::vector<std::pair<double, T>> out;
    while (!in_flight_.empty() && in_flight_.front().first <= time) {
      out.push_back(std::move(in_flight_.front()));
      in_flight_.pop_front();
    }
    return out;
  }

  // The arrival time of the next payload in flight.
  std::optional<double> NextArrival() const {
    if (in_flight_.empty()) return std::nullopt;
    return in_flight_.front().first;
  }
  std::size_t in_flight() const { return in_flight_.size(); }
  const LinkEmulator& link() const { return link_; }

 private:
  LinkEmulator link_;
  std::deque<std::pair<double, T>> in_flight_;
};

}  // namespace presight::transport
