// Latency and throughput through the link node (node::RunLink) in one process, on the loopback
// configuration: the link runs on a thread between a site domain and an operator domain, and this
// program writes on one side and reads on the other, with site time = wall time (scale 1, epoch now).
//
//   (a) setpoints at 1 kHz, operator -> site (kSetpointTopic, SetpointQos), for uplink one-way delays
//       of 0 (the bridge alone), 10, 50 and 250 ms;
//   (b) JPEG images of a textured 640x480 picture at 30 Hz, site -> operator (kCameraCompressedTopic,
//       ImageQos), through a 50 ms downlink of 20 Mbit/s and of 1 Mbit/s (too slow for 30 Hz), with a
//       queue limit of 100 kB.
//
// Each sample carries its send time in its stamp (site_time, header.stamp); latency = site time at
// take - stamp. Figures: p50, p99 and max latency, delivered / sent, the excess over what the link
// emulator alone would give (delay plus transmission time) and the link's own counters.
//
//   build/default/bench/link_bench [--seconds=5] [--site-domain=60]
//
// The operator domain is the site domain + 1. Samples carry this process's id, so another program on
// the same domains does not disturb the counts.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "presight/image/image.h"
#include "presight/image/test_pattern.h"
#include "presight/node/link_node.h"
#include "presight/node/session_clock.h"
#include "presight/transport/dds.h"
#include "presight/transport/image_messages.h"
#include "presight/transport/topics.h"
#include "presight/util/text.h"

namespace presight {
namespace {

using node::LinkOptions;
using node::LinkReport;
using node::SessionClock;
using transport::CompressedImageMessage;
using transport::LinkConfig;
using transport::Participant;
using transport::Reader;
using transport::SetpointMessage;
using transport::Writer;

struct BenchOptions {
  double seconds = 5.0;  // [s] of writing per configuration
  uint32_t site_domain = 60;
};

// Parses --seconds=S (0 < S <= 600) and --site-domain=N (0..229). Errors: kInvalidArgument naming
// the argument.
Result<BenchOptions> ParseArguments(int argc, char** argv) {
  BenchOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value_of = [&](std::string_view name) -> std::optional<std::string_view> {
      if (arg.size() > name.size() && arg.substr(0, name.size()) == name && arg[name.size()] == '=') {
        return arg.substr(name.size() + 1);
      }
      return std::nullopt;
    };
    if (auto v = value_of("--seconds")) {
      const std::optional<double> s = ParseFiniteDouble(*v);
      if (!s || *s <= 0.0 || *s > 600.0) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("--seconds must be a number in (0, 600], not '%s'", std::string(*v).c_str()));
      }
      options.seconds = *s;
    } else if (auto d = value_of("--site-domain")) {
      const std::optional<double> n = ParseFiniteDouble(*d);
      if (!n || *n < 0.0 || *n > 229.0 || std::floor(*n) != *n) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("--site-domain must be an integer in 0..229, not '%s'", std::string(*d).c_str()));
      }
      options.site_domain = static_cast<uint32_t>(*n);
    } else {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("unknown argument '%s' (use --seconds=S, --site-domain=N)", argv[i]));
    }
  }
  return options;
}

// The camera-like test picture (image/test_pattern.h).
Image CameraImage() {
  return CameraTestPattern();
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(std::lround(p * static_cast<double>(values.size() - 1)));
  return values[index];
}

// The link node on its own thread, from construction until Finish().
class LinkThread {
 public:
  explicit LinkThread(LinkOptions options)
      : options_(std::move(options)), thread_([this] { result_.emplace(node::RunLink(options_, stop_)); }) {}
  LinkThread(const LinkThread&) = delete;
  LinkThread& operator=(const LinkThread&) = delete;
  ~LinkThread() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

  // Stops the link and returns its report (or the error that ended it).
  Result<LinkReport> Finish() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return *result_;
  }

 private:
  LinkOptions options_;
  std::atomic<bool> stop_{false};
  std::optional<Result<LinkReport>> result_;
  std::thread thread_;  // last: it starts once the members above exist
};

struct Measured {
  int sent = 0;
  int write_failures = 0;
  int duplicates = 0;
  std::vector<double> latencies;  // [s], one per distinct sample received
  double first_arrival = NAN;     // [s] site time
  double last_arrival = NAN;
};

// Writes `count` messages at `rate_hz` (make(i, send time) builds one) while a second thread takes
// them (waitset, 20 ms waits); `key` tells a sample of this run (nullopt: someone else's) and which
// one. After the last write it keeps taking for `drain_s`. Errors: matching timeouts and DDS failures.
template <typename Message, typename Make, typename Key>
Result<Measured> Stream(Writer<Message>& writer, Reader<Message>& reader, const SessionClock& clock, int count,
                        double rate_hz, double drain_s, Make make, Key key) {
  PRESIGHT_TRY(writer.WaitForReaders(1, std::chrono::seconds(10)));
  PRESIGHT_TRY(reader.WaitForWriters(1, std::chrono::seconds(10)));
  Measured measured;
  std::mutex mutex;
  std::set<uint64_t> seen;
  std::atomic<bool> done{false};
  std::optional<Error> take_error;
  std::thread receiver([&] {
    while (!done.load()) {
      auto taken = reader.Take(std::chrono::milliseconds(20));
      const double now = clock.Now();
      if (!taken.ok()) {
        std::lock_guard lock(mutex);
        take_error = taken.error();
        return;
      }
      std::lock_guard lock(mutex);
      for (const Message& m : taken->samples) {
        const std::optional<std::pair<uint64_t, double>> k = key(m);
        if (!k) continue;
        if (!seen.insert(k->first).second) {
          ++measured.duplicates;
          continue;
        }
        measured.latencies.push_back(now - k->second);
        if (std::isnan(measured.first_arrival)) measured.first_arrival = now;
        measured.last_arrival = now;
      }
    }
  });
  const double start = clock.Now() + 0.05;
  for (int i = 0; i < count; ++i) {
    clock.SleepUntil(start + i / rate_hz);
    const Message message = make(i, clock.Now());
    if (!writer.Write(message).ok()) ++measured.write_failures;
    ++measured.sent;
  }
  clock.SleepUntil(clock.Now() + drain_s);
  done = true;
  receiver.join();
  if (take_error) return *take_error;
  return measured;
}

LinkOptions BaseLinkOptions(const BenchOptions& bench) {
  LinkOptions options;
  options.site_domain = bench.site_domain;
  options.operator_domain = bench.site_domain + 1;
  options.site_config = transport::LoopbackConfiguration();
  options.operator_config = transport::LoopbackConfiguration();
  options.clock.epoch = node::WallNow();
  options.clock.scale = 1.0;
  options.duration = 3600.0;  // ended by Finish()
  options.uplink.delay_s = 0.0;
  options.downlink.delay_s = 0.0;
  return options;
}

std::string Ms(double seconds) {
  return std::isnan(seconds) ? "-" : StringPrintf("%.2f", seconds * 1e3);
}

// Where samples went missing: before the link (written here, never taken by the link: the link's
// reader overwrote them in its history or a write failed), in the link (the emulator's queue, loss or
// outages) and after it (written by the link, not taken here).
std::string Losses(const Measured& r, const node::LinkDirectionReport& direction, const std::string& topic) {
  const auto into_link = static_cast<int64_t>(direction.statistics.sent);
  const auto dropped = static_cast<int64_t>(direction.statistics.lost + direction.statistics.queue_drops +
                                            direction.statistics.outage_drops);
  const auto it = direction.delivered.find(topic);
  const int64_t written = it == direction.delivered.end() ? 0 : it->second;
  std::string text =
      StringPrintf("%lld / %lld / %lld", static_cast<long long>(r.sent - into_link), static_cast<long long>(dropped),
                   static_cast<long long>(written - static_cast<int64_t>(r.latencies.size())));
  if (r.write_failures > 0) text += StringPrintf(" (%d writes failed)", r.write_failures);
  if (r.duplicates > 0) text += StringPrintf(" (%d duplicates)", r.duplicates);
  return text;
}

// (a) Setpoints at 1 kHz operator -> site for each uplink delay.
Status SetpointTable(const BenchOptions& bench, Participant& site, Participant& op, uint64_t run_id) {
  const int count = static_cast<int>(std::lround(bench.seconds * 1000.0));
  std::printf("\nSetpoints at 1 kHz, operator -> site through the link (%d per delay, SetpointQos)\n", count);
  std::printf("%9s %9s %9s %9s %15s %11s %11s   %s\n", "delay ms", "p50 ms", "p99 ms", "max ms", "delivered/sent",
              "p50 excess", "p99 excess", "lost before / in / after the link");
  for (const double delay : {0.0, 0.010, 0.050, 0.250}) {
    LinkOptions options = BaseLinkOptions(bench);
    options.uplink.delay_s = delay;
    const SessionClock clock = options.clock;
    LinkThread link(options);
    PRESIGHT_ASSIGN_OR_RETURN(auto writer,
                              Writer<SetpointMessage>::Create(op, transport::kSetpointTopic, transport::SetpointQos()));
    PRESIGHT_ASSIGN_OR_RETURN(
        auto reader, Reader<SetpointMessage>::Create(site, transport::kSetpointTopic, transport::SetpointQos()));
    auto measured = Stream<SetpointMessage>(
        writer, reader, clock, count, 1000.0, delay + 1.0,
        [&](int i, double now) {
          SetpointMessage m;
          m.sequence_number = (run_id << 32) | static_cast<uint64_t>(i);
          m.site_time = SiteTimeFromSeconds(now);
          m.positions.assign(6, 0.001 * (i % 1000));
          m.velocities.assign(6, 0.0);
          m.accelerations.assign(6, 0.0);
          return m;
        },
        [&](const SetpointMessage& m) -> std::optional<std::pair<uint64_t, double>> {
          if ((m.sequence_number >> 32) != run_id) return std::nullopt;
          return std::make_pair(m.sequence_number, Seconds(m.site_time));
        });
    Result<LinkReport> report = link.Finish();
    if (!report.ok()) return report.error().WithContext("link node");
    if (!measured.ok()) return measured.error();
    const Measured& r = *measured;
    std::printf("%9.0f %9s %9s %9s %7zu/%-7d %11s %11s   %s\n", delay * 1e3, Ms(Percentile(r.latencies, 0.5)).c_str(),
                Ms(Percentile(r.latencies, 0.99)).c_str(), Ms(Percentile(r.latencies, 1.0)).c_str(), r.latencies.size(),
                r.sent, Ms(Percentile(r.latencies, 0.5) - delay).c_str(),
                Ms(Percentile(r.latencies, 0.99) - delay).c_str(),
                Losses(r, report->uplink, transport::kSetpointTopic).c_str());
  }
  return OkStatus();
}

// (b) JPEG images at 30 Hz site -> operator through a 50 ms downlink of 20 and 1 Mbit/s.
Status ImageTable(const BenchOptions& bench, Participant& site, Participant& op, uint64_t run_id) {
  const std::string frame = StringPrintf("link_bench/%llu", static_cast<unsigned long long>(run_id));
  transport::Header header;
  header.frame_id = frame;
  // The JPEG quality in 80..95 whose image is nearest 40 kB.
  const Image image = CameraImage();
  CompressedImageMessage jpeg;
  int quality = 0;
  for (int q = 80; q <= 95; ++q) {
    PRESIGHT_ASSIGN_OR_RETURN(CompressedImageMessage coded, transport::ToJpegMessage(image, header, q));
    if (quality == 0 || std::abs(static_cast<double>(coded.data.size()) - 40e3) <
                            std::abs(static_cast<double>(jpeg.data.size()) - 40e3)) {
      jpeg = std::move(coded);
      quality = q;
    }
  }
  const int count = static_cast<int>(std::lround(bench.seconds * 30.0));
  const double delay = 0.050;
  const std::size_t queue_limit = 100000;
  const std::size_t wire_bytes = jpeg.data.size() + jpeg.format.size() + 96;  // as link_node.cc counts it
  std::printf(
      "\nJPEG 640x480 images (%.1f kB, quality %d) at 30 Hz, site -> operator through the link (%d per\n"
      "rate, ImageQos), one-way delay 50 ms, queue limit %zu kB\n",
      static_cast<double>(jpeg.data.size()) / 1e3, quality, count, queue_limit / 1000);
  std::printf("%8s %9s %9s %9s %9s %9s %15s %10s   %s\n", "Mbit/s", "model ms", "p50 ms", "p99 ms", "max ms",
              "images/s", "delivered/sent", "got Mbit/s", "lost before / in / after the link");
  for (const double bandwidth : {20e6, 1e6}) {
    LinkOptions options = BaseLinkOptions(bench);
    options.downlink.delay_s = delay;
    options.downlink.bandwidth_bps = bandwidth;
    options.downlink.queue_limit_bytes = queue_limit;
    const SessionClock clock = options.clock;
    LinkThread link(options);
    PRESIGHT_ASSIGN_OR_RETURN(auto writer, Writer<CompressedImageMessage>::Create(
                                               site, transport::kCameraCompressedTopic, transport::ImageQos()));
    PRESIGHT_ASSIGN_OR_RETURN(auto reader, Reader<CompressedImageMessage>::Create(op, transport::kCameraCompressedTopic,
                                                                                  transport::ImageQos()));
    // The emulator's steady state: an image that finds the link free takes delay + transmission; on a
    // link slower than the camera the queue stays full, and an accepted image waits for the one on
    // the wire and the ones queued before it.
    const double transmit = 8.0 * static_cast<double>(wire_bytes) / bandwidth;
    const bool saturated = transmit > 1.0 / 30.0;
    const double model = delay + transmit * (saturated ? 1.0 + static_cast<double>(queue_limit / wire_bytes) : 1.0);
    auto measured = Stream<CompressedImageMessage>(
        writer, reader, clock, count, 30.0, delay + 4.0 * transmit + 1.0,
        [&](int, double now) {
          CompressedImageMessage m = jpeg;
          m.header.stamp = SiteTimeFromSeconds(now);
          return m;
        },
        [&](const CompressedImageMessage& m) -> std::optional<std::pair<uint64_t, double>> {
          if (m.header.frame_id != frame) return std::nullopt;
          return std::make_pair(static_cast<uint64_t>(m.header.stamp.time_since_epoch().count()),
                                Seconds(m.header.stamp));
        });
    Result<LinkReport> report = link.Finish();
    if (!report.ok()) return report.error().WithContext("link node");
    if (!measured.ok()) return measured.error();
    const Measured& r = *measured;
    const std::size_t n = r.latencies.size();
    const double span = r.last_arrival - r.first_arrival;
    const double images_per_s = n > 1 && span > 0.0 ? static_cast<double>(n - 1) / span : NAN;
    std::printf("%8.0f %9s %9s %9s %9s %9.2f %7zu/%-7d %10.2f   %s\n", bandwidth / 1e6, Ms(model).c_str(),
                Ms(Percentile(r.latencies, 0.5)).c_str(), Ms(Percentile(r.latencies, 0.99)).c_str(),
                Ms(Percentile(r.latencies, 1.0)).c_str(), images_per_s, n, r.sent,
                images_per_s * 8.0 * static_cast<double>(jpeg.data.size()) / 1e6,
                Losses(r, report->downlink, transport::kCameraCompressedTopic).c_str());
  }
  return OkStatus();
}

Status Run(const BenchOptions& bench) {
  // The bench's own participants exist before each link starts, so that the link's participants join
  // domains already created with the same configuration.
  PRESIGHT_ASSIGN_OR_RETURN(Participant site,
                            Participant::Create(bench.site_domain, transport::LoopbackConfiguration()));
  PRESIGHT_ASSIGN_OR_RETURN(Participant op,
                            Participant::Create(bench.site_domain + 1, transport::LoopbackConfiguration()));
  const auto run_id = static_cast<uint64_t>(getpid());
  std::printf("link_bench: site domain %u, operator domain %u, %.1f s per configuration\n", bench.site_domain,
              bench.site_domain + 1, bench.seconds);
  PRESIGHT_TRY(SetpointTable(bench, site, op, run_id));
  PRESIGHT_TRY(ImageTable(bench, site, op, run_id));
  return OkStatus();
}

}  // namespace
}  // namespace presight

int main(int argc, char** argv) {
  auto options = presight::ParseArguments(argc, argv);
  if (!options.ok()) {
    std::fprintf(stderr, "link_bench: %s\n", options.error().message().c_str());
    return 2;
  }
  const presight::Status status = presight::Run(*options);
  if (!status.ok()) {
    std::fprintf(stderr, "link_bench: %s\n", status.error().message().c_str());
    return 1;
  }
  return 0;
}
