#include "presight/node/link_node.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <thread>
#include <utility>
#include <vector>

#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/topics.h"
#include "presight/util/text.h"

namespace presight::node {
namespace {

using transport::DelayLine;
using transport::PacketFate;
using transport::Participant;
using transport::QosProfile;

// Bytes a sample occupies on the link (payload plus about 64 bytes of RTPS and UDP headers).
std::size_t WireBytes(const transport::CompressedImageMessage& m) {
  return m.data.size() + m.format.size() + 96;
}
std::size_t WireBytes(const transport::TexturePatchMessage& m) {
  return m.data.size() + m.format.size() + 120;
}
std::size_t WireBytes(const transport::JointStateMessage& m) {
  return 96 + 8 * (m.positions.size() + m.velocities.size() + m.efforts.size()) + 12 * m.names.size();
}
std::size_t WireBytes(const transport::SetpointMessage& m) {
  return 80 + 8 * (m.positions.size() + m.velocities.size() + m.accelerations.size());
}
std::size_t WireBytes(const transport::TaskRequestMessage& m) {
  std::size_t n = 80 + m.name.size();
  for (const std::string& a : m.arguments) n += a.size() + 4;
  return n;
}
std::size_t WireBytes(const transport::TaskStatusMessage& m) {
  return 80 + m.message.size();
}
std::size_t WireBytes(const transport::SiteStatusMessage& m) {
  return 112 + m.mode.size() + m.message.size();
}
template <typename M>
std::size_t WireBytes(const M&) {
  return 112;
}

// One direction: the emulated link and what it carries (a closure that writes the sample on the far
// side, and how to send it again if it is lost).
struct Direction {
  explicit Direction(const transport::LinkConfig& config) : line(config), round_trip(2.0 * config.delay_s) {}
  struct Packet {
    std::function<bool()> deliver;  // writes on the far side; false when the write failed
    std::string topic;
  };
  DelayLine<std::shared_ptr<Packet>> line;
  double round_trip;
  // Reliable packets lost, to send again at their time.
  std::vector<std::tuple<double, std::shared_ptr<Packet>, std::size_t>> retry;
  LinkDirectionReport report;

  void Send(double now, std::shared_ptr<Packet> packet, std::size_t bytes, bool reliable) {
    const PacketFate fate = line.Send(now, packet, bytes);
    if (fate.kind != PacketFate::Kind::kDelivered && reliable) {
      retry.emplace_back(now + std::max(round_trip, 0.01), std::move(packet), bytes);
    }
  }
  void Pump(double now) {
    std::vector<std::tuple<double, std::shared_ptr<Packet>, std::size_t>> due;
    for (auto it = retry.begin(); it != retry.end();) {
      if (std::get<0>(*it) <= now) {
        due.push_back(std::move(*it));
        it = retry.erase(it);
      } else {
        ++it;
      }
    }
    for (auto& [when, packet, bytes] : due) {
      ++report.resent;
      Send(now, std::move(packet), bytes, true);
    }
    for (auto& [arrival, packet] : line.Receive(now)) {
      if (packet->deliver()) ++report.delivered[packet->topic];
    }
  }
};

// A topic bridged from one participant to the other through a Direction.
class Bridge {
 public:
  virtual ~Bridge() = default;
  // Takes what arrived and sends it into the link. Errors: DDS failures.
  virtual Status Poll(double now, Direction& direction) = 0;
};

template <typename M>
class TopicBridge final : public Bridge {
 public:
  // The link's reader keeps `reader_depth` samples (0: as `qos`), so that a busy moment of the link's
  // thread does not overwrite samples it has not taken yet.
  static Result<std::unique_ptr<Bridge>> Create(const Participant& from, const Participant& to,
                                                const std::string& topic, const QosProfile& qos, int reader_depth = 0) {
    QosProfile reader_qos = qos;
    if (reader_depth > 0) reader_qos.history_depth = reader_depth;
    PRESIGHT_ASSIGN_OR_RETURN(auto reader, transport::Reader<M>::Create(from, topic, reader_qos));
    PRESIGHT_ASSIGN_OR_RETURN(auto writer, transport::Writer<M>::Create(to, topic, qos));
    return std::unique_ptr<Bridge>(new TopicBridge(std::move(reader),
                                                   std::make_shared<transport::Writer<M>>(std::move(writer)), topic,
                                                   qos.reliability == QosProfile::Reliability::kReliable));
  }

  Status Poll(double now, Direction& direction) override {
    PRESIGHT_ASSIGN_OR_RETURN(auto taken, reader_.Take(Duration::zero()));
    direction.report.rejected += static_cast<int64_t>(taken.rejected.size());
    for (const Error& e : taken.rejected) spdlog::warn("link: {}", e.message());
    for (M& sample : taken.samples) {
      const std::size_t bytes = WireBytes(sample);
      auto packet = std::make_shared<Direction::Packet>();
      packet->topic = topic_;
      packet->deliver = [writer = writer_, message = std::move(sample), topic = topic_]() {
        const Status s = writer->Write(message);
        if (!s.ok()) spdlog::warn("link: forwarding on '{}' failed: {}", topic, s.error().message());
        return s.ok();
      };
      direction.Send(now, std::move(packet), bytes, reliable_);
    }
    return OkStatus();
  }

 private:
  TopicBridge(transport::Reader<M> reader, std::shared_ptr<transport::Writer<M>> writer, std::string topic,
              bool reliable)
      : reader_(std::move(reader)), writer_(std::move(writer)), topic_(std::move(topic)), reliable_(reliable) {}

  transport::Reader<M> reader_;
  std::shared_ptr<transport::Writer<M>> writer_;
  std::string topic_;
  bool reliable_;
};

nlohmann::json DirectionJson(const LinkDirectionReport& r) {
  const transport::LinkStatistics& s = r.statistics;
  return {{"sent", s.sent},
          {"delivered", s.delivered},
          {"lost", s.lost},
          {"queue_drops", s.queue_drops},
          {"outage_drops", s.outage_drops},
          {"bytes_sent", s.bytes_sent},
          {"bytes_delivered", s.bytes_delivered},
          {"resent", r.resent},
          {"rejected", r.rejected},
          {"delivered_per_topic", r.delivered}};
}

}  // namespace

Status LinkOptions::Validate() const {
  PRESIGHT_TRY(clock.Validate());
  if (site_domain == operator_domain) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("link: the site and operator domains must differ (both %u)", site_domain));
  }
  if (!std::isfinite(duration) || duration <= 0.0) {
    return Error(ErrorCode::kInvalidArgument, "link: duration must be a positive number");
  }
  if (Status s = uplink.Validate(); !s.ok()) return s.error().WithContext("link: uplink");
  if (Status s = downlink.Validate(); !s.ok()) return s.error().WithContext("link: downlink");
  return OkStatus();
}

Result<LinkReport> RunLink(const LinkOptions& options, const std::atomic<bool>& stop) {
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(Participant site, Participant::Create(options.site_domain, options.site_config));
  PRESIGHT_ASSIGN_OR_RETURN(Participant op, Participant::Create(options.operator_domain, options.operator_config));
  using namespace transport;
  std::vector<std::unique_ptr<Bridge>> up;
  std::vector<std::unique_ptr<Bridge>> down;
  auto add = [](std::vector<std::unique_ptr<Bridge>>& list, Result<std::unique_ptr<Bridge>> bridge) -> Status {
    if (!bridge.ok()) return bridge.error();
    list.push_back(std::move(*bridge));
    return OkStatus();
  };
  // Operator -> site.
  PRESIGHT_TRY(add(up, TopicBridge<SetpointMessage>::Create(op, site, kSetpointTopic, SetpointQos(), 512)));
  PRESIGHT_TRY(add(up, TopicBridge<TaskRequestMessage>::Create(op, site, kTaskRequestTopic, CommandQos())));
  PRESIGHT_TRY(add(up, TopicBridge<ImageReceiptMessage>::Create(op, site, kImageReceiptTopic, CommandQos(32))));
  PRESIGHT_TRY(add(up, TopicBridge<ClockSyncMessage>::Create(op, site, kClockPingTopic, CommandQos())));
  // Site -> operator.
  PRESIGHT_TRY(add(down, TopicBridge<JointStateMessage>::Create(site, op, kJointStateTopic, StateQos())));
  PRESIGHT_TRY(add(down, TopicBridge<CompressedImageMessage>::Create(site, op, kCameraCompressedTopic, ImageQos())));
  PRESIGHT_TRY(add(down, TopicBridge<PoseStampedMessage>::Create(site, op, kCameraPoseTopic, ImageQos())));
  PRESIGHT_TRY(add(down, TopicBridge<TaskStatusMessage>::Create(site, op, kTaskStatusTopic, CommandQos())));
  PRESIGHT_TRY(add(down, TopicBridge<SiteStatusMessage>::Create(site, op, kSiteStatusTopic, StateQos())));
  PRESIGHT_TRY(add(down, TopicBridge<ClockSyncMessage>::Create(site, op, kClockPongTopic, CommandQos())));
  PRESIGHT_TRY(add(down, TopicBridge<ModelUpdateMessage>::Create(site, op, kModelUpdateTopic, CommandQos())));
  PRESIGHT_TRY(add(down, TopicBridge<TexturePatchMessage>::Create(site, op, kTexturePatchTopic, ImageQos())));

  Direction uplink(options.uplink);
  Direction downlink(options.downlink);
  while (!stop.load()) {
    const double now = options.clock.Now();
    if (now >= options.duration) break;
    for (auto& b : up) PRESIGHT_TRY(b->Poll(now, uplink));
    for (auto& b : down) PRESIGHT_TRY(b->Poll(now, downlink));
    uplink.Pump(now);
    downlink.Pump(now);
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  LinkReport report;
  report.uplink = uplink.report;
  report.uplink.statistics = uplink.line.link().statistics();
  report.downlink = downlink.report;
  report.downlink.statistics = downlink.line.link().statistics();
  return report;
}

std::string LinkReportJson(const LinkReport& report) {
  return nlohmann::json{{"uplink", DirectionJson(report.uplink)}, {"downlink", DirectionJson(report.downlink)}}.dump(2);
}

}  // namespace presight::node
