#include "presight/transport/dds.h"

#include <dds/dds.h>
#include <fmt/format.h>

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <utility>

#include "presight/transport/wire.h"

namespace presight::transport {
namespace {

constexpr uint32_t kMaxDomainId = 230;

// A failed C API call as an Error: "<call> on '<topic>': <Cyclone's text>".
Error DdsError(std::string_view call, std::string_view subject, dds_return_t rc) {
  const ErrorCode code = rc == DDS_RETCODE_TIMEOUT ? ErrorCode::kTimeout : ErrorCode::kUnavailable;
  return Error(code, fmt::format("{} on '{}': {} ({})", call, subject, dds_strretcode(rc), rc));
}

dds_duration_t Nanoseconds(Duration d) {
  return static_cast<dds_duration_t>(d.count());
}

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPointer = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPointer ToDdsQos(const QosProfile& profile) {
  QosPointer qos(dds_create_qos());
  dds_qset_reliability(qos.get(),
                       profile.reliability == QosProfile::Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                                 : DDS_RELIABILITY_BEST_EFFORT,
                       Nanoseconds(profile.max_blocking_time));
  dds_qset_durability(qos.get(), profile.durability == QosProfile::Durability::kTransientLocal
                                     ? DDS_DURABILITY_TRANSIENT_LOCAL
                                     : DDS_DURABILITY_VOLATILE);
  if (profile.history_depth == 0) {
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, profile.history_depth);
  }
  if (profile.deadline) dds_qset_deadline(qos.get(), Nanoseconds(*profile.deadline));
  if (profile.liveliness_lease) {
    dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, Nanoseconds(*profile.liveliness_lease));
  }
  return qos;
}

// The domains this process has created with an explicit configuration, shared by its participants.
struct DomainEntry {
  dds_entity_t domain = 0;  // 0 when Cyclone created the domain implicitly
  std::string config;
  int participants = 0;
};

std::mutex& RegistryMutex() {
  static std::mutex mutex;
  return mutex;
}

std::map<uint32_t, DomainEntry>& Registry() {
  static std::map<uint32_t, DomainEntry> registry;
  return registry;
}

// Waits until `done` says so, waking on changes of the statuses in `mask` of `entity`. The entity's
// status mask is narrowed to `mask` while waiting (a status left set, such as data-available, would
// otherwise wake the wait at once, again and again) and restored after.
Status WaitForStatus(dds_entity_t entity, uint32_t mask, const std::function<Result<bool>()>& done, Duration timeout,
                     std::string_view subject, const std::string& what) {
  const dds_entity_t participant = dds_get_participant(entity);
  if (participant < 0) return DdsError("dds_get_participant", subject, participant);
  internal::Entity waitset(dds_create_waitset(participant));
  if (waitset.get() < 0) return DdsError("dds_create_waitset", subject, waitset.release());
  uint32_t previous_mask = 0;
  dds_return_t rc = dds_get_status_mask(entity, &previous_mask);
  if (rc < 0) return DdsError("dds_get_status_mask", subject, rc);
  rc = dds_set_status_mask(entity, mask);
  if (rc < 0) return DdsError("dds_set_status_mask", subject, rc);
  rc = dds_waitset_attach(waitset.get(), entity, entity);
  Status result = OkStatus();
  if (rc < 0) {
    result = DdsError("dds_waitset_attach", subject, rc);
  } else {
    const MonotonicTime deadline = MonotonicClock::now() + timeout;
    while (true) {
      auto finished = done();
      if (!finished) {
        result = finished.error();
        break;
      }
      if (*finished) break;
      const Duration remaining = deadline - MonotonicClock::now();
      if (remaining <= Duration::zero()) {
        result = Error(ErrorCode::kTimeout, fmt::format("'{}': no {} within {} s", subject, what, Seconds(timeout)));
        break;
      }
      rc = dds_waitset_wait(waitset.get(), nullptr, 0, Nanoseconds(remaining));
      if (rc < 0) {
        result = DdsError("dds_waitset_wait", subject, rc);
        break;
      }
    }
    (void)dds_waitset_detach(waitset.get(), entity);
  }
  (void)dds_set_status_mask(entity, previous_mask);
  return result;
}

Status CheckTopicName(const std::string& topic_name) {
  if (topic_name.empty()) return Error(ErrorCode::kInvalidArgument, "empty DDS topic name");
  return OkStatus();
}

template <typename Message>
Result<internal::Entity> CreateTopic(const Participant& participant, const std::string& topic_name) {
  PRESIGHT_TRY(CheckTopicName(topic_name));
  internal::Entity topic(dds_create_topic(participant.handle(), internal::Wire<Message>::Descriptor(),
                                          topic_name.c_str(), nullptr, nullptr));
  if (topic.get() < 0) return DdsError("dds_create_topic", topic_name, topic.release());
  return topic;
}

}  // namespace

std::string LoopbackConfiguration() {
  return R"(<CycloneDDS><Domain id="any">)"
         R"(<General><Interfaces><NetworkInterface name="lo"/></Interfaces>)"
         R"(<AllowMulticast>false</AllowMulticast>)"
         // The loopback MTU is 64 KiB: datagrams that large carry a 640x480 image in about 15
         // fragments instead of about 700 at the default 1344-byte fragments.
         R"(<MaxMessageSize>65000B</MaxMessageSize><FragmentSize>62000B</FragmentSize></General>)"
         // Participant announcements every second, not every 30 s: two processes that start at the
         // same moment may both announce before the other listens, and then meet at the next one.
         R"(<Discovery><ParticipantIndex>auto</ParticipantIndex><SPDPInterval>1s</SPDPInterval>)"
         R"(<Peers><Peer address="127.0.0.1"/></Peers></Discovery>)"
         R"(</Domain></CycloneDDS>)";
}

namespace internal {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) (void)dds_delete(handle_);
    handle_ = other.release();
  }
  return *this;
}

Entity::~Entity() {
  // Deleting an entity whose parent is gone already fails harmlessly (the parent took it along).
  if (handle_ > 0) (void)dds_delete(handle_);
}

}  // namespace internal

// Participant

Result<Participant> Participant::Create(uint32_t domain_id, const std::string& config_xml) {
  if (domain_id > kMaxDomainId) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("DDS domain id {} is out of range; it must be 0..{}", domain_id, kMaxDomainId));
  }
  std::lock_guard lock(RegistryMutex());
  auto& registry = Registry();
  auto [it, inserted] = registry.try_emplace(domain_id);
  DomainEntry& entry = it->second;
  if (entry.participants == 0) {
    entry.config = config_xml;
    entry.domain = 0;
    if (!config_xml.empty()) {
      const dds_entity_t domain = dds_create_domain(domain_id, config_xml.c_str());
      if (domain < 0) {
        registry.erase(it);
        return Error(ErrorCode::kUnavailable, fmt::format("dds_create_domain of domain {} with the given "
                                                          "configuration: {} ({})",
                                                          domain_id, dds_strretcode(domain), domain));
      }
      entry.domain = domain;
    }
  } else if (!config_xml.empty() && config_xml != entry.config) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("DDS domain {} exists in this process with another configuration", domain_id));
  }
  internal::Entity participant(dds_create_participant(domain_id, nullptr, nullptr));
  if (participant.get() < 0) {
    const dds_return_t rc = participant.release();
    if (entry.participants == 0) {
      if (entry.domain > 0) (void)dds_delete(entry.domain);
      registry.erase(it);
    }
    return Error(ErrorCode::kUnavailable,
                 fmt::format("dds_create_participant on domain {}: {} ({})", domain_id, dds_strretcode(rc), rc));
  }
  ++entry.participants;
  return Participant(domain_id, std::move(participant));
}

Participant::Participant(uint32_t domain_id, internal::Entity participant)
    : domain_id_(domain_id), participant_(std::move(participant)) {}

Participant::Participant(Participant&& other) noexcept
    : domain_id_(other.domain_id_), participant_(std::move(other.participant_)) {}

Participant& Participant::operator=(Participant&& other) noexcept {
  if (this != &other) {
    Release();
    domain_id_ = other.domain_id_;
    participant_ = std::move(other.participant_);
  }
  return *this;
}

Participant::~Participant() {
  Release();
}

void Participant::Release() {
  if (participant_.get() <= 0) return;
  internal::Entity participant = std::move(participant_);
  participant = internal::Entity();  // deletes the participant and everything made from it
  std::lock_guard lock(RegistryMutex());
  auto& registry = Registry();
  auto it = registry.find(domain_id_);
  if (it == registry.end()) return;
  if (--it->second.participants == 0) {
    if (it->second.domain > 0) (void)dds_delete(it->second.domain);
    registry.erase(it);
  }
}

// QoS profiles

Status QosProfile::Validate() const {
  if (history_depth < 0) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("QosProfile.history_depth is {}; it must be >= 0 (0 keeps all)", history_depth));
  }
  if (deadline && *deadline <= Duration::zero()) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("QosProfile.deadline is {} s; it must be positive", Seconds(*deadline)));
  }
  if (liveliness_lease && *liveliness_lease <= Duration::zero()) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("QosProfile.liveliness_lease is {} s; it must be positive", Seconds(*liveliness_lease)));
  }
  if (max_blocking_time < Duration::zero()) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("QosProfile.max_blocking_time is {} s; it must be >= 0", Seconds(max_blocking_time)));
  }
  return OkStatus();
}

QosProfile SetpointQos(Duration deadline) {
  QosProfile qos;
  qos.reliability = QosProfile::Reliability::kBestEffort;
  qos.durability = QosProfile::Durability::kVolatile;
  qos.history_depth = 8;
  qos.deadline = deadline;
  qos.liveliness_lease = 4 * deadline;
  return qos;
}

QosProfile CommandQos(int history_depth) {
  QosProfile qos;
  qos.reliability = QosProfile::Reliability::kReliable;
  qos.durability = QosProfile::Durability::kVolatile;
  qos.history_depth = history_depth;
  return qos;
}

QosProfile ImageQos() {
  QosProfile qos;
  qos.reliability = QosProfile::Reliability::kBestEffort;
  qos.durability = QosProfile::Durability::kVolatile;
  qos.history_depth = 1;
  return qos;
}

QosProfile StateQos() {
  QosProfile qos;
  qos.reliability = QosProfile::Reliability::kReliable;
  qos.durability = QosProfile::Durability::kTransientLocal;
  qos.history_depth = 1;
  return qos;
}

// Writer

template <typename Message>
Writer<Message>::Writer(std::string topic_name, internal::Entity topic, internal::Entity writer)
    : topic_name_(std::move(topic_name)), topic_(std::move(topic)), writer_(std::move(writer)) {}

template <typename Message>
Result<Writer<Message>> Writer<Message>::Create(const Participant& participant, const std::string& topic_name,
                                                const QosProfile& qos) {
  PRESIGHT_TRY(qos.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(internal::Entity topic, CreateTopic<Message>(participant, topic_name));
  const QosPointer dds_qos = ToDdsQos(qos);
  internal::Entity writer(dds_create_writer(participant.handle(), topic.get(), dds_qos.get(), nullptr));
  if (writer.get() < 0) return DdsError("dds_create_writer", topic_name, writer.release());
  return Writer(topic_name, std::move(topic), std::move(writer));
}

template <typename Message>
Status Writer<Message>::Write(const Message& message) {
  if (auto valid = Validate(message); !valid)
    return valid.error().WithContext(fmt::format("writing '{}'", topic_name_));
  typename internal::Wire<Message>::Sample sample{};
  internal::Scratch scratch;
  if (auto wire = internal::Wire<Message>::ToWire(message, sample, scratch); !wire) {
    return wire.error().WithContext(fmt::format("writing '{}'", topic_name_));
  }
  const dds_return_t rc = dds_write(writer_.get(), &sample);
  if (rc < 0) return DdsError("dds_write", topic_name_, rc);
  return OkStatus();
}

template <typename Message>
Result<MatchedStatus> Writer<Message>::Matched() const {
  dds_publication_matched_status_t status{};
  const dds_return_t rc = dds_get_publication_matched_status(writer_.get(), &status);
  if (rc < 0) return DdsError("dds_get_publication_matched_status", topic_name_, rc);
  return MatchedStatus{status.current_count, status.total_count};
}

template <typename Message>
Result<DeadlineMissedStatus> Writer<Message>::OfferedDeadlineMissed() const {
  dds_offered_deadline_missed_status_t status{};
  const dds_return_t rc = dds_get_offered_deadline_missed_status(writer_.get(), &status);
  if (rc < 0) return DdsError("dds_get_offered_deadline_missed_status", topic_name_, rc);
  return DeadlineMissedStatus{status.total_count, status.total_count_change};
}

template <typename Message>
Status Writer<Message>::WaitForReaders(uint32_t count, Duration timeout) const {
  return WaitForStatus(
      writer_.get(), DDS_PUBLICATION_MATCHED_STATUS,
      [&]() -> Result<bool> {
        PRESIGHT_ASSIGN_OR_RETURN(const MatchedStatus matched, Matched());
        return matched.current_count >= count;
      },
      timeout, topic_name_, fmt::format("{} matched reader(s)", count));
}

template <typename Message>
Status Writer<Message>::WaitForAcknowledgments(Duration timeout) const {
  const dds_return_t rc = dds_wait_for_acks(writer_.get(), Nanoseconds(timeout));
  if (rc < 0) return DdsError("dds_wait_for_acks", topic_name_, rc);
  return OkStatus();
}

// Reader

template <typename Message>
Reader<Message>::Reader(std::string topic_name, internal::Entity topic, internal::Entity reader,
                        internal::Entity waitset, internal::Entity read_condition)
    : topic_name_(std::move(topic_name)),
      topic_(std::move(topic)),
      reader_(std::move(reader)),
      waitset_(std::move(waitset)),
      read_condition_(std::move(read_condition)) {}

template <typename Message>
Result<Reader<Message>> Reader<Message>::Create(const Participant& participant, const std::string& topic_name,
                                                const QosProfile& qos) {
  PRESIGHT_TRY(qos.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(internal::Entity topic, CreateTopic<Message>(participant, topic_name));
  const QosPointer dds_qos = ToDdsQos(qos);
  internal::Entity reader(dds_create_reader(participant.handle(), topic.get(), dds_qos.get(), nullptr));
  if (reader.get() < 0) return DdsError("dds_create_reader", topic_name, reader.release());
  internal::Entity waitset(dds_create_waitset(participant.handle()));
  if (waitset.get() < 0) return DdsError("dds_create_waitset", topic_name, waitset.release());
  internal::Entity condition(dds_create_readcondition(reader.get(), DDS_ANY_STATE));
  if (condition.get() < 0) return DdsError("dds_create_readcondition", topic_name, condition.release());
  const dds_return_t rc = dds_waitset_attach(waitset.get(), condition.get(), reader.get());
  if (rc < 0) return DdsError("dds_waitset_attach", topic_name, rc);
  return Reader(topic_name, std::move(topic), std::move(reader), std::move(waitset), std::move(condition));
}

template <typename Message>
Result<Taken<Message>> Reader<Message>::Collect(Duration timeout, std::size_t max_samples, bool take) {
  PRESIGHT_CHECK(max_samples > 0, "Take/Read of zero samples");
  if (timeout > Duration::zero()) {
    const dds_return_t rc = dds_waitset_wait(waitset_.get(), nullptr, 0, Nanoseconds(timeout));
    if (rc < 0) return DdsError("dds_waitset_wait", topic_name_, rc);
  }
  std::vector<void*> buffers(max_samples, nullptr);
  std::vector<dds_sample_info_t> infos(max_samples);
  const auto count = static_cast<uint32_t>(max_samples);
  const dds_return_t n = take ? dds_take(reader_.get(), buffers.data(), infos.data(), count, count)
                              : dds_read(reader_.get(), buffers.data(), infos.data(), count, count);
  if (n < 0) return DdsError(take ? "dds_take" : "dds_read", topic_name_, n);
  Taken<Message> taken;
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[i].valid_data) continue;  // a dispose or unregister notice, no data
    using Sample = typename internal::Wire<Message>::Sample;
    auto message = internal::Wire<Message>::FromWire(*static_cast<const Sample*>(buffers[i]));
    if (!message) {
      taken.rejected.push_back(message.error().WithContext(fmt::format("sample on '{}'", topic_name_)));
      continue;
    }
    if (auto valid = Validate(*message); !valid) {
      taken.rejected.push_back(valid.error().WithContext(fmt::format("sample on '{}'", topic_name_)));
      continue;
    }
    taken.samples.push_back(std::move(*message));
  }
  if (n > 0) {
    const dds_return_t rc = dds_return_loan(reader_.get(), buffers.data(), n);
    if (rc < 0) return DdsError("dds_return_loan", topic_name_, rc);
  }
  return taken;
}

template <typename Message>
Result<Taken<Message>> Reader<Message>::Take(Duration timeout, std::size_t max_samples) {
  return Collect(timeout, max_samples, /*take=*/true);
}

template <typename Message>
Result<Taken<Message>> Reader<Message>::Read(Duration timeout, std::size_t max_samples) {
  return Collect(timeout, max_samples, /*take=*/false);
}

template <typename Message>
Result<MatchedStatus> Reader<Message>::Matched() const {
  dds_subscription_matched_status_t status{};
  const dds_return_t rc = dds_get_subscription_matched_status(reader_.get(), &status);
  if (rc < 0) return DdsError("dds_get_subscription_matched_status", topic_name_, rc);
  return MatchedStatus{status.current_count, status.total_count};
}

template <typename Message>
Result<DeadlineMissedStatus> Reader<Message>::RequestedDeadlineMissed() const {
  dds_requested_deadline_missed_status_t status{};
  const dds_return_t rc = dds_get_requested_deadline_missed_status(reader_.get(), &status);
  if (rc < 0) return DdsError("dds_get_requested_deadline_missed_status", topic_name_, rc);
  return DeadlineMissedStatus{status.total_count, status.total_count_change};
}

template <typename Message>
Result<LivelinessStatus> Reader<Message>::Liveliness() const {
  dds_liveliness_changed_status_t status{};
  const dds_return_t rc = dds_get_liveliness_changed_status(reader_.get(), &status);
  if (rc < 0) return DdsError("dds_get_liveliness_changed_status", topic_name_, rc);
  return LivelinessStatus{status.alive_count, status.not_alive_count};
}

template <typename Message>
Status Reader<Message>::WaitForWriters(uint32_t count, Duration timeout) const {
  return WaitForStatus(
      reader_.get(), DDS_SUBSCRIPTION_MATCHED_STATUS,
      [&]() -> Result<bool> {
        PRESIGHT_ASSIGN_OR_RETURN(const MatchedStatus matched, Matched());
        return matched.current_count >= count;
      },
      timeout, topic_name_, fmt::format("{} matched writer(s)", count));
}

template <typename Message>
Status Reader<Message>::WaitForDeadlineMissed(uint32_t total_count, Duration timeout) const {
  return WaitForStatus(
      reader_.get(), DDS_REQUESTED_DEADLINE_MISSED_STATUS,
      [&]() -> Result<bool> {
        PRESIGHT_ASSIGN_OR_RETURN(const DeadlineMissedStatus missed, RequestedDeadlineMissed());
        return missed.total_count >= total_count;
      },
      timeout, topic_name_, fmt::format("{} missed deadline(s)", total_count));
}

template <typename Message>
Status Reader<Message>::WaitForLiveliness(uint32_t alive_count, Duration timeout) const {
  return WaitForStatus(
      reader_.get(), DDS_LIVELINESS_CHANGED_STATUS,
      [&]() -> Result<bool> {
        PRESIGHT_ASSIGN_OR_RETURN(const LivelinessStatus liveliness, Liveliness());
        return liveliness.alive_count == alive_count;
      },
      timeout, topic_name_, fmt::format("liveliness change to {} alive writer(s)", alive_count));
}

#define PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(Message) \
  template class Writer<Message>;                    \
  template class Reader<Message>;
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(JointStateMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(ImageMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(CompressedImageMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(CameraInfoMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(PoseStampedMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(SetpointMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(TaskRequestMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(TaskStatusMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(ClockSyncMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(AccuracyMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(ImageReceiptMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(SiteStatusMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(ModelUpdateMessage)
PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS(TexturePatchMessage)
#undef PRESIGHT_TRANSPORT_DEFINE_ENDPOINTS

}  // namespace presight::transport
