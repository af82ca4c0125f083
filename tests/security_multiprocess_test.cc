// DDS Security between processes on loopback: each process is one identity of a set made by
// InitSecurity (one process has one configuration per domain). The site and the operator exchange
// setpoints and joint states, encrypted on the wire; a participant without credentials, or with an
// identity from another certificate authority, is never matched with the site: none of its setpoints
// arrive and it receives nothing; the observer reads joint states but may not create a setpoint
// writer. As in transport_multiprocess_test, each test forks before the parent creates its
// participant.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "child_process.h"
#include "presight/transport/dds.h"
#include "presight/transport/security.h"
#include "presight/transport/topics.h"

namespace presight::transport {
namespace {

using presight::testing::Child;
using presight::testing::Fail;
using presight::testing::TestDomain;

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using std::chrono::seconds;

// Setpoint positions that are easy to find in captured bytes: six doubles, little-endian on the
// wire (CDR of this machine). `tag` (position[0]) tells the senders apart.
constexpr double kPositions[6] = {
    0.0, -2.1234567890123, 0.3141592653589, 0.6875123456789, -1.4375987654321, 2.5625111111111};

SetpointMessage Setpoint(uint64_t sequence, double tag) {
  SetpointMessage setpoint;
  setpoint.sequence_number = sequence;
  setpoint.site_time = SiteTime(milliseconds(sequence));
  setpoint.positions.assign(std::begin(kPositions), std::end(kPositions));
  setpoint.positions[0] = tag;
  setpoint.velocities.assign(6, 0.0);
  setpoint.accelerations.assign(6, 0.0);
  return setpoint;
}

// Positions 1..5 as bytes: what a reader of the wire would look for.
std::string SetpointPattern() {
  return std::string(reinterpret_cast<const char*>(&kPositions[1]), 5 * sizeof(double));
}

JointStateMessage JointState() {
  JointStateMessage state;
  state.header = Header{SiteTime(seconds(3)), "puma_base"};
  state.names = {"j1", "j2", "j3", "j4", "j5", "j6"};
  state.positions = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  return state;
}

// Captures every packet on the loopback interface (a packet socket: needs CAP_NET_RAW) and counts
// those that contain `pattern`.
class LoopbackSniffer {
 public:
  explicit LoopbackSniffer(std::string pattern) : pattern_(std::move(pattern)) {
    fd_ = socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_ALL));
    if (fd_ < 0) return;
    sockaddr_ll address{};
    address.sll_family = AF_PACKET;
    address.sll_protocol = htons(ETH_P_ALL);
    address.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    timeval timeout{0, 100000};
    if (address.sll_ifindex == 0 || bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
        setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout)) != 0) {
      close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] { Run(); });
  }
  LoopbackSniffer(const LoopbackSniffer&) = delete;
  LoopbackSniffer& operator=(const LoopbackSniffer&) = delete;
  ~LoopbackSniffer() { Stop(); }

  bool capturing() const { return fd_ >= 0; }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  int packets() const { return packets_; }
  int matches() const { return matches_; }

 private:
  void Run() {
    std::vector<char> buffer(70000);
    while (!stop_) {
      const ssize_t n = recv(fd_, buffer.data(), buffer.size(), 0);
      if (n <= 0) continue;
      ++packets_;
      if (std::string_view(buffer.data(), static_cast<std::size_t>(n)).find(pattern_) != std::string_view::npos) {
        ++matches_;
      }
    }
  }

  std::string pattern_;
  int fd_ = -1;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> packets_{0};
  std::atomic<int> matches_{0};
};

constexpr int kSetpoints = 5;
constexpr double kOperatorTag = 1.0;
constexpr double kIntruderTag = 2.0;

// The site: publishes one joint state (transient local) and takes setpoints. Returns 0 when at least
// kSetpoints setpoints of the operator arrived intact and, over `hold` after the first of them, none
// of an intruder did.
int RunSite(uint32_t domain, const std::string& config, Duration hold) {
  auto participant = Participant::Create(domain, config);
  if (!participant) return Fail(10, participant.error());
  auto setpoints = Reader<SetpointMessage>::Create(*participant, kSetpointTopic, SetpointQos(seconds(1)));
  if (!setpoints) return Fail(11, setpoints.error());
  auto joints = Writer<JointStateMessage>::Create(*participant, kJointStateTopic, StateQos());
  if (!joints) return Fail(12, joints.error());
  if (auto s = joints->Write(JointState()); !s) return Fail(13, s.error());
  int from_operator = 0;
  int from_intruder = 0;
  std::optional<MonotonicTime> first;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  while (MonotonicClock::now() < deadline && (from_operator < kSetpoints || MonotonicClock::now() < *first + hold)) {
    auto taken = setpoints->Take(milliseconds(50));
    if (!taken) return Fail(14, taken.error());
    if (!taken->rejected.empty()) return Fail(15, taken->rejected.front());
    for (const auto& s : taken->samples) {
      if (s.positions[0] == kIntruderTag) ++from_intruder;
      if (s.positions[0] != kOperatorTag) continue;
      for (int i = 1; i < 6; ++i) {
        if (s.positions[i] != kPositions[i]) return 16;
      }
      if (!first) first = MonotonicClock::now();
      ++from_operator;
    }
  }
  std::fprintf(stderr, "site: %d setpoints from the operator, %d from the intruder\n", from_operator, from_intruder);
  if (from_operator < kSetpoints) return 17;
  if (from_intruder > 0) return 18;
  // Stay until the operator has the joint state (reliable).
  if (auto s = joints->WaitForAcknowledgments(seconds(30)); !s) return Fail(19, s.error());
  return 0;
}

// A commanding process: writes setpoints tagged `tag` every 20 ms and takes joint states, until
// `done` says stop (or 60 s). Returns how many joint states arrived; `matched` gets the writer's
// ever-matched count.
struct CommanderResult {
  int joint_states = 0;
  uint32_t writer_matched = 0;
  uint32_t reader_matched = 0;
};
Result<CommanderResult> Command(const Participant& participant, double tag, const std::function<bool()>& done) {
  PRESIGHT_ASSIGN_OR_RETURN(auto writer,
                            Writer<SetpointMessage>::Create(participant, kSetpointTopic, SetpointQos(seconds(1))));
  PRESIGHT_ASSIGN_OR_RETURN(auto reader, Reader<JointStateMessage>::Create(participant, kJointStateTopic, StateQos()));
  CommanderResult result;
  uint64_t sequence = 0;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  while (!done() && MonotonicClock::now() < deadline) {
    PRESIGHT_TRY(writer.Write(Setpoint(sequence++, tag)));
    PRESIGHT_ASSIGN_OR_RETURN(auto taken, reader.Take(milliseconds(20)));
    for (const auto& state : taken.samples) {
      if (state.positions == JointState().positions && state.header.frame_id == "puma_base") ++result.joint_states;
    }
  }
  PRESIGHT_ASSIGN_OR_RETURN(const MatchedStatus w, writer.Matched());
  PRESIGHT_ASSIGN_OR_RETURN(const MatchedStatus r, reader.Matched());
  result.writer_matched = w.total_count;
  result.reader_matched = r.total_count;
  return result;
}

// The secure operator as a child: commands until the site it was matched with has gone.
int RunOperator(uint32_t domain, const std::string& config) {
  auto participant = Participant::Create(domain, config);
  if (!participant) return Fail(30, participant.error());
  auto probe = Reader<JointStateMessage>::Create(*participant, kJointStateTopic, StateQos());
  if (!probe) return Fail(31, probe.error());
  bool seen = false;
  auto result = Command(*participant, kOperatorTag, [&] {
    auto matched = probe->Matched();
    if (!matched) return true;
    seen = seen || matched->current_count > 0;
    return seen && matched->current_count == 0;
  });
  if (!result) return Fail(32, result.error());
  return result->joint_states > 0 ? 0 : 33;
}

class SecurityMultiprocessTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("presight_security_mp_" + std::to_string(getpid())));
    fs::remove_all(*root_);
    for (const char* name : {"ours", "foreign"}) {
      auto made = InitSecurity((*root_ / name).string(), SecurityInitOptions{});
      PRESIGHT_CHECK(made.ok(), made.error().message());
    }
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*root_, ec);
    delete root_;
  }
  static std::string Config(const std::string& set, const std::string& identity) {
    auto xml = SecureLoopbackConfiguration((*root_ / set).string(), identity);
    PRESIGHT_CHECK(xml.ok(), xml.error().message());
    return *xml;
  }
  static fs::path* root_;
};
fs::path* SecurityMultiprocessTest::root_ = nullptr;

struct Exchange {
  int site_status = -1;
  CommanderResult operator_side;
  bool captured = false;
  int packets = 0;
  int clear_setpoints = 0;  // captured packets holding a setpoint's positions in clear
};

// The site in a child, the operator here, the loopback interface captured meanwhile.
Exchange SiteAndOperator(const std::string& site_config, const std::string& operator_config) {
  const uint32_t domain = TestDomain();
  Child site([&] { return RunSite(domain, site_config, milliseconds(0)); });
  LoopbackSniffer sniffer(SetpointPattern());
  Exchange exchange;
  auto participant = Participant::Create(domain, operator_config);
  PRESIGHT_CHECK(participant.ok(), participant.error().message());
  auto result = Command(*participant, kOperatorTag, [&] { return site.Exited(); });
  PRESIGHT_CHECK(result.ok(), result.error().message());
  exchange.operator_side = *result;
  exchange.site_status = site.Join();
  exchange.captured = sniffer.capturing();
  sniffer.Stop();
  exchange.packets = sniffer.packets();
  exchange.clear_setpoints = sniffer.matches();
  return exchange;
}

TEST_F(SecurityMultiprocessTest, SiteAndOperatorExchangeSetpointsAndJointStatesEncrypted) {
  const Exchange exchange = SiteAndOperator(Config("ours", "site"), Config("ours", "operator"));
  EXPECT_EQ(exchange.site_status, 0);
  EXPECT_GE(exchange.operator_side.joint_states, 1);
  if (!exchange.captured) GTEST_SKIP() << "no packet socket here (needs CAP_NET_RAW): the wire is not checked";
  EXPECT_GT(exchange.packets, 0);
  EXPECT_EQ(exchange.clear_setpoints, 0) << "setpoint positions in clear in " << exchange.clear_setpoints << " of "
                                         << exchange.packets << " packets";
}

// The control of the test above: without security the capture does find the setpoints.
TEST_F(SecurityMultiprocessTest, WithoutSecuritySetpointsAreReadableOnTheWire) {
  const Exchange exchange = SiteAndOperator(LoopbackConfiguration(), LoopbackConfiguration());
  EXPECT_EQ(exchange.site_status, 0);
  EXPECT_GE(exchange.operator_side.joint_states, 1);
  if (!exchange.captured) GTEST_SKIP() << "no packet socket here (needs CAP_NET_RAW)";
  EXPECT_GT(exchange.clear_setpoints, 0);
}

// The secure site and operator in children and an intruder here, all at once: the site counts the
// operator's setpoints and none of the intruder's; the intruder is never matched and gets nothing.
void ExpectIntruderRefused(const std::string& site_config, const std::string& operator_config,
                           const std::string& intruder_config) {
  const uint32_t domain = TestDomain();
  Child site([&] { return RunSite(domain, site_config, seconds(3)); });
  Child op([&] { return RunOperator(domain, operator_config); });
  auto participant = Participant::Create(domain, intruder_config);
  ASSERT_TRUE(participant.ok()) << participant.error().message();
  auto result = Command(*participant, kIntruderTag, [&] { return site.Exited(); });
  ASSERT_TRUE(result.ok()) << result.error().message();
  EXPECT_EQ(site.Join(), 0) << "18: the intruder's setpoints arrived; 17: the operator's did not";
  EXPECT_EQ(op.Join(), 0);
  EXPECT_EQ(result->joint_states, 0);
  EXPECT_EQ(result->writer_matched, 0u);
  EXPECT_EQ(result->reader_matched, 0u);
}

TEST_F(SecurityMultiprocessTest, AParticipantWithoutCredentialsIsRefused) {
  ExpectIntruderRefused(Config("ours", "site"), Config("ours", "operator"), LoopbackConfiguration());
}

TEST_F(SecurityMultiprocessTest, AnIdentityFromAForeignCertificateAuthorityIsRefused) {
  ExpectIntruderRefused(Config("ours", "site"), Config("ours", "operator"), Config("foreign", "operator"));
}

int PublishJointState(uint32_t domain, const std::string& config) {
  auto participant = Participant::Create(domain, config);
  if (!participant) return Fail(40, participant.error());
  auto joints = Writer<JointStateMessage>::Create(*participant, kJointStateTopic, StateQos());
  if (!joints) return Fail(41, joints.error());
  if (auto s = joints->WaitForReaders(1, seconds(60)); !s) return Fail(42, s.error());
  if (auto s = joints->Write(JointState()); !s) return Fail(43, s.error());
  if (auto s = joints->WaitForAcknowledgments(seconds(30)); !s) return Fail(44, s.error());
  return 0;
}

TEST_F(SecurityMultiprocessTest, TheObserverReadsJointStatesButCannotCommand) {
  const uint32_t domain = TestDomain();
  const std::string site_config = Config("ours", "site");
  Child site([&] { return PublishJointState(domain, site_config); });
  auto participant = Participant::Create(domain, Config("ours", "observer"));
  ASSERT_TRUE(participant.ok()) << participant.error().message();
  auto setpoints = Writer<SetpointMessage>::Create(*participant, kSetpointTopic, SetpointQos());
  ASSERT_FALSE(setpoints.ok());
  EXPECT_NE(setpoints.error().message().find("Not Allowed By Security (-13)"), std::string::npos)
      << setpoints.error().message();
  auto tasks = Writer<TaskRequestMessage>::Create(*participant, kTaskRequestTopic, CommandQos());
  ASSERT_FALSE(tasks.ok());
  EXPECT_NE(tasks.error().message().find("Not Allowed By Security (-13)"), std::string::npos);

  auto joints = Reader<JointStateMessage>::Create(*participant, kJointStateTopic, StateQos());
  ASSERT_TRUE(joints.ok()) << joints.error().message();
  std::vector<JointStateMessage> states;
  const MonotonicTime deadline = MonotonicClock::now() + seconds(60);
  while (states.empty() && MonotonicClock::now() < deadline) {
    auto taken = joints->Take(milliseconds(100));
    ASSERT_TRUE(taken.ok());
    for (auto& s : taken->samples) states.push_back(std::move(s));
  }
  EXPECT_EQ(site.Join(), 0);
  ASSERT_EQ(states.size(), 1u);
  EXPECT_EQ(states[0].positions, JointState().positions);
}

}  // namespace
}  // namespace presight::transport
