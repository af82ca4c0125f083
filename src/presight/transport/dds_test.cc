#include "presight/transport/dds.h"

#include <dds/dds.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "presight/transport/image_messages.h"
#include "presight_msgs.h"
#include "sensor_msgs.h"

namespace presight::transport {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// A domain of this test process alone: parallel test binaries never see each other.
uint32_t TestDomain() {
  return static_cast<uint32_t>(getpid() % 200 + 20);
}

std::string Topic(const std::string& name) {
  return "rt/presight_dds_test/" + name;
}

Participant MakeParticipant() {
  auto participant = Participant::Create(TestDomain(), LoopbackConfiguration());
  PRESIGHT_CHECK(participant.ok(), participant.error().message());
  return std::move(*participant);
}

template <typename Message>
Writer<Message> MakeWriter(const Participant& participant, const std::string& topic, const QosProfile& qos) {
  auto writer = Writer<Message>::Create(participant, topic, qos);
  PRESIGHT_CHECK(writer.ok(), writer.error().message());
  return std::move(*writer);
}

template <typename Message>
Reader<Message> MakeReader(const Participant& participant, const std::string& topic, const QosProfile& qos) {
  auto reader = Reader<Message>::Create(participant, topic, qos);
  PRESIGHT_CHECK(reader.ok(), reader.error().message());
  return std::move(*reader);
}

// Takes until `count` samples arrived or `timeout` passed.
template <typename Message>
std::vector<Message> TakeAtLeast(Reader<Message>& reader, std::size_t count, Duration timeout) {
  std::vector<Message> all;
  const MonotonicTime deadline = MonotonicClock::now() + timeout;
  while (all.size() < count && MonotonicClock::now() < deadline) {
    auto taken = reader.Take(milliseconds(100));
    EXPECT_TRUE(taken.ok());
    if (!taken.ok()) break;
    EXPECT_TRUE(taken->rejected.empty());
    for (auto& sample : taken->samples) all.push_back(std::move(sample));
  }
  return all;
}

SetpointMessage Setpoint(uint64_t sequence) {
  SetpointMessage setpoint;
  setpoint.sequence_number = sequence;
  setpoint.site_time = SiteTime(milliseconds(10 * sequence));
  for (int j = 0; j < 6; ++j) {
    setpoint.positions.push_back(0.01 * static_cast<double>(sequence) + j);
    setpoint.velocities.push_back(0.1 * j);
    setpoint.accelerations.push_back(-0.2 * j);
  }
  return setpoint;
}

Image SmallImage(uint8_t shade) {
  Image image(16, 12, PixelFormat::kRgb8);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) image.At<cv::Vec3b>(x, y) = cv::Vec3b(shade, static_cast<uint8_t>(10 * x), 200);
  }
  return image;
}

TEST(ParticipantTest, RejectsBadDomainsAndConfigurations) {
  auto out_of_range = Participant::Create(999, LoopbackConfiguration());
  ASSERT_FALSE(out_of_range.ok());
  EXPECT_EQ(out_of_range.error().code(), ErrorCode::kInvalidArgument);

  auto malformed = Participant::Create(TestDomain(), "<CycloneDDS><Domain><General><NoSuchElement/>");
  ASSERT_FALSE(malformed.ok());
  EXPECT_EQ(malformed.error().code(), ErrorCode::kUnavailable);
  EXPECT_NE(malformed.error().message().find("dds_create_domain"), std::string::npos);

  Participant first = MakeParticipant();
  auto second = Participant::Create(TestDomain(), LoopbackConfiguration());
  EXPECT_TRUE(second.ok());  // same configuration: shares the domain
  auto other = Participant::Create(TestDomain(), LoopbackConfiguration() + " ");
  ASSERT_FALSE(other.ok());
  EXPECT_EQ(other.error().code(), ErrorCode::kInvalidArgument);
}

// The type names on the wire are ROS 2's, so ROS 2 nodes on the Cyclone RMW match presight's topics.
TEST(WireTest, TypeNamesFollowRos2) {
  EXPECT_STREQ(sensor_msgs_msg_dds__JointState__desc.m_typename, "sensor_msgs::msg::dds_::JointState_");
  EXPECT_STREQ(sensor_msgs_msg_dds__CompressedImage__desc.m_typename, "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_STREQ(presight_msgs_msg_dds__Setpoint__desc.m_typename, "presight_msgs::msg::dds_::Setpoint_");
  Participant participant = MakeParticipant();
  const dds_entity_t topic = dds_create_topic(participant.handle(), &sensor_msgs_msg_dds__JointState__desc,
                                              "rt/joint_states", nullptr, nullptr);
  ASSERT_GT(topic, 0);
  char name[128] = {};
  ASSERT_GE(dds_get_type_name(topic, name, sizeof(name)), 0);
  EXPECT_STREQ(name, "sensor_msgs::msg::dds_::JointState_");
  // A Reader on the same topic name and type shares it.
  EXPECT_TRUE(Reader<JointStateMessage>::Create(participant, "rt/joint_states", StateQos()).ok());
  dds_delete(topic);
}

TEST(QosTest, ProfilesAndValidation) {
  EXPECT_EQ(SetpointQos().reliability, QosProfile::Reliability::kBestEffort);
  EXPECT_TRUE(SetpointQos().deadline.has_value());
  EXPECT_EQ(CommandQos().history_depth, 0);
  EXPECT_EQ(ImageQos().history_depth, 1);
  EXPECT_EQ(StateQos().durability, QosProfile::Durability::kTransientLocal);
  QosProfile bad = StateQos();
  bad.history_depth = -1;
  EXPECT_FALSE(bad.Validate().ok());
  bad = StateQos();
  bad.deadline = Duration::zero();
  EXPECT_FALSE(bad.Validate().ok());
  Participant participant = MakeParticipant();
  EXPECT_FALSE(Writer<JointStateMessage>::Create(participant, Topic("bad_qos"), bad).ok());
  EXPECT_FALSE(Reader<JointStateMessage>::Create(participant, "", StateQos()).ok());
}

TEST(DdsTest, JointStateIsDelivered) {
  Participant participant = MakeParticipant();
  auto reader = MakeReader<JointStateMessage>(participant, Topic("joint_states"), StateQos());
  auto writer = MakeWriter<JointStateMessage>(participant, Topic("joint_states"), StateQos());
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  JointStateMessage state;
  state.header = Header{SiteTime(Duration(1'234'567'890'123LL)), "base_link"};
  state.names = {"joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"};
  state.positions = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  state.velocities = {1, 2, 3, 4, 5, 6};
  ASSERT_TRUE(writer.Write(state).ok());
  const auto samples = TakeAtLeast(reader, 1, seconds(10));
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].header.stamp, state.header.stamp);
  EXPECT_EQ(samples[0].header.frame_id, "base_link");
  EXPECT_EQ(samples[0].names, state.names);
  EXPECT_EQ(samples[0].positions, state.positions);
  EXPECT_EQ(samples[0].velocities, state.velocities);
  EXPECT_TRUE(samples[0].efforts.empty());
  auto matched = reader.Matched();
  ASSERT_TRUE(matched.ok());
  EXPECT_EQ(matched->current_count, 1u);
}

TEST(DdsTest, StateIsKeptForReadAndForLateReaders) {
  Participant participant = MakeParticipant();
  auto writer = MakeWriter<PoseStampedMessage>(participant, Topic("pose"), StateQos());
  PoseStampedMessage pose;
  pose.header.frame_id = "world";
  pose.position = {1.0, 2.0, 3.0};
  pose.orientation_xyzw = {0.0, 0.0, std::sqrt(0.5), std::sqrt(0.5)};
  ASSERT_TRUE(writer.Write(pose).ok());
  pose.position = {4.0, 5.0, 6.0};
  ASSERT_TRUE(writer.Write(pose).ok());
  // Transient-local keep-last 1: a reader that joins later gets the latest pose only.
  auto reader = MakeReader<PoseStampedMessage>(participant, Topic("pose"), StateQos());
  auto first = reader.Read(seconds(10));
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->samples.size(), 1u);
  EXPECT_EQ(first->samples[0].position[0], 4.0);
  EXPECT_EQ(first->samples[0].orientation_xyzw[3], std::sqrt(0.5));
  auto again = reader.Read(Duration::zero());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->samples.size(), 1u);  // Read leaves the sample in place
  auto taken = reader.Take(Duration::zero());
  ASSERT_TRUE(taken.ok());
  EXPECT_EQ(taken->samples.size(), 1u);
  auto empty = reader.Take(Duration::zero());
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->samples.empty());
}

TEST(DdsTest, CompressedJpegImageIsDelivered) {
  Participant participant = MakeParticipant();
  auto reader = MakeReader<CompressedImageMessage>(participant, Topic("camera/compressed"), ImageQos());
  auto writer = MakeWriter<CompressedImageMessage>(participant, Topic("camera/compressed"), ImageQos());
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  auto message = ToJpegMessage(SmallImage(50), Header{SiteTimeFromSeconds(3.5), "camera_optical"}, 90);
  ASSERT_TRUE(message.ok());
  ASSERT_TRUE(writer.Write(*message).ok());
  const auto samples = TakeAtLeast(reader, 1, seconds(10));
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].format, "jpeg");
  EXPECT_EQ(samples[0].data, message->data);
  auto image = DecodeCompressedImage(samples[0]);
  ASSERT_TRUE(image.ok()) << image.error().message();
  EXPECT_EQ(image->width(), 16);
  EXPECT_EQ(image->height(), 12);
}

TEST(DdsTest, BestEffortImageTopicKeepsOnlyTheLast) {
  Participant participant = MakeParticipant();
  auto reader = MakeReader<CompressedImageMessage>(participant, Topic("camera/latest"), ImageQos());
  auto writer = MakeWriter<CompressedImageMessage>(participant, Topic("camera/latest"), ImageQos());
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  for (int i = 0; i < 3; ++i) {
    auto message = ToJpegMessage(SmallImage(static_cast<uint8_t>(60 * i)), Header{SiteTime(seconds(i)), "cam"});
    ASSERT_TRUE(message.ok());
    ASSERT_TRUE(writer.Write(*message).ok());
  }
  auto taken = reader.Take(seconds(5));
  ASSERT_TRUE(taken.ok());
  ASSERT_EQ(taken->samples.size(), 1u);
  EXPECT_EQ(taken->samples[0].header.stamp, SiteTime(seconds(2)));
}

TEST(DdsTest, SetpointStreamKeepsSequenceNumbers) {
  Participant participant = MakeParticipant();
  auto reader = MakeReader<SetpointMessage>(participant, Topic("setpoints"), SetpointQos(seconds(1)));
  auto writer = MakeWriter<SetpointMessage>(participant, Topic("setpoints"), SetpointQos(seconds(1)));
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  std::vector<SetpointMessage> received;
  for (uint64_t i = 0; i < 20; ++i) {
    ASSERT_TRUE(writer.Write(Setpoint(100 + i)).ok());
    auto got = TakeAtLeast(reader, 1, seconds(5));
    for (auto& s : got) received.push_back(std::move(s));
  }
  ASSERT_EQ(received.size(), 20u);
  for (uint64_t i = 0; i < 20; ++i) {
    EXPECT_EQ(received[i].sequence_number, 100 + i);
    EXPECT_EQ(received[i].site_time, Setpoint(100 + i).site_time);
    EXPECT_EQ(received[i].positions, Setpoint(100 + i).positions);
    EXPECT_EQ(received[i].accelerations, Setpoint(100 + i).accelerations);
  }
}

TEST(DdsTest, WriterRefusesInvalidMessages) {
  Participant participant = MakeParticipant();
  auto writer = MakeWriter<SetpointMessage>(participant, Topic("refused"), SetpointQos());
  SetpointMessage bad = Setpoint(1);
  bad.velocities.resize(7, 0.0);
  auto status = writer.Write(bad);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("writing 'rt/presight_dds_test/refused'"), std::string::npos);
  EXPECT_NE(status.error().message().find("velocity has 7 values"), std::string::npos);
  auto alone = writer.WaitForReaders(1, milliseconds(50));
  ASSERT_FALSE(alone.ok());
  EXPECT_EQ(alone.error().code(), ErrorCode::kTimeout);
}

TEST(DdsTest, HundredTaskRequestsArriveReliablyInOrder) {
  Participant participant = MakeParticipant();
  auto reader = MakeReader<TaskRequestMessage>(participant, Topic("task_requests"), CommandQos());
  auto writer = MakeWriter<TaskRequestMessage>(participant, Topic("task_requests"), CommandQos());
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  for (uint64_t i = 0; i < 100; ++i) {
    TaskRequestMessage request{i, "unscrew", {"bolt_" + std::to_string(i), "torque=2.5"}};
    ASSERT_TRUE(writer.Write(request).ok());
  }
  ASSERT_TRUE(writer.WaitForAcknowledgments(seconds(10)).ok());
  const auto requests = TakeAtLeast(reader, 100, seconds(20));
  ASSERT_EQ(requests.size(), 100u);
  for (uint64_t i = 0; i < 100; ++i) {
    EXPECT_EQ(requests[i].sequence_number, i);
    EXPECT_EQ(requests[i].name, "unscrew");
    ASSERT_EQ(requests[i].arguments.size(), 2u);
    EXPECT_EQ(requests[i].arguments[0], "bolt_" + std::to_string(i));
  }
  // And the status answer on its own topic.
  auto status_reader = MakeReader<TaskStatusMessage>(participant, Topic("task_status"), CommandQos(10));
  auto status_writer = MakeWriter<TaskStatusMessage>(participant, Topic("task_status"), CommandQos(10));
  ASSERT_TRUE(status_writer.WaitForReaders(1, seconds(10)).ok());
  ASSERT_TRUE(status_writer.Write(TaskStatusMessage{99, TaskState::kSucceeded, "done"}).ok());
  const auto statuses = TakeAtLeast(status_reader, 1, seconds(10));
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].acknowledged_sequence, 99u);
  EXPECT_EQ(statuses[0].state, TaskState::kSucceeded);
  EXPECT_EQ(statuses[0].message, "done");
}

TEST(DdsTest, DeadlineMissedWhenTheWriterStops) {
  Participant participant = MakeParticipant();
  const QosProfile qos = SetpointQos(milliseconds(50));
  auto reader = MakeReader<SetpointMessage>(participant, Topic("deadline"), qos);
  auto writer = MakeWriter<SetpointMessage>(participant, Topic("deadline"), qos);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)).ok());
  ASSERT_TRUE(writer.Write(Setpoint(1)).ok());
  ASSERT_EQ(TakeAtLeast(reader, 1, seconds(5)).size(), 1u);
  // No more setpoints: the 50 ms deadline passes.
  ASSERT_TRUE(reader.WaitForDeadlineMissed(1, seconds(10)).ok());
  auto missed = reader.RequestedDeadlineMissed();
  ASSERT_TRUE(missed.ok());
  EXPECT_GE(missed->total_count, 1u);
  auto offered = writer.OfferedDeadlineMissed();
  ASSERT_TRUE(offered.ok());
}

TEST(DdsTest, LivelinessFollowsTheWriter) {
  Participant participant = MakeParticipant();
  const QosProfile qos = SetpointQos(milliseconds(200));
  auto reader = MakeReader<SetpointMessage>(participant, Topic("liveliness"), qos);
  {
    auto writer = MakeWriter<SetpointMessage>(participant, Topic("liveliness"), qos);
    ASSERT_TRUE(writer.Write(Setpoint(1)).ok());
    ASSERT_TRUE(reader.WaitForLiveliness(1, seconds(10)).ok());
  }
  ASSERT_TRUE(reader.WaitForLiveliness(0, seconds(10)).ok());
  auto liveliness = reader.Liveliness();
  ASSERT_TRUE(liveliness.ok());
  EXPECT_EQ(liveliness->alive_count, 0u);
}

// A foreign writer (raw C API, no validation) sends a good setpoint, one with a NaN and one with
// five joints: the reader keeps the good one and rejects the others with clear messages.
TEST(DdsTest, ReaderRejectsGarbledSetpoints) {
  Participant participant = MakeParticipant();
  const std::string topic_name = Topic("garbled");
  auto reader = MakeReader<SetpointMessage>(participant, topic_name, SetpointQos(seconds(1)));

  const dds_entity_t topic = dds_create_topic(participant.handle(), &presight_msgs_msg_dds__Setpoint__desc,
                                              topic_name.c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_deadline(qos, DDS_SECS(1));
  dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(1));  // SetpointQos requests a lease of 4 s
  const dds_entity_t raw_writer = dds_create_writer(participant.handle(), topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(raw_writer, 0);
  ASSERT_TRUE(reader.WaitForWriters(1, seconds(10)).ok());

  auto write = [&](std::vector<double> position, uint64_t sequence) {
    std::vector<double> zeros(6, 0.0);
    presight_msgs_msg_dds__Setpoint_ sample{};
    sample.sequence_number = sequence;
    sample.site_time_ns = 1000;
    sample.position = {static_cast<uint32_t>(position.size()), static_cast<uint32_t>(position.size()), position.data(),
                       false};
    sample.velocity = {6, 6, zeros.data(), false};
    sample.acceleration = {6, 6, zeros.data(), false};
    return dds_write(raw_writer, &sample);
  };
  ASSERT_EQ(write({0, 0, 0, 0, 0, 0}, 1), DDS_RETCODE_OK);
  ASSERT_EQ(write({0, 0, std::nan(""), 0, 0, 0}, 2), DDS_RETCODE_OK);
  ASSERT_EQ(write({0, 0, 0, 0, 0}, 3), DDS_RETCODE_OK);

  std::vector<SetpointMessage> good;
  std::vector<Error> rejected;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(10);
  while (good.size() + rejected.size() < 3 && MonotonicClock::now() < deadline) {
    auto taken = reader.Take(milliseconds(100));
    ASSERT_TRUE(taken.ok());
    for (auto& s : taken->samples) good.push_back(s);
    for (auto& e : taken->rejected) rejected.push_back(e);
  }
  ASSERT_EQ(good.size(), 1u);
  EXPECT_EQ(good[0].sequence_number, 1u);
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_EQ(rejected[0].code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(rejected[0].message().find("sample on '" + topic_name + "'"), std::string::npos) << rejected[0].message();
  EXPECT_NE(rejected[0].message().find("position[2] is nan; it must be finite"), std::string::npos)
      << rejected[0].message();
  EXPECT_NE(rejected[1].message().find("position has 5 values; it must have 6"), std::string::npos)
      << rejected[1].message();
  dds_delete(raw_writer);
  dds_delete(topic);
}

TEST(DdsTest, OtherMessageTypesRoundTrip) {
  Participant participant = MakeParticipant();
  auto info_reader = MakeReader<CameraInfoMessage>(participant, Topic("camera_info"), StateQos());
  auto info_writer = MakeWriter<CameraInfoMessage>(participant, Topic("camera_info"), StateQos());
  CameraInfoMessage info;
  info.header.frame_id = "camera";
  info.width = 640;
  info.height = 480;
  info.distortion_model = "plumb_bob";
  info.d = {0.1, -0.05, 0.001, 0.002, 0.0};
  info.k = {500, 0, 320, 0, 500, 240, 0, 0, 1};
  info.p[0] = 500;
  info.p[11] = 1;
  info.roi.do_rectify = true;
  ASSERT_TRUE(info_writer.Write(info).ok());
  const auto infos = TakeAtLeast(info_reader, 1, seconds(10));
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_EQ(infos[0].d, info.d);
  EXPECT_EQ(infos[0].k, info.k);
  EXPECT_EQ(infos[0].p, info.p);
  EXPECT_TRUE(infos[0].roi.do_rectify);

  auto accuracy_reader = MakeReader<AccuracyMessage>(participant, Topic("accuracy"), StateQos());
  auto accuracy_writer = MakeWriter<AccuracyMessage>(participant, Topic("accuracy"), StateQos());
  ASSERT_TRUE(accuracy_writer.Write(AccuracyMessage{SiteTime(seconds(9)), 31.5, 0.93, {4, 8, 15}}).ok());
  const auto accuracy = TakeAtLeast(accuracy_reader, 1, seconds(10));
  ASSERT_EQ(accuracy.size(), 1u);
  EXPECT_EQ(accuracy[0].psnr, 31.5);
  EXPECT_EQ(accuracy[0].changed_part_ids, (std::vector<uint32_t>{4, 8, 15}));

  auto image_reader = MakeReader<ImageMessage>(participant, Topic("image_raw"), StateQos());
  auto image_writer = MakeWriter<ImageMessage>(participant, Topic("image_raw"), StateQos());
  auto raw = ToImageMessage(SmallImage(7), Header{});
  ASSERT_TRUE(raw.ok());
  ASSERT_TRUE(image_writer.Write(*raw).ok());
  const auto images = TakeAtLeast(image_reader, 1, seconds(10));
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].data, raw->data);
  EXPECT_EQ(images[0].encoding, "rgb8");

  auto update_reader = MakeReader<ModelUpdateMessage>(participant, Topic("model_updates"), CommandQos());
  auto update_writer = MakeWriter<ModelUpdateMessage>(participant, Topic("model_updates"), CommandQos());
  const ModelUpdateMessage update{SiteTime(seconds(3)), "motor", "table", {0.1, -0.2, 0.3},
                                  {0.0, 0.6, 0.0, 0.8}, 0.002,   0.01,    "stripe"};
  ASSERT_TRUE(update_writer.Write(update).ok());
  const auto updates = TakeAtLeast(update_reader, 1, seconds(10));
  ASSERT_EQ(updates.size(), 1u);
  EXPECT_EQ(updates[0].object, "motor");
  EXPECT_EQ(updates[0].parent, "table");
  EXPECT_EQ(updates[0].position, update.position);
  EXPECT_EQ(updates[0].orientation_xyzw, update.orientation_xyzw);
  EXPECT_EQ(updates[0].angle_sigma, 0.01);
  EXPECT_EQ(updates[0].source, "stripe");

  auto patch_reader = MakeReader<TexturePatchMessage>(participant, Topic("texture_patches"), StateQos());
  auto patch_writer = MakeWriter<TexturePatchMessage>(participant, Topic("texture_patches"), StateQos());
  const TexturePatchMessage patch{SiteTime(seconds(4)), 12, 32, 64, 16, 8, "png", {9, 8, 7, 6}};
  ASSERT_TRUE(patch_writer.Write(patch).ok());
  const auto patches = TakeAtLeast(patch_reader, 1, seconds(10));
  ASSERT_EQ(patches.size(), 1u);
  EXPECT_EQ(patches[0].part_id, 12u);
  EXPECT_EQ(patches[0].y, 64u);
  EXPECT_EQ(patches[0].height, 8u);
  EXPECT_EQ(patches[0].data, patch.data);
}

}  // namespace
}  // namespace presight::transport
