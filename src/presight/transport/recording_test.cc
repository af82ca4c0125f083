#include "presight/transport/recording.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "presight/testing/testing.h"
#include "presight/transport/topics.h"

namespace presight::transport {
namespace {

SiteTime At(int64_t ns) {
  return SiteTime(Duration(ns));
}

Header MakeHeader(int64_t ns, const std::string& frame) {
  return Header{At(ns), frame};
}

void ExpectSame(const Header& a, const Header& b) {
  EXPECT_EQ(a.stamp, b.stamp);
  EXPECT_EQ(a.frame_id, b.frame_id);
}

// One message of every type, with every field away from its default.
JointStateMessage MakeJointState() {
  JointStateMessage m;
  m.header = MakeHeader(1'500'000'123, "base");
  m.names = {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"};
  m.positions = {0.1, -0.2, 0.3, -1e-300, 5.5, std::numeric_limits<double>::max()};
  m.velocities = {1, 2, 3, 4, 5, 6};
  m.efforts = {};
  return m;
}
void ExpectSame(const JointStateMessage& a, const JointStateMessage& b) {
  ExpectSame(a.header, b.header);
  EXPECT_EQ(a.names, b.names);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.velocities, b.velocities);
  EXPECT_EQ(a.efforts, b.efforts);
}

ImageMessage MakeImage() {
  ImageMessage m;
  m.header = MakeHeader(-7, "camera");  // before the epoch: signed times survive
  m.width = 5;
  m.height = 3;
  m.encoding = "mono16";
  m.is_bigendian = true;
  m.step = 12;  // padded rows
  m.data.resize(36);
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<uint8_t>(i * 7);
  return m;
}
void ExpectSame(const ImageMessage& a, const ImageMessage& b) {
  ExpectSame(a.header, b.header);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.encoding, b.encoding);
  EXPECT_EQ(a.is_bigendian, b.is_bigendian);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.data, b.data);
}

CompressedImageMessage MakeCompressedImage() {
  CompressedImageMessage m;
  m.header = MakeHeader(42, "camera");
  m.format = "jpeg";
  m.data = {0xff, 0xd8, 0x00, 0x01, 0xff, 0xd9};
  return m;
}
void ExpectSame(const CompressedImageMessage& a, const CompressedImageMessage& b) {
  ExpectSame(a.header, b.header);
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.data, b.data);
}

CameraInfoMessage MakeCameraInfo() {
  CameraInfoMessage m;
  m.header = MakeHeader(3, "camera");
  m.width = 640;
  m.height = 480;
  m.distortion_model = "plumb_bob";
  m.d = {-0.1, 0.01, 0.001, -0.002, 0.0003};
  for (int i = 0; i < 9; ++i) m.k[i] = i + 0.5;
  for (int i = 0; i < 9; ++i) m.r[i] = -i;
  for (int i = 0; i < 12; ++i) m.p[i] = i * 1.25;
  m.binning_x = 2;
  m.binning_y = 3;
  m.roi = {1, 2, 30, 40, true};
  return m;
}
void ExpectSame(const CameraInfoMessage& a, const CameraInfoMessage& b) {
  ExpectSame(a.header, b.header);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.distortion_model, b.distortion_model);
  EXPECT_EQ(a.d, b.d);
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(a.r, b.r);
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.binning_x, b.binning_x);
  EXPECT_EQ(a.binning_y, b.binning_y);
  EXPECT_EQ(a.roi.x_offset, b.roi.x_offset);
  EXPECT_EQ(a.roi.y_offset, b.roi.y_offset);
  EXPECT_EQ(a.roi.height, b.roi.height);
  EXPECT_EQ(a.roi.width, b.roi.width);
  EXPECT_EQ(a.roi.do_rectify, b.roi.do_rectify);
}

PoseStampedMessage MakePose() {
  PoseStampedMessage m;
  m.header = MakeHeader(9, "world");
  m.position = {1.0, -2.0, 3.5};
  m.orientation_xyzw = {0.0, std::sqrt(0.5), 0.0, std::sqrt(0.5)};
  return m;
}
void ExpectSame(const PoseStampedMessage& a, const PoseStampedMessage& b) {
  ExpectSame(a.header, b.header);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.orientation_xyzw, b.orientation_xyzw);
}

SetpointMessage MakeSetpoint() {
  SetpointMessage m;
  m.sequence_number = std::numeric_limits<uint64_t>::max();
  m.site_time = At(123456789);
  m.positions = {1, 2, 3, 4, 5, 6};
  m.velocities = {0, 0, 0, 0, 0, -0.0};
  m.accelerations = {-1, -2, -3, -4, -5, -6};
  return m;
}
void ExpectSame(const SetpointMessage& a, const SetpointMessage& b) {
  EXPECT_EQ(a.sequence_number, b.sequence_number);
  EXPECT_EQ(a.site_time, b.site_time);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.velocities, b.velocities);
  EXPECT_TRUE(std::signbit(b.velocities[5]));
  EXPECT_EQ(a.accelerations, b.accelerations);
}

TaskRequestMessage MakeTaskRequest() {
  return TaskRequestMessage{17, "disassemble", {"motor", "", "with spaces and \xc3\xa9"}};
}
void ExpectSame(const TaskRequestMessage& a, const TaskRequestMessage& b) {
  EXPECT_EQ(a.sequence_number, b.sequence_number);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.arguments, b.arguments);
}

TaskStatusMessage MakeTaskStatus() {
  return TaskStatusMessage{17, TaskState::kRefused, "workspace limit"};
}
void ExpectSame(const TaskStatusMessage& a, const TaskStatusMessage& b) {
  EXPECT_EQ(a.acknowledged_sequence, b.acknowledged_sequence);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.message, b.message);
}

ClockSyncMessage MakeClockSync() {
  return ClockSyncMessage{3, 4, 100, 200, 300, std::numeric_limits<int64_t>::max()};
}
void ExpectSame(const ClockSyncMessage& a, const ClockSyncMessage& b) {
  EXPECT_EQ(a.client_id, b.client_id);
  EXPECT_EQ(a.sequence_number, b.sequence_number);
  EXPECT_EQ(a.t0_ns, b.t0_ns);
  EXPECT_EQ(a.t1_ns, b.t1_ns);
  EXPECT_EQ(a.t2_ns, b.t2_ns);
  EXPECT_EQ(a.t3_ns, b.t3_ns);
}

AccuracyMessage MakeAccuracy() {
  return AccuracyMessage{At(5), std::numeric_limits<double>::infinity(), -0.25, {1, 7, 4000000000u}};
}
void ExpectSame(const AccuracyMessage& a, const AccuracyMessage& b) {
  EXPECT_EQ(a.site_time, b.site_time);
  EXPECT_EQ(a.psnr, b.psnr);
  EXPECT_EQ(a.ssim, b.ssim);
  EXPECT_EQ(a.changed_part_ids, b.changed_part_ids);
}

ImageReceiptMessage MakeImageReceipt() {
  return ImageReceiptMessage{At(1000), At(501000), 41234};
}
void ExpectSame(const ImageReceiptMessage& a, const ImageReceiptMessage& b) {
  EXPECT_EQ(a.image_time, b.image_time);
  EXPECT_EQ(a.received_time, b.received_time);
  EXPECT_EQ(a.bytes, b.bytes);
}

SiteStatusMessage MakeSiteStatus() {
  return SiteStatusMessage{At(77), "position", true, 12345, 6, 2, "armed by operator"};
}
void ExpectSame(const SiteStatusMessage& a, const SiteStatusMessage& b) {
  EXPECT_EQ(a.site_time, b.site_time);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.armed, b.armed);
  EXPECT_EQ(a.last_setpoint, b.last_setpoint);
  EXPECT_EQ(a.setpoints_refused, b.setpoints_refused);
  EXPECT_EQ(a.deadman_stops, b.deadman_stops);
  EXPECT_EQ(a.message, b.message);
}

ModelUpdateMessage MakeModelUpdate() {
  return ModelUpdateMessage{At(5), "motor", "table", {0.1, 0.2, 0.3}, {0.0, 0.0, 0.6, 0.8}, 0.002, 0.017, "stereo"};
}
void ExpectSame(const ModelUpdateMessage& a, const ModelUpdateMessage& b) {
  EXPECT_EQ(a.site_time, b.site_time);
  EXPECT_EQ(a.object, b.object);
  EXPECT_EQ(a.parent, b.parent);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.orientation_xyzw, b.orientation_xyzw);
  EXPECT_EQ(a.position_sigma, b.position_sigma);
  EXPECT_EQ(a.angle_sigma, b.angle_sigma);
  EXPECT_EQ(a.source, b.source);
}

TexturePatchMessage MakeTexturePatch() {
  return TexturePatchMessage{At(6), 3, 10, 20, 4, 2, "jpeg", {255, 216, 1}};
}
void ExpectSame(const TexturePatchMessage& a, const TexturePatchMessage& b) {
  EXPECT_EQ(a.site_time, b.site_time);
  EXPECT_EQ(a.part_id, b.part_id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.data, b.data);
}

std::string RecordingPath(const std::string& name = "session.presight") {
  return testing::TempDir() + "/" + name;
}

// Runs `sql` on the file directly, as a damaged or foreign file would hold it.
void ExecuteOnFile(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  EXPECT_EQ(rc, SQLITE_OK) << (message != nullptr ? message : "");
  sqlite3_free(message);
  sqlite3_close(db);
}

template <typename Message>
void AppendTwice(Recorder& recorder, const std::string& topic, const Message& message) {
  ASSERT_TRUE(recorder.Append(topic, At(10), message).ok());
  ASSERT_TRUE(recorder.Append(topic, At(20), message).ok());
}

template <typename Message>
void ExpectTwice(const Recording& recording, const std::string& topic, const Message& expected) {
  SCOPED_TRACE(topic);
  auto read = recording.Read<Message>(topic);
  ASSERT_TRUE(read.ok()) << read.error().message();
  ASSERT_EQ(read->size(), 2u);
  EXPECT_EQ((*read)[0].received, At(10));
  EXPECT_EQ((*read)[1].received, At(20));
  ExpectSame(expected, (*read)[0].message);
  ExpectSame(expected, (*read)[1].message);
}

TEST(RecordingTest, EveryMessageTypeRoundTrips) {
  const std::string path = RecordingPath();
  {
    auto recorder = Recorder::Create(path, {});
    ASSERT_TRUE(recorder.ok()) << recorder.error().message();
    AppendTwice(*recorder, kJointStateTopic, MakeJointState());
    AppendTwice(*recorder, kCameraImageTopic, MakeImage());
    AppendTwice(*recorder, kCameraCompressedTopic, MakeCompressedImage());
    AppendTwice(*recorder, kCameraInfoTopic, MakeCameraInfo());
    AppendTwice(*recorder, kToolPoseTopic, MakePose());
    AppendTwice(*recorder, kSetpointTopic, MakeSetpoint());
    AppendTwice(*recorder, kTaskRequestTopic, MakeTaskRequest());
    AppendTwice(*recorder, kTaskStatusTopic, MakeTaskStatus());
    AppendTwice(*recorder, "rt/presight/clock_sync/ping", MakeClockSync());
    AppendTwice(*recorder, kAccuracyTopic, MakeAccuracy());
    AppendTwice(*recorder, kImageReceiptTopic, MakeImageReceipt());
    AppendTwice(*recorder, kSiteStatusTopic, MakeSiteStatus());
    AppendTwice(*recorder, kModelUpdateTopic, MakeModelUpdate());
    AppendTwice(*recorder, kTexturePatchTopic, MakeTexturePatch());
    EXPECT_EQ(recorder->rows_appended(), 28);
    ASSERT_TRUE(recorder->Flush().ok());
  }
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok()) << recording.error().message();
  ExpectTwice(*recording, kJointStateTopic, MakeJointState());
  ExpectTwice(*recording, kCameraImageTopic, MakeImage());
  ExpectTwice(*recording, kCameraCompressedTopic, MakeCompressedImage());
  ExpectTwice(*recording, kCameraInfoTopic, MakeCameraInfo());
  ExpectTwice(*recording, kToolPoseTopic, MakePose());
  ExpectTwice(*recording, kSetpointTopic, MakeSetpoint());
  ExpectTwice(*recording, kTaskRequestTopic, MakeTaskRequest());
  ExpectTwice(*recording, kTaskStatusTopic, MakeTaskStatus());
  ExpectTwice(*recording, "rt/presight/clock_sync/ping", MakeClockSync());
  ExpectTwice(*recording, kAccuracyTopic, MakeAccuracy());
  ExpectTwice(*recording, kImageReceiptTopic, MakeImageReceipt());
  ExpectTwice(*recording, kSiteStatusTopic, MakeSiteStatus());
  ExpectTwice(*recording, kModelUpdateTopic, MakeModelUpdate());
  ExpectTwice(*recording, kTexturePatchTopic, MakeTexturePatch());

  auto topics = recording->Topics();
  ASSERT_TRUE(topics.ok()) << topics.error().message();
  ASSERT_EQ(topics->size(), 14u);
  EXPECT_EQ((*topics)[0].topic, kJointStateTopic);
  EXPECT_EQ((*topics)[0].type, "sensor_msgs/msg/JointState");
  EXPECT_EQ((*topics)[0].count, 2);
  EXPECT_EQ((*topics)[5].topic, kSetpointTopic);
  EXPECT_EQ((*topics)[5].type, RecordedTypeName<SetpointMessage>());
  EXPECT_EQ((*topics)[11].type, "presight_msgs/msg/SiteStatus");

  // A topic with no rows reads as empty.
  auto none = recording->Read<JointStateMessage>("rt/nothing");
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  // A closed recording is one file (no journal or log beside it).
  EXPECT_FALSE(std::filesystem::exists(path + "-journal"));
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
}

TEST(RecordingTest, MessagesOfATopicComeBackInTheOrderAppended) {
  const std::string path = RecordingPath();
  {
    auto recorder = Recorder::Create(path, {});
    ASSERT_TRUE(recorder.ok());
    // More rows than one batch, interleaved with another topic; received times not sorted.
    for (int i = 0; i < 2500; ++i) {
      SetpointMessage setpoint = MakeSetpoint();
      setpoint.sequence_number = static_cast<uint64_t>(i);
      ASSERT_TRUE(recorder->Append(kSetpointTopic, At(1000 - i), setpoint).ok());
      if (i % 10 == 0) {
        ASSERT_TRUE(recorder->Append(kJointStateTopic, At(i), MakeJointState()).ok());
      }
    }
  }
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok());
  auto setpoints = recording->Read<SetpointMessage>(kSetpointTopic);
  ASSERT_TRUE(setpoints.ok());
  ASSERT_EQ(setpoints->size(), 2500u);
  for (int i = 0; i < 2500; ++i) {
    ASSERT_EQ((*setpoints)[static_cast<std::size_t>(i)].message.sequence_number, static_cast<uint64_t>(i));
    ASSERT_EQ((*setpoints)[static_cast<std::size_t>(i)].received, At(1000 - i));
  }
  auto states = recording->Read<JointStateMessage>(kJointStateTopic);
  ASSERT_TRUE(states.ok());
  EXPECT_EQ(states->size(), 250u);
}

TEST(RecordingTest, MetadataIsKeptAddedAndReplaced) {
  const std::string path = RecordingPath();
  const std::string json = R"({"delay_s": 0.5, "scene": "workcell"})";
  {
    auto recorder = Recorder::Create(path, {{"session", json}, {"site", "sim"}});
    ASSERT_TRUE(recorder.ok()) << recorder.error().message();
    ASSERT_TRUE(recorder->SetMetadata("site", "puma-lab").ok());
    ASSERT_TRUE(recorder->SetMetadata("ended", "normally").ok());
  }
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok()) << recording.error().message();
  const std::map<std::string, std::string> expected = {{"ended", "normally"}, {"session", json}, {"site", "puma-lab"}};
  EXPECT_EQ(recording->metadata(), expected);
  auto topics = recording->Topics();
  ASSERT_TRUE(topics.ok());
  EXPECT_TRUE(topics->empty());
}

TEST(RecordingTest, RefusesToOverwriteUnlessAsked) {
  const std::string path = RecordingPath();
  {
    auto first = Recorder::Create(path, {{"take", "1"}});
    ASSERT_TRUE(first.ok());
    ASSERT_TRUE(first->Append(kJointStateTopic, At(1), MakeJointState()).ok());
  }
  auto second = Recorder::Create(path, {{"take", "2"}});
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code(), ErrorCode::kRefused);
  EXPECT_NE(second.error().message().find(path), std::string::npos) << second.error().message();
  {
    // The refused attempt left the first recording intact.
    auto recording = Recording::Open(path);
    ASSERT_TRUE(recording.ok());
    EXPECT_EQ(recording->metadata().at("take"), "1");
  }
  {
    auto third = Recorder::Create(path, {{"take", "3"}}, /*overwrite=*/true);
    ASSERT_TRUE(third.ok()) << third.error().message();
  }
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok());
  EXPECT_EQ(recording->metadata().at("take"), "3");
  auto states = recording->Read<JointStateMessage>(kJointStateTopic);
  ASSERT_TRUE(states.ok());
  EXPECT_TRUE(states->empty());
}

TEST(RecordingTest, RefusesInvalidMessagesAndEmptyTopics) {
  auto recorder = Recorder::Create(RecordingPath(), {});
  ASSERT_TRUE(recorder.ok());
  SetpointMessage bad = MakeSetpoint();
  bad.positions[2] = std::nan("");
  const Status status = recorder->Append(kSetpointTopic, At(1), bad);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("position"), std::string::npos) << status.error().message();
  EXPECT_NE(status.error().message().find(kSetpointTopic), std::string::npos) << status.error().message();
  EXPECT_FALSE(recorder->Append("", At(1), MakeSetpoint()).ok());
  EXPECT_EQ(recorder->rows_appended(), 0);
}

TEST(RecordingTest, MissingFileAndFilesThatAreNotRecordings) {
  const std::string dir = testing::TempDir();
  auto missing = Recording::Open(dir + "/missing.presight");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);

  const std::string text = dir + "/notes.txt";
  std::ofstream(text) << "this is a text file, long enough to fill an SQLite header: " << std::string(200, 'x') << "\n";
  auto not_sqlite = Recording::Open(text);
  ASSERT_FALSE(not_sqlite.ok());
  EXPECT_EQ(not_sqlite.error().code(), ErrorCode::kParse);
  EXPECT_NE(not_sqlite.error().message().find(text), std::string::npos) << not_sqlite.error().message();
  EXPECT_NE(not_sqlite.error().message().find("not a presight recording"), std::string::npos)
      << not_sqlite.error().message();

  const std::string foreign = dir + "/other.db";
  ExecuteOnFile(foreign, "CREATE TABLE t(x INTEGER); INSERT INTO t VALUES (1);");
  auto not_ours = Recording::Open(foreign);
  ASSERT_FALSE(not_ours.ok());
  EXPECT_EQ(not_ours.error().code(), ErrorCode::kParse);
  EXPECT_NE(not_ours.error().message().find("application_id"), std::string::npos) << not_ours.error().message();

  const std::string newer = dir + "/newer.presight";
  { ASSERT_TRUE(Recorder::Create(newer, {}).ok()); }
  ExecuteOnFile(newer, "PRAGMA user_version = 99;");
  auto future = Recording::Open(newer);
  ASSERT_FALSE(future.ok());
  EXPECT_NE(future.error().message().find("format version 99"), std::string::npos) << future.error().message();
}

// Writes one joint state and three setpoints, for the tests that damage rows.
std::string WriteSmallRecording() {
  const std::string path = RecordingPath();
  auto recorder = Recorder::Create(path, {});
  EXPECT_TRUE(recorder.ok());
  EXPECT_TRUE(recorder->Append(kJointStateTopic, At(1), MakeJointState()).ok());  // row 1
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(recorder->Append(kSetpointTopic, At(2 + i), MakeSetpoint()).ok());
  return path;  // rows 2, 3, 4 are setpoints
}

TEST(RecordingTest, GarbledPayloadsNameTheFileTopicAndRow) {
  const std::string path = WriteSmallRecording();
  struct Case {
    std::string sql;
    std::string expected;
  };
  const Case cases[] = {
      // Truncated in the middle of the positions.
      {"UPDATE messages SET payload = substr(payload, 1, 40) WHERE id = 3", "payload truncated"},
      // A garbage count that would ask for gigabytes.
      {"UPDATE messages SET payload = CAST(substr(payload, 1, 17) || x'ffffff7f' || substr(payload, 22) AS BLOB) "
       "WHERE id = 3",
       "counts"},
      {"UPDATE messages SET payload = CAST(payload || x'00' AS BLOB) WHERE id = 3", "trailing bytes"},
      {"UPDATE messages SET payload = CAST(x'07' || substr(payload, 2) AS BLOB) WHERE id = 3", "encoding version 7"},
      {"UPDATE messages SET payload = x'' WHERE id = 3", "payload truncated"},
      {"UPDATE messages SET payload = 'text' WHERE id = 3", "not a blob"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.sql);
    const std::string copy = path + ".copy";  // beside it (TempDir() would empty the folder)
    std::filesystem::copy_file(path, copy, std::filesystem::copy_options::overwrite_existing);
    ExecuteOnFile(copy, c.sql);
    auto recording = Recording::Open(copy);
    ASSERT_TRUE(recording.ok()) << recording.error().message();
    auto read = recording->Read<SetpointMessage>(kSetpointTopic);
    ASSERT_FALSE(read.ok());
    const std::string& message = read.error().message();
    EXPECT_EQ(read.error().code(), ErrorCode::kParse);
    EXPECT_NE(message.find(copy), std::string::npos) << message;
    EXPECT_NE(message.find(kSetpointTopic), std::string::npos) << message;
    EXPECT_NE(message.find("row 3"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
    // The other topic is unaffected.
    EXPECT_TRUE(recording->Read<JointStateMessage>(kJointStateTopic).ok());
  }
}

TEST(RecordingTest, DecodedMessagesAreValidated) {
  const std::string path = WriteSmallRecording();
  // The first position of row 2 (after version 1, sequence 8, time 8, count 4) becomes a NaN.
  ExecuteOnFile(path,
                "UPDATE messages SET payload = CAST(substr(payload, 1, 21) || x'000000000000f87f' || "
                "substr(payload, 30) AS BLOB) WHERE id = 2");
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok());
  auto read = recording->Read<SetpointMessage>(kSetpointTopic);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(read.error().message().find("row 2"), std::string::npos) << read.error().message();
  EXPECT_NE(read.error().message().find("nan"), std::string::npos) << read.error().message();
}

TEST(RecordingTest, ReadingATopicAsTheWrongTypeIsAnError) {
  const std::string path = WriteSmallRecording();
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok());
  auto read = recording->Read<SetpointMessage>(kJointStateTopic);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().code(), ErrorCode::kInvalidArgument);
  const std::string& message = read.error().message();
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find(kJointStateTopic), std::string::npos) << message;
  EXPECT_NE(message.find("row 1"), std::string::npos) << message;
  EXPECT_NE(message.find("sensor_msgs/msg/JointState"), std::string::npos) << message;
  EXPECT_NE(message.find("presight_msgs/msg/Setpoint"), std::string::npos) << message;
}

TEST(RecordingTest, RowsSurviveAWriterDestroyedWithoutFlush) {
  const std::string path = RecordingPath();
  {
    auto recorder = Recorder::Create(path, {{"k", "v"}});
    ASSERT_TRUE(recorder.ok());
    for (int i = 0; i < 5; ++i)
      ASSERT_TRUE(recorder->Append(kCameraCompressedTopic, At(i), MakeCompressedImage()).ok());
    ASSERT_TRUE(recorder->SetMetadata("late", "yes").ok());
    // Moved into another Recorder and destroyed there: no Flush call anywhere.
    Recorder moved = std::move(*recorder);
    ASSERT_TRUE(moved.Append(kCameraCompressedTopic, At(5), MakeCompressedImage()).ok());
  }
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok()) << recording.error().message();
  auto images = recording->Read<CompressedImageMessage>(kCameraCompressedTopic);
  ASSERT_TRUE(images.ok()) << images.error().message();
  EXPECT_EQ(images->size(), 6u);
  EXPECT_EQ(recording->metadata().at("late"), "yes");
}

TEST(RecordingTest, CommittedRowsAreVisibleWhileTheWriterRuns) {
  const std::string path = RecordingPath();
  auto recorder = Recorder::Create(path, {});
  ASSERT_TRUE(recorder.ok());
  ASSERT_TRUE(recorder->Append(kJointStateTopic, At(1), MakeJointState()).ok());
  ASSERT_TRUE(recorder->Flush().ok());
  ASSERT_TRUE(recorder->Append(kJointStateTopic, At(2), MakeJointState()).ok());  // not yet committed
  auto recording = Recording::Open(path);
  ASSERT_TRUE(recording.ok()) << recording.error().message();
  auto states = recording->Read<JointStateMessage>(kJointStateTopic);
  ASSERT_TRUE(states.ok()) << states.error().message();
  EXPECT_EQ(states->size(), 1u);
}

}  // namespace
}  // namespace presight::transport
