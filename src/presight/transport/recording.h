// Recordings: every message of a session, with the time it was received, in one SQLite file.
//
// A Recorder appends rows (topic, type name, received site time, payload) to a new file; a Recording
// reads them back, per topic in the order they were appended, for offline evaluation
// (`presight eval --replay FILE`). The file is an SQLite 3 database (docs/transport.md, "Recording"):
//
//   PRAGMA application_id = 0x50525352 ("PRSR"), PRAGMA user_version = 1 (the format version)
//   metadata(key TEXT PRIMARY KEY, value TEXT)          e.g. "session" = the configuration as JSON
//   messages(id INTEGER PRIMARY KEY, topic TEXT, type TEXT, received_ns INTEGER, payload BLOB)
//
// The type name is ROS 2's ("sensor_msgs/msg/JointState", "presight_msgs/msg/Setpoint"). The payload
// is presight's own compact binary encoding of the message struct (little-endian, versioned by its
// first byte, lengths checked on decoding): a header stamp as int64 nanoseconds, then the fields in
// the order of messages.h, strings and arrays as a uint32 count followed by the elements. Byte arrays
// (image data) are copied once into the row and once out of it, no more.
//
//   PRESIGHT_ASSIGN_OR_RETURN(Recorder recorder, Recorder::Create("session.presight", {{"session", json}}));
//   PRESIGHT_TRY(recorder.Append(kJointStateTopic, received, joint_state));
//   ...
//   PRESIGHT_ASSIGN_OR_RETURN(const Recording recording, Recording::Open("session.presight"));
//   PRESIGHT_ASSIGN_OR_RETURN(auto states, recording.Read<JointStateMessage>(kJointStateTopic));
//
// Durability: Append batches rows in one transaction, committed by Flush, by the destructor, and by
// the next Append once the batch is kRecorderFlushRows rows, kRecorderFlushBytes bytes or
// kRecorderFlushInterval old (monotonic time). A process that crashes loses at most that batch; the
// file itself stays consistent (SQLite's rollback journal, synchronous=NORMAL, a 16 MiB page cache so
// that a batch stays in memory until its commit). Rows are appended at the end of the file, which a
// rollback journal need not copy: the bench measured a third of the CPU time per 40 kB row of a
// write-ahead log, which writes every page twice. A closed recording is one file (the journal
// beside it is removed when the Recorder is destroyed).
//
// A recording file is outside input: a file that is not a presight recording, a truncated or garbled
// payload, or a Read with the wrong message type for a topic gives an Error naming the file, the
// topic and the row; every decoded message also passes its messages.h Validate.
//
// Types: Append and Read exist for the message structs of messages.h (JointStateMessage,
// ImageMessage, CompressedImageMessage, CameraInfoMessage, PoseStampedMessage, SetpointMessage,
// TaskRequestMessage, TaskStatusMessage, ClockSyncMessage, AccuracyMessage, ImageReceiptMessage,
// SiteStatusMessage, ModelUpdateMessage, TexturePatchMessage), instantiated in recording.cc; no SQLite header is
// included here.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "presight/transport/messages.h"
#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::transport {

// The batch limits of Recorder (see above).
inline constexpr std::size_t kRecorderFlushRows = 1000;
inline constexpr std::size_t kRecorderFlushBytes = 8u << 20;
inline constexpr Duration kRecorderFlushInterval = std::chrono::milliseconds(500);

// The format version this code writes and reads (PRAGMA user_version of the file).
inline constexpr int kRecordingFormatVersion = 1;

// One message of a recording with the site time it was received at.
template <typename Message>
struct Recorded {
  SiteTime received;
  Message message;
};

// One topic of a recording: its name, the ROS 2 type name of its messages, how many there are.
struct TopicSummary {
  std::string topic;
  std::string type;
  int64_t count = 0;
};

// The ROS 2 type name a message struct is recorded under, e.g. "sensor_msgs/msg/JointState".
template <typename Message>
std::string_view RecordedTypeName();

namespace internal {
struct RecorderState;
struct RecordingState;
}  // namespace internal

// Writes a recording. Move-only; one thread at a time.
class Recorder {
 public:
  // Creates the recording file `path` with `metadata` (key/value text, e.g. the session
  // configuration as JSON). An existing file is refused (kRefused, naming it) unless `overwrite`,
  // which replaces it (and any SQLite journal files beside it). Errors: kIo when the file cannot be
  // created or written, with SQLite's message.
  static Result<Recorder> Create(const std::string& path, const std::map<std::string, std::string>& metadata,
                                 bool overwrite = false);

  Recorder(Recorder&& other) noexcept;
  Recorder& operator=(Recorder&& other) noexcept;
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  // Flushes (an error is logged) and closes the file.
  ~Recorder();

  // Appends `message` (received at site time `received`) on `topic` (non-empty). The row is durable
  // after the next Flush (or automatic commit, see above). Errors: the message's Validate error
  // (kInvalidArgument, naming the topic), kInvalidArgument for an empty topic, kIo from SQLite.
  template <typename Message>
  Status Append(std::string_view topic, SiteTime received, const Message& message);

  // Adds or replaces one metadata entry (committed with the current batch). Error kIo.
  Status SetMetadata(const std::string& key, const std::string& value);

  // Commits every row appended so far. Error kIo.
  Status Flush();

  const std::string& path() const;
  // Rows appended by this Recorder (committed or not).
  int64_t rows_appended() const;

 private:
  explicit Recorder(std::unique_ptr<internal::RecorderState> state);
  Status AppendPayload(std::string_view topic, std::string_view type, SiteTime received);

  std::unique_ptr<internal::RecorderState> state_;
};

// Reads a recording. Read-only; const member functions may be called from one thread at a time.
class Recording {
 public:
  // Opens `path` read-only. Errors: kNotFound for a missing file; kParse when it is not an SQLite
  // database or not a presight recording (another application id), or has a format version this
  // code does not read; kIo for other SQLite failures.
  static Result<Recording> Open(const std::string& path);

  Recording(Recording&& other) noexcept;
  Recording& operator=(Recording&& other) noexcept;
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;
  ~Recording();

  const std::string& path() const;
  // The metadata, read when the recording was opened.
  const std::map<std::string, std::string>& metadata() const;

  // The topics with their type and message count, in the order of their first message. A topic
  // whose rows carry several types is listed once per type. Error kIo.
  Result<std::vector<TopicSummary>> Topics() const;

  // Every message of `topic`, in the order appended (empty for a topic not in the recording).
  // Errors (naming the file, the topic and the row id): kInvalidArgument when a row of the topic
  // holds another type than Message; kParse for a payload that is truncated, has trailing bytes or
  // an unknown encoding version; the message's Validate error; kIo from SQLite.
  template <typename Message>
  Result<std::vector<Recorded<Message>>> Read(std::string_view topic) const;

 private:
  explicit Recording(std::unique_ptr<internal::RecordingState> state);

  std::unique_ptr<internal::RecordingState> state_;
};

#define PRESIGHT_TRANSPORT_DECLARE_RECORDING(Message)                                           \
  template <>                                                                                   \
  std::string_view RecordedTypeName<Message>();                                                 \
  extern template Status Recorder::Append<Message>(std::string_view, SiteTime, const Message&); \
  extern template Result<std::vector<Recorded<Message>>> Recording::Read<Message>(std::string_view) const;
PRESIGHT_TRANSPORT_DECLARE_RECORDING(JointStateMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(ImageMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(CompressedImageMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(CameraInfoMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(PoseStampedMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(SetpointMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(TaskRequestMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(TaskStatusMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(ClockSyncMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(AccuracyMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(ImageReceiptMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(SiteStatusMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(ModelUpdateMessage)
PRESIGHT_TRANSPORT_DECLARE_RECORDING(TexturePatchMessage)
#undef PRESIGHT_TRANSPORT_DECLARE_RECORDING

}  // namespace presight::transport
