// `presight security init` as a user runs it: a set is made and listed, an existing one is kept
// unless --force is given, and bad options are usage errors.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "run_command.h"

namespace presight {
namespace {

namespace fs = std::filesystem;
using testing::RunPresight;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class SecurityCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("presight_security_cli_" + std::to_string(getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SecurityCliTest, InitMakesASetAndRefusesToOverwriteItWithoutForce) {
  const auto made = RunPresight("security init '" + dir_.string() + "' --validity-days 30");
  ASSERT_EQ(made.exit_status, 0) << made.err;
  EXPECT_NE(made.out.find(dir_.string() + "/site/key.pem"), std::string::npos) << made.out;
  EXPECT_NE(made.out.find(dir_.string() + "/observer/permissions.p7s"), std::string::npos);
  EXPECT_NE(made.out.find("valid until"), std::string::npos);
  struct stat st {};
  ASSERT_EQ(::stat((dir_ / "operator" / "key.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string ca = Slurp(dir_ / "ca_cert.pem");

  const auto again = RunPresight("security init '" + dir_.string() + "'");
  EXPECT_EQ(again.exit_status, 1);
  EXPECT_EQ(again.out, "");
  EXPECT_NE(again.err.find("presight: error: " + dir_.string() + " already holds a DDS Security set"),
            std::string::npos)
      << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos);
  EXPECT_EQ(Slurp(dir_ / "ca_cert.pem"), ca);

  const auto forced = RunPresight("security init '" + dir_.string() + "' --force");
  ASSERT_EQ(forced.exit_status, 0) << forced.err;
  EXPECT_NE(Slurp(dir_ / "ca_cert.pem"), ca);
}

TEST_F(SecurityCliTest, BadUsageIsRefused) {
  EXPECT_EQ(RunPresight("security init").exit_status, 2);
  const auto zero = RunPresight("security init '" + dir_.string() + "' --validity-days 0");
  EXPECT_EQ(zero.exit_status, 2);
  EXPECT_NE(zero.err.find("--validity-days"), std::string::npos) << zero.err;
  EXPECT_FALSE(fs::exists(dir_));
}

}  // namespace
}  // namespace presight
