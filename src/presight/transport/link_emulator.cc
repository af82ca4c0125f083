#include "presight/transport/link_emulator.h"

#include <algorithm>
#include <cmath>

#include "presight/util/text.h"

namespace presight::transport {

namespace {

Status CheckNonNegative(double value, const char* field) {
  if (!std::isfinite(value) || value < 0.0) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("link: %s must be a finite number >= 0, got %s", field, FormatShortest(value).c_str()));
  }
  return OkStatus();
}

Status CheckProbability(double value, const char* field) {
  if (!std::isfinite(value) || value < 0.0 || value > 1.0) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("link: %s must be a probability in [0, 1], got %s", field,
                                                           FormatShortest(value).c_str()));
  }
  return OkStatus();
}

}  // namespace

Status LinkConfig::Validate() const {
  PRESIGHT_TRY(CheckNonNegative(delay_s, "delay_s"));
  PRESIGHT_TRY(CheckNonNegative(jitter_s, "jitter_s"));
  PRESIGHT_TRY(CheckNonNegative(bandwidth_bps, "bandwidth_bps"));
  PRESIGHT_TRY(CheckProbability(loss, "loss"));
  PRESIGHT_TRY(CheckProbability(reorder_probability, "reorder_probability"));
  for (std::size_t i = 0; i < outages.size(); ++i) {
    const Outage& o = outages[i];
    if (!std::isfinite(o.start) || !std::isfinite(o.end) || !(o.end > o.start)) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("link: outage %zu must have finite start < end, got [%s, %s)", i,
                                FormatShortest(o.start).c_str(), FormatShortest(o.end).c_str()));
    }
  }
  for (std::size_t i = 0; i < bandwidth_changes.size(); ++i) {
    const BandwidthChange& c = bandwidth_changes[i];
    if (!std::isfinite(c.time) || !std::isfinite(c.bandwidth_bps) || c.bandwidth_bps < 0.0) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("link: bandwidth change %zu must have a finite time and a finite bandwidth >= 0, got "
                                "%s bit/s at %s s",
                                i, FormatShortest(c.bandwidth_bps).c_str(), FormatShortest(c.time).c_str()));
    }
    if (i > 0 && c.time < bandwidth_changes[i - 1].time) {
      return Error(
          ErrorCode::kInvalidArgument,
          StringPrintf("link: bandwidth changes must be sorted by time; change %zu at %s s comes after one "
                       "at %s s",
                       i, FormatShortest(c.time).c_str(), FormatShortest(bandwidth_changes[i - 1].time).c_str()));
    }
  }
  return OkStatus();
}

double LinkConfig::BandwidthAt(double time) const {
  double rate = bandwidth_bps;
  for (const BandwidthChange& c : bandwidth_changes) {
    if (c.time > time) break;
    rate = c.bandwidth_bps;
  }
  return rate;
}

LinkEmulator::LinkEmulator(LinkConfig config) : config_(std::move(config)), rng_(config_.seed) {
  PRESIGHT_CHECK(config_.Validate().ok());
}

Result<LinkEmulator> LinkEmulator::Create(LinkConfig config) {
  PRESIGHT_TRY(config.Validate());
  return LinkEmulator(std::move(config));
}

bool LinkEmulator::InOutage(double time) const {
  return std::any_of(config_.outages.begin(), config_.outages.end(),
                     [time](const Outage& o) { return time >= o.start && time < o.end; });
}

double LinkEmulator::Jitter() {
  if (config_.jitter_s <= 0.0) return 0.0;
  std::normal_distribution<double> normal(0.0, config_.jitter_s);
  return std::clamp(normal(rng_), -config_.delay_s, 3.0 * config_.jitter_s);
}

double LinkEmulator::TransmitEnd(double start, std::size_t bytes) const {
  double bits = 8.0 * static_cast<double>(bytes);
  double t = start;
  // The first change after `start`, then one rate segment after another.
  auto next = std::upper_bound(config_.bandwidth_changes.begin(), config_.bandwidth_changes.end(), t,
                               [](double value, const BandwidthChange& c) { return value < c.time; });
  while (true) {
    const double rate = config_.BandwidthAt(t);
    if (rate <= 0.0) return t;  // unlimited
    const double segment_end = next != config_.bandwidth_changes.end() ? next->time : HUGE_VAL;
    const double end = t + bits / rate;
    if (end <= segment_end) return end;
    bits -= rate * (segment_end - t);
    t = segment_end;
    ++next;
  }
}

PacketFate LinkEmulator::Send(double time, std::size_t bytes) {
  time = std::max(time, last_send_);
  last_send_ = time;
  ++statistics_.sent;
  statistics_.bytes_sent += bytes;

  // Draw every random number for every packet, so that one packet's fate does not shift the draws of
  // the packets after it when the configuration changes only in a threshold.
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double loss_draw = uniform(rng_);
  const double reorder_draw = uniform(rng_);
  const double jitter = Jitter();
  const double extra_jitter = std::abs(Jitter());

  // Packets that have left the queue by now no longer count against its limit.
  while (!waiting_.empty() && waiting_.front().first <= time) {
    waiting_bytes_ -= waiting_.front().second;
    waiting_.pop_front();
  }
  if (config_.queue_limit_bytes > 0 && waiting_bytes_ + bytes > config_.queue_limit_bytes) {
    ++statistics_.queue_drops;
    return {PacketFate::Kind::kQueueFull, 0.0};
  }

  const double start = std::max(time, link_free_);
  link_free_ = TransmitEnd(start, bytes);
  if (start > time) {
    waiting_.emplace_back(start, bytes);
    waiting_bytes_ += bytes;
  }

  for (const Outage& o : config_.outages) {
    if (start < o.end && link_free_ >= o.start) {
      ++statistics_.outage_drops;
      return {PacketFate::Kind::kOutage, 0.0};
    }
  }
  if (loss_draw < config_.loss) {
    ++statistics_.lost;
    return {PacketFate::Kind::kLost, 0.0};
  }

  double arrival = link_free_ + config_.delay_s + jitter;
  if (config_.preserve_order) {
    arrival = std::max(arrival, last_arrival_);
  } else if (reorder_draw < config_.reorder_probability) {
    arrival += extra_jitter + config_.jitter_s;
  }
  last_arrival_ = std::max(last_arrival_, arrival);
  ++statistics_.delivered;
  statistics_.bytes_delivered += bytes;
  return {PacketFate::Kind::kDelivered, arrival};
}

}  // namespace presight::transport
