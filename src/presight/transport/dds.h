// A small C++ layer over the C API of Eclipse Cyclone DDS 0.10: participants, typed writers and
// readers of the messages in messages.h, QoS profiles, waiting with timeouts, and status queries.
//
//   auto participant = Participant::Create(42, LoopbackConfiguration());
//   auto writer = Writer<JointStateMessage>::Create(*participant, "rt/joint_states", StateQos());
//   auto reader = Reader<JointStateMessage>::Create(*participant, "rt/joint_states", StateQos());
//   PRESIGHT_TRY(writer->Write(message));
//   auto taken = reader->Take(std::chrono::milliseconds(100));   // waits up to 100 ms for data
//
// Every failure of the C API becomes an Error carrying the call, the topic and Cyclone's own text
// (dds_strretcode) and code, e.g. "dds_create_writer on 'rt/joint_states': Not Allowed By Security (-13)".
//
// Ownership: each object owns its DDS entities (RAII, move-only) and deletes them when destroyed. A
// Participant must outlive the writers, readers and clock-sync endpoints made from it.
//
// Types: Writer<T> and Reader<T> exist for the message structs of messages.h (JointStateMessage,
// ImageMessage, CompressedImageMessage, CameraInfoMessage, PoseStampedMessage, SetpointMessage,
// TaskRequestMessage, TaskStatusMessage, ClockSyncMessage, AccuracyMessage, ImageReceiptMessage,
// SiteStatusMessage, ModelUpdateMessage, TexturePatchMessage); the generated types and
// the Cyclone headers stay inside the transport library.
//
// Topic names follow ROS 2: "rt/<name>" for a ROS topic "/<name>", so ROS 2 nodes on the Cyclone RMW
// see the standard messages (docs/transport.md lists presight's topics).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "presight/transport/messages.h"
#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::transport {

// A Cyclone DDS XML configuration that keeps all traffic on the loopback interface: the "lo"
// interface, no multicast, unicast discovery to the peer 127.0.0.1, an automatic participant index
// (without it, several processes on loopback never discover each other), participant announcements
// every second (processes starting together meet within a second, not the default 30 s) and UDP
// datagrams of up to 65000 bytes (loopback's MTU is 64 KiB, so large messages go in far fewer
// fragments). Processes on this machine that use it (and the same domain id) see each other; nothing
// outside the machine does.
std::string LoopbackConfiguration();

namespace internal {

// One DDS entity handle, deleted on destruction (move-only). 0 means none.
class Entity {
 public:
  Entity() = default;
  explicit Entity(int32_t handle) : handle_(handle) {}
  Entity(Entity&& other) noexcept : handle_(other.release()) {}
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity();

  int32_t get() const { return handle_; }
  int32_t release() {
    const int32_t h = handle_;
    handle_ = 0;
    return h;
  }

 private:
  int32_t handle_ = 0;
};

}  // namespace internal

// A domain participant. Domain ids 0..230 (Cyclone's default port mapping).
class Participant {
 public:
  // Joins domain `domain_id`. With a non-empty `config_xml` (a Cyclone XML configuration such as
  // LoopbackConfiguration()) the process's domain instance is created with it; participants of one
  // process on one domain share that instance, so a later participant must pass the same
  // configuration (or an empty one, meaning "whatever is there"). An empty configuration on a domain
  // not yet created uses Cyclone's defaults (or the CYCLONEDDS_URI environment variable). Errors:
  // kInvalidArgument for a domain id out of range or a configuration different from the one the
  // domain was created with; kUnavailable with Cyclone's message when the domain or participant
  // cannot be created (e.g. a malformed configuration).
  static Result<Participant> Create(uint32_t domain_id, const std::string& config_xml = "");

  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&& other) noexcept;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  ~Participant();

  uint32_t domain_id() const { return domain_id_; }
  int32_t handle() const { return participant_.get(); }

 private:
  Participant(uint32_t domain_id, internal::Entity participant);
  void Release();

  uint32_t domain_id_ = 0;
  internal::Entity participant_;
};

// The QoS of one topic's writers and readers. Both ends of a topic use the same profile (a reader's
// requested deadline must be no shorter than the writer's offered one, reliability and durability no
// stronger, for them to match).
struct QosProfile {
  enum class Reliability { kBestEffort, kReliable };
  enum class Durability { kVolatile, kTransientLocal };
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  // Keep the last `history_depth` samples; 0 keeps all (reliable delivery of every sample, bounded
  // by the writer blocking up to max_blocking_time when the reader is slow).
  int history_depth = 1;
  // A sample at least this often, or the deadline-missed status counts a miss.
  std::optional<Duration> deadline;
  // Automatic liveliness: a writer that has not been heard of for this long is "not alive".
  std::optional<Duration> liveliness_lease;
  // How long a reliable Write may block when the history is full of unacknowledged samples.
  Duration max_blocking_time = std::chrono::milliseconds(100);

  // Checks ranges: depth >= 0, durations positive. The error names the field.
  Status Validate() const;
};

// Setpoint stream: best effort (a late setpoint is worthless, never retransmit), keep-last 8,
// volatile, with `deadline` (the robot must hear from the operator this often) and a liveliness
// lease of four deadlines.
QosProfile SetpointQos(Duration deadline = std::chrono::milliseconds(100));
// Commands (task requests, task status): reliable, keep all (`history_depth` 0) or keep-last N,
// volatile (a restarted site must not run requests made before it joined).
QosProfile CommandQos(int history_depth = 0);
// Camera images: best effort, keep-last 1 (only the newest image matters), volatile.
QosProfile ImageQos();
// State (joint states, camera info, poses, accuracy): reliable, keep-last 1, transient-local (a
// reader that joins late gets the latest state at once).
QosProfile StateQos();

// Matched remote endpoints of a writer (its readers) or a reader (its writers).
struct MatchedStatus {
  uint32_t current_count = 0;  // matched now
  uint32_t total_count = 0;    // ever matched
};

// Deadline misses of a writer (offered) or a reader (requested), per instance and period.
struct DeadlineMissedStatus {
  uint32_t total_count = 0;
  int32_t total_count_change = 0;  // since the previous query
};

// Liveliness of the writers a reader is matched with.
struct LivelinessStatus {
  uint32_t alive_count = 0;
  uint32_t not_alive_count = 0;
};

// A writer of Message on one topic.
template <typename Message>
class Writer {
 public:
  // Creates the topic (type from Message) and a writer with `qos` in `participant`. Errors:
  // kInvalidArgument for an invalid profile or an empty topic name; kUnavailable with Cyclone's text.
  static Result<Writer> Create(const Participant& participant, const std::string& topic_name, const QosProfile& qos);

  // Validates (messages.h) and publishes `message`. Errors: the validation error; kOutOfRange for a
  // stamp ROS time cannot hold; kTimeout when a reliable writer stayed blocked past
  // max_blocking_time; kUnavailable for other DDS failures.
  Status Write(const Message& message);

  // Waits until at least `count` readers are matched. Error kTimeout, naming the topic and count.
  Status WaitForReaders(uint32_t count, Duration timeout) const;
  // Waits until every matched reliable reader has acknowledged all samples written. Error kTimeout.
  Status WaitForAcknowledgments(Duration timeout) const;

  Result<MatchedStatus> Matched() const;
  Result<DeadlineMissedStatus> OfferedDeadlineMissed() const;

  const std::string& topic_name() const { return topic_name_; }

 private:
  Writer(std::string topic_name, internal::Entity topic, internal::Entity writer);

  std::string topic_name_;
  internal::Entity topic_;
  internal::Entity writer_;
};

// What one Take or Read returned: the samples that passed validation, in arrival order, and an error
// for each sample that did not (the sample itself is dropped).
template <typename Message>
struct Taken {
  std::vector<Message> samples;
  std::vector<Error> rejected;
};

// A reader of Message on one topic. Writes may come from any thread; a Reader's Take, Read and Wait*
// calls from one thread at a time.
template <typename Message>
class Reader {
 public:
  // Creates the topic and a reader with `qos`. Errors as Writer::Create.
  static Result<Reader> Create(const Participant& participant, const std::string& topic_name, const QosProfile& qos);

  // Waits up to `timeout` (0: not at all) for data, then takes (removes) up to `max_samples` samples.
  // Nothing arriving in time is not an error: both lists come back empty. A received sample that is
  // malformed or fails validation goes to `rejected` with a message naming the topic and the fault.
  // Errors: kUnavailable for DDS failures.
  Result<Taken<Message>> Take(Duration timeout, std::size_t max_samples = 256);
  // As Take, but leaves the samples in the reader's cache: a later Read returns them again.
  Result<Taken<Message>> Read(Duration timeout, std::size_t max_samples = 256);

  // Waits until at least `count` writers are matched. Error kTimeout.
  Status WaitForWriters(uint32_t count, Duration timeout) const;
  // Waits until the requested-deadline-missed total count is at least `total_count`. Error kTimeout.
  Status WaitForDeadlineMissed(uint32_t total_count, Duration timeout) const;
  // Waits until exactly `alive_count` matched writers are alive (more after a writer appears, fewer
  // after one stops asserting liveliness for a lease). Error kTimeout.
  Status WaitForLiveliness(uint32_t alive_count, Duration timeout) const;

  Result<MatchedStatus> Matched() const;
  Result<DeadlineMissedStatus> RequestedDeadlineMissed() const;
  Result<LivelinessStatus> Liveliness() const;

  const std::string& topic_name() const { return topic_name_; }

 private:
  Reader(std::string topic_name, internal::Entity topic, internal::Entity reader, internal::Entity waitset,
         internal::Entity read_condition);
  Result<Taken<Message>> Collect(Duration timeout, std::size_t max_samples, bool take);

  std::string topic_name_;
  internal::Entity topic_;
  internal::Entity reader_;
  internal::Entity waitset_;
  internal::Entity read_condition_;
};

#define PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(Message) \
  extern template class Writer<Message>;              \
  extern template class Reader<Message>;
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(JointStateMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(ImageMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(CompressedImageMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(CameraInfoMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(PoseStampedMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(SetpointMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(TaskRequestMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(TaskStatusMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(ClockSyncMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(AccuracyMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(ImageReceiptMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(SiteStatusMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(ModelUpdateMessage)
PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS(TexturePatchMessage)
#undef PRESIGHT_TRANSPORT_DECLARE_ENDPOINTS

}  // namespace presight::transport
