#include "presight/transport/security.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/topics.h"
#include "presight/util/file.h"

namespace presight::transport {
namespace {

namespace fs = std::filesystem;

// A fresh folder of this test process, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("presight_security_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  fs::path path() const { return path_; }

 private:
  fs::path path_;
};

// A domain of this test process alone; `n` tells the tests' domains apart (each process has one
// configuration per domain).
uint32_t TestDomain(uint32_t n) {
  return static_cast<uint32_t>(getpid() % 150 + 20 + n);
}

mode_t ModeOf(const fs::path& path) {
  struct stat st {};
  PRESIGHT_CHECK(::stat(path.c_str(), &st) == 0, path.string());
  return st.st_mode & 0777;
}

std::string Slurp(const fs::path& path) {
  auto text = ReadFileText(path.string());
  PRESIGHT_CHECK(text.ok(), text.error().message());
  return *text;
}

const SecurityRole& Role(const std::string& name) {
  const auto& roles = SecurityRoles();
  const auto it = std::find_if(roles.begin(), roles.end(), [&](const SecurityRole& r) { return r.name == name; });
  PRESIGHT_CHECK(it != roles.end(), name);
  return *it;
}

template <typename Message>
Status WriterOk(const Participant& participant, const std::string& topic) {
  auto writer = Writer<Message>::Create(participant, topic, StateQos());
  if (!writer) return writer.error();
  return OkStatus();
}

template <typename Message>
Status ReaderOk(const Participant& participant, const std::string& topic) {
  auto reader = Reader<Message>::Create(participant, topic, StateQos());
  if (!reader) return reader.error();
  return OkStatus();
}

// Creates a writer (or reader) of the message type that `topic` carries (topics.h, clock_sync.h).
Status Endpoint(const Participant& participant, const std::string& topic, bool writer) {
  const auto make = [&]<typename Message>() {
    return writer ? WriterOk<Message>(participant, topic) : ReaderOk<Message>(participant, topic);
  };
  if (topic == kSetpointTopic) return make.operator()<SetpointMessage>();
  if (topic == kTaskRequestTopic) return make.operator()<TaskRequestMessage>();
  if (topic == kImageReceiptTopic) return make.operator()<ImageReceiptMessage>();
  if (topic == kTaskStatusTopic) return make.operator()<TaskStatusMessage>();
  if (topic == kJointStateTopic) return make.operator()<JointStateMessage>();
  if (topic == kToolPoseTopic || topic == kCameraPoseTopic) return make.operator()<PoseStampedMessage>();
  if (topic == kSiteStatusTopic) return make.operator()<SiteStatusMessage>();
  if (topic == kCameraImageTopic) return make.operator()<ImageMessage>();
  if (topic == kCameraCompressedTopic) return make.operator()<CompressedImageMessage>();
  if (topic == kCameraInfoTopic) return make.operator()<CameraInfoMessage>();
  if (topic == kAccuracyTopic) return make.operator()<AccuracyMessage>();
  if (topic == kClockPingTopic || topic == kClockPongTopic) return make.operator()<ClockSyncMessage>();
  return Error(ErrorCode::kNotFound, "no message type for topic " + topic);
}

std::vector<std::string> AllTopics() {
  return {kSetpointTopic,   kTaskRequestTopic, kImageReceiptTopic, kTaskStatusTopic,  kJointStateTopic,
          kToolPoseTopic,   kCameraPoseTopic,  kSiteStatusTopic,   kCameraImageTopic, kCameraCompressedTopic,
          kCameraInfoTopic, kAccuracyTopic,    kClockPingTopic,    kClockPongTopic};
}

bool Contains(const std::vector<std::string>& list, const std::string& item) {
  return std::find(list.begin(), list.end(), item) != list.end();
}

// One set for the tests that only read it (making one runs openssl some twenty times).
class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    auto made = InitSecurity(dir_->str(), SecurityInitOptions{});
    PRESIGHT_CHECK(made.ok(), made.error().message());
    made_ = new SecuritySet(*made);
  }
  static void TearDownTestSuite() {
    delete made_;
    delete dir_;
  }
  static TempDir* dir_;
  static SecuritySet* made_;
};
TempDir* SecurityTest::dir_ = nullptr;
SecuritySet* SecurityTest::made_ = nullptr;

TEST_F(SecurityTest, InitMakesEveryFileAndKeepsPrivateKeysPrivate) {
  const fs::path root = dir_->path();
  EXPECT_EQ(made_->dir, dir_->str());
  ASSERT_EQ(made_->files.size(), 4u + 4u * SecurityRoles().size());
  for (const auto& f : made_->files) {
    ASSERT_TRUE(fs::is_regular_file(root / f)) << f;
    const bool key = fs::path(f).filename() == "key.pem" || f == "ca_key.pem";
    EXPECT_EQ(ModeOf(root / f), key ? 0600u : 0644u) << f;
  }
  // Nothing else is left behind (the staging folder, requests, openssl's configuration).
  std::size_t regular = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) regular += entry.is_regular_file() ? 1 : 0;
  EXPECT_EQ(regular, made_->files.size());
  EXPECT_TRUE(Slurp(root / "ca_key.pem").find("PRIVATE KEY") != std::string::npos);
  EXPECT_TRUE(Slurp(root / "site" / "cert.pem").find("BEGIN CERTIFICATE") != std::string::npos);
  EXPECT_EQ(made_->not_after.size(), 20u) << made_->not_after;
}

TEST_F(SecurityTest, GovernanceEncryptsAndAdmitsOnlyAuthenticatedParticipants) {
  const std::string governance = Slurp(dir_->path() / "governance.xml");
  EXPECT_NE(governance.find("<allow_unauthenticated_participants>false<"), std::string::npos);
  EXPECT_NE(governance.find("<discovery_protection_kind>ENCRYPT<"), std::string::npos);
  EXPECT_NE(governance.find("<data_protection_kind>ENCRYPT<"), std::string::npos);
  EXPECT_NE(governance.find("<min>0</min><max>230</max>"), std::string::npos);
  // The signed form: S/MIME, clear-signed, the document inside as text.
  const std::string signed_governance = Slurp(dir_->path() / "governance.p7s");
  EXPECT_NE(signed_governance.find("multipart/signed"), std::string::npos);
  EXPECT_NE(signed_governance.find("<allow_unauthenticated_participants>false<"), std::string::npos);
}

TEST_F(SecurityTest, PermissionsNameTheSubjectAndTheTopics) {
  const std::string site = Slurp(dir_->path() / "site" / "permissions.xml");
  EXPECT_NE(site.find("<subject_name>CN=site,O=presight</subject_name>"), std::string::npos);
  EXPECT_NE(site.find("<topic>rt/presight/setpoints</topic>"), std::string::npos);
  EXPECT_NE(site.find("<default>DENY</default>"), std::string::npos);
  const std::string observer = Slurp(dir_->path() / "observer" / "permissions.xml");
  EXPECT_EQ(observer.find("<publish>"), std::string::npos);
  EXPECT_EQ(observer.find("rt/presight/setpoints"), std::string::npos);
  EXPECT_NE(observer.find("<topic>rt/joint_states</topic>"), std::string::npos);
}

TEST_F(SecurityTest, RolesCoverTheirDirections) {
  const SecurityRole& site = Role("site");
  const SecurityRole& op = Role("operator");
  const SecurityRole& link = Role("link");
  const SecurityRole& observer = Role("observer");
  for (const auto& t : AllTopics()) {
    EXPECT_TRUE(Contains(site.publish, t) || Contains(site.subscribe, t)) << t;
    EXPECT_TRUE(Contains(link.publish, t) && Contains(link.subscribe, t)) << t;
    // Whatever one end publishes, the other subscribes to (accuracy comes from either side).
    if (Contains(site.publish, t)) {
      EXPECT_TRUE(Contains(op.subscribe, t)) << t;
    }
    if (Contains(op.publish, t) && t != kAccuracyTopic) {
      EXPECT_TRUE(Contains(site.subscribe, t)) << t;
    }
  }
  EXPECT_TRUE(observer.publish.empty());
  EXPECT_FALSE(Contains(site.publish, kSetpointTopic));
  EXPECT_TRUE(Contains(op.publish, kSetpointTopic));
  EXPECT_TRUE(Contains(site.publish, kClockPongTopic));
  EXPECT_TRUE(Contains(op.publish, kClockPingTopic));
}

TEST_F(SecurityTest, ConfigurationIsLoopbackWithASecuritySection) {
  auto xml = SecureLoopbackConfiguration(dir_->str(), "operator");
  ASSERT_TRUE(xml.ok()) << xml.error().message();
  const std::string loopback = LoopbackConfiguration();
  const std::string tail = "</Domain></CycloneDDS>";
  EXPECT_EQ(xml->substr(0, loopback.size() - tail.size()), loopback.substr(0, loopback.size() - tail.size()));
  EXPECT_TRUE(xml->ends_with(tail));
  const std::string root = fs::absolute(dir_->path()).lexically_normal().string();
  EXPECT_NE(xml->find("<IdentityCertificate>file:" + root + "/operator/cert.pem<"), std::string::npos) << *xml;
  EXPECT_NE(xml->find("<PrivateKey>file:" + root + "/operator/key.pem<"), std::string::npos);
  EXPECT_NE(xml->find("<IdentityCA>file:" + root + "/ca_cert.pem<"), std::string::npos);
  EXPECT_NE(xml->find("<Governance>file:" + root + "/governance.p7s<"), std::string::npos);
  EXPECT_NE(xml->find("<Permissions>file:" + root + "/operator/permissions.p7s<"), std::string::npos);
}

TEST_F(SecurityTest, EachIdentityMayCreateExactlyTheEndpointsItsPermissionsAllow) {
  uint32_t n = 0;
  for (const SecurityRole& role : SecurityRoles()) {
    auto xml = SecureLoopbackConfiguration(dir_->str(), role.name);
    ASSERT_TRUE(xml.ok()) << xml.error().message();
    auto participant = Participant::Create(TestDomain(n++), *xml);
    ASSERT_TRUE(participant.ok()) << role.name << ": " << participant.error().message();
    for (const auto& topic : AllTopics()) {
      const Status w = Endpoint(*participant, topic, true);
      if (Contains(role.publish, topic)) {
        EXPECT_TRUE(w.ok()) << role.name << " writer " << topic << ": " << w.error().message();
      } else {
        ASSERT_FALSE(w.ok()) << role.name << " may write " << topic;
        EXPECT_NE(w.error().message().find("Not Allowed By Security (-13)"), std::string::npos) << w.error().message();
      }
      const Status r = Endpoint(*participant, topic, false);
      if (Contains(role.subscribe, topic)) {
        EXPECT_TRUE(r.ok()) << role.name << " reader " << topic << ": " << r.error().message();
      } else {
        ASSERT_FALSE(r.ok()) << role.name << " may read " << topic;
        EXPECT_NE(r.error().message().find("Not Allowed By Security (-13)"), std::string::npos) << r.error().message();
      }
    }
  }
}

TEST(SecurityInitTest, RefusesAnExistingSetUnlessForced) {
  TempDir dir;
  ASSERT_TRUE(InitSecurity(dir.str(), SecurityInitOptions{}).ok());
  const std::string ca = Slurp(dir.path() / "ca_cert.pem");
  auto again = InitSecurity(dir.str(), SecurityInitOptions{});
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code(), ErrorCode::kRefused);
  EXPECT_NE(again.error().message().find((dir.path() / "ca_cert.pem").string()), std::string::npos)
      << again.error().message();
  EXPECT_NE(again.error().message().find("--force"), std::string::npos);
  EXPECT_EQ(Slurp(dir.path() / "ca_cert.pem"), ca);
  // One file of a set is enough to refuse.
  fs::remove(dir.path() / "ca_cert.pem");
  fs::remove(dir.path() / "ca_key.pem");
  EXPECT_FALSE(InitSecurity(dir.str(), SecurityInitOptions{}).ok());

  SecurityInitOptions force;
  force.force = true;
  force.validity_days = 30;
  auto replaced = InitSecurity(dir.str(), force);
  ASSERT_TRUE(replaced.ok()) << replaced.error().message();
  EXPECT_NE(Slurp(dir.path() / "ca_cert.pem"), ca);
  EXPECT_EQ(ModeOf(dir.path() / "site" / "key.pem"), 0600u);
}

TEST(SecurityInitTest, OptionsAreValidated) {
  TempDir dir;
  SecurityInitOptions options;
  options.validity_days = 0;
  auto made = InitSecurity(dir.str(), options);
  ASSERT_FALSE(made.ok());
  EXPECT_EQ(made.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(made.error().message().find("validity_days"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.path()));
  options = SecurityInitOptions{};
  options.last_domain_id = 231;
  EXPECT_NE(options.Validate().error().message().find("last_domain_id"), std::string::npos);
  options = SecurityInitOptions{};
  options.first_domain_id = 9;
  options.last_domain_id = 8;
  EXPECT_NE(options.Validate().error().message().find("first_domain_id"), std::string::npos);
  options = SecurityInitOptions{};
  options.organization = "A, B";
  EXPECT_NE(options.Validate().error().message().find("organization"), std::string::npos);
  EXPECT_TRUE(SecurityInitOptions{}.Validate().ok());
}

TEST(SecurityInitTest, SaysSoWhenOpensslIsNotOnPath) {
  TempDir dir;
  const char* old = std::getenv("PATH");
  const std::string saved = old != nullptr ? old : "";
  ::setenv("PATH", "/nonexistent-presight-path", 1);
  auto made = InitSecurity(dir.str(), SecurityInitOptions{});
  ::setenv("PATH", saved.c_str(), 1);
  ASSERT_FALSE(made.ok());
  EXPECT_EQ(made.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(made.error().message().find("`openssl` command is not on PATH"), std::string::npos)
      << made.error().message();
  EXPECT_NE(made.error().message().find("/nonexistent-presight-path"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.path()));
}

TEST(SecurityConfigurationTest, AMissingFileIsNamed) {
  TempDir dir;
  auto none = SecureLoopbackConfiguration(dir.str(), "site");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(none.error().message().find("ca_cert.pem is missing"), std::string::npos) << none.error().message();
  EXPECT_NE(none.error().message().find("presight security init"), std::string::npos);

  ASSERT_TRUE(InitSecurity(dir.str(), SecurityInitOptions{}).ok());
  ASSERT_TRUE(SecureLoopbackConfiguration(dir.str(), "observer").ok());
  fs::remove(dir.path() / "observer" / "key.pem");
  auto no_key = SecureLoopbackConfiguration(dir.str(), "observer");
  ASSERT_FALSE(no_key.ok());
  EXPECT_NE(no_key.error().message().find((dir.path() / "observer" / "key.pem").string() + " is missing"),
            std::string::npos)
      << no_key.error().message();
  auto unknown = SecureLoopbackConfiguration(dir.str(), "visitor");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message().find("visitor/cert.pem is missing"), std::string::npos);
  auto bad = SecureLoopbackConfiguration(dir.str(), "../site");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace presight::transport
