#include "presight/transport/security.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string_view>
#include <system_error>

#include "presight/transport/clock_sync.h"
#include "presight/transport/dds.h"
#include "presight/transport/topics.h"
#include "presight/util/file.h"

namespace presight::transport {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCaCert = "ca_cert.pem";
constexpr const char* kCaKey = "ca_key.pem";
constexpr const char* kGovernanceXml = "governance.xml";
constexpr const char* kGovernanceSigned = "governance.p7s";
constexpr const char* kIdentityCert = "cert.pem";
constexpr const char* kIdentityKey = "key.pem";
constexpr const char* kPermissionsXml = "permissions.xml";
constexpr const char* kPermissionsSigned = "permissions.p7s";
constexpr const char* kOpensslConfig = "openssl.cnf";

// The openssl configuration of the certificates: a CA that may sign certificates, and identities
// that may not. Written into the staging folder and removed with it.
constexpr const char* kOpensslConfigText =
    "[ req ]\n"
    "distinguished_name = subject\n"
    "prompt = no\n"
    "[ subject ]\n"
    "[ ca_extensions ]\n"
    "basicConstraints = critical, CA:TRUE\n"
    "keyUsage = critical, keyCertSign, cRLSign, digitalSignature\n"
    "subjectKeyIdentifier = hash\n"
    "[ identity_extensions ]\n"
    "basicConstraints = critical, CA:FALSE\n"
    "keyUsage = critical, digitalSignature, keyAgreement\n"
    "subjectKeyIdentifier = hash\n"
    "authorityKeyIdentifier = keyid\n";

bool IsNameCharacter(char c, bool allow_dot) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
         (allow_dot && c == '.');
}

bool IsName(std::string_view name, bool allow_dot) {
  if (name.empty()) return false;
  for (const char c : name) {
    if (!IsNameCharacter(c, allow_dot)) return false;
  }
  return true;
}

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// ISO 8601 in UTC, e.g. "2026-05-01T12:00:00Z".
std::string UtcIso8601(std::chrono::system_clock::time_point t) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(t);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// The absolute path of `program` on PATH. kNotFound, naming PATH, when it is not there.
Result<std::string> FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  const std::string search = path != nullptr ? path : "";
  std::size_t begin = 0;
  while (begin <= search.size()) {
    std::size_t end = search.find(':', begin);
    if (end == std::string::npos) end = search.size();
    const std::string folder = search.substr(begin, end - begin);
    const fs::path candidate = fs::path(folder.empty() ? "." : folder) / program;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) {
      return fs::absolute(candidate, ec).string();
    }
    begin = end + 1;
  }
  return Error(ErrorCode::kNotFound,
               fmt::format("the `{}` command is not on PATH ({}); DDS Security needs it to make certificates and "
                           "sign documents (Debian package `openssl`)",
                           program, search.empty() ? "PATH is empty" : "PATH=" + search));
}

// Runs `program` with `arguments` (no shell) in `working_dir`, with standard input from /dev/null
// and a umask of 077 (every file it makes is rw-------). Its standard output and error are captured;
// on failure the error gives the command line and what it printed.
Status RunProgram(const std::string& program, const std::vector<std::string>& arguments,
                  const std::string& working_dir) {
  std::string command_line = fs::path(program).filename().string();
  for (const auto& a : arguments) command_line += " " + a;
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    return Error(ErrorCode::kIo, fmt::format("pipe for `{}`: {}", command_line, std::strerror(errno)));
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int error = errno;
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    return Error(ErrorCode::kIo, fmt::format("fork for `{}`: {}", command_line, std::strerror(error)));
  }
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    ::umask(077);
    if (::chdir(working_dir.c_str()) != 0) ::_exit(126);
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  std::string output;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(pipe_fds[0], buffer, sizeof(buffer));
    if (n > 0) {
      output.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(pipe_fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      return Error(ErrorCode::kInternal, fmt::format("waiting for `{}`: {}", command_line, std::strerror(errno)));
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return OkStatus();
  while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
  std::string how;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 126) {
    how = fmt::format("could not enter {}", working_dir);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    how = "could not be started";
  } else if (WIFEXITED(status)) {
    how = fmt::format("exit status {}", WEXITSTATUS(status));
  } else {
    how = fmt::format("killed by signal {}", WTERMSIG(status));
  }
  return Error(ErrorCode::kInternal,
               fmt::format("`{}` failed ({}){}{}", command_line, how, output.empty() ? "" : ": ", output));
}

std::string DomainsXml(const SecurityInitOptions& options) {
  return fmt::format("<domains><id_range><min>{}</min><max>{}</max></id_range></domains>", options.first_domain_id,
                     options.last_domain_id);
}

// Every domain in range: authenticated participants only, discovery, liveliness, and every topic's
// submessages and payloads encrypted, and access control on reading and writing. RTPS-message
// protection stays off: the submessages within are encrypted already.
std::string GovernanceXml(const SecurityInitOptions& options) {
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
      "omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n"
      "    <domain_rule>\n"
      "      {}\n"
      "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
      "      <topic_access_rules>\n"
      "        <topic_rule>\n"
      "          <topic_expression>*</topic_expression>\n"
      "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      "          <enable_read_access_control>true</enable_read_access_control>\n"
      "          <enable_write_access_control>true</enable_write_access_control>\n"
      "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
      "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
      "        </topic_rule>\n"
      "      </topic_access_rules>\n"
      "    </domain_rule>\n"
      "  </domain_access_rules>\n"
      "</dds>\n",
      DomainsXml(options));
}

// The certificate subject of an identity, as openssl's -subj and as permissions write it (no spaces
// after the commas: Cyclone compares the text).
std::string SubjectOption(const std::string& name, const std::string& organization) {
  return fmt::format("/CN={}/O={}", name, organization);
}
std::string SubjectName(const std::string& name, const std::string& organization) {
  return fmt::format("CN={},O={}", name, organization);
}

std::string TopicsXml(const std::vector<std::string>& topics) {
  std::string out = "<topics>";
  for (const auto& t : topics) out += "<topic>" + XmlEscape(t) + "</topic>";
  return out + "</topics>";
}

std::string PermissionsXml(const SecurityRole& role, const SecurityInitOptions& options, const std::string& not_before,
                           const std::string& not_after) {
  std::string rules;
  if (!role.publish.empty()) rules += "        <publish>" + TopicsXml(role.publish) + "</publish>\n";
  if (!role.subscribe.empty()) rules += "        <subscribe>" + TopicsXml(role.subscribe) + "</subscribe>\n";
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
      "omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n"
      "    <grant name=\"{}\">\n"
      "      <subject_name>{}</subject_name>\n"
      "      <validity><not_before>{}</not_before><not_after>{}</not_after></validity>\n"
      "      <allow_rule>\n"
      "        {}\n"
      "{}"
      "      </allow_rule>\n"
      "      <default>DENY</default>\n"
      "    </grant>\n"
      "  </permissions>\n"
      "</dds>\n",
      XmlEscape(role.name), XmlEscape(SubjectName(role.name, options.organization)), not_before, not_after,
      DomainsXml(options), rules);
}

// Every file of a set, relative to its folder.
std::vector<std::string> SetFiles() {
  std::vector<std::string> files = {kCaCert, kCaKey, kGovernanceXml, kGovernanceSigned};
  for (const auto& role : SecurityRoles()) {
    for (const char* f : {kIdentityKey, kIdentityCert, kPermissionsXml, kPermissionsSigned}) {
      files.push_back(role.name + "/" + f);
    }
  }
  return files;
}

bool IsPrivateKey(const std::string& relative) {
  return relative == kCaKey || fs::path(relative).filename() == kIdentityKey;
}

// Removes a folder tree when it goes out of scope.
class RemoveOnExit {
 public:
  explicit RemoveOnExit(fs::path path) : path_(std::move(path)) {}
  RemoveOnExit(const RemoveOnExit&) = delete;
  RemoveOnExit& operator=(const RemoveOnExit&) = delete;
  ~RemoveOnExit() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }

 private:
  fs::path path_;
};

Status MakeFolder(const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) return Error(ErrorCode::kIo, fmt::format("cannot create the folder {}: {}", path.string(), ec.message()));
  return OkStatus();
}

}  // namespace

const std::vector<SecurityRole>& SecurityRoles() {
  static const std::vector<SecurityRole> roles = [] {
    const std::vector<std::string> to_operator = {kJointStateTopic, kToolPoseTopic,    kCameraPoseTopic,
                                                  kSiteStatusTopic, kCameraImageTopic, kCameraCompressedTopic,
                                                  kCameraInfoTopic, kTaskStatusTopic,  kClockPongTopic,
                                                  kAccuracyTopic,   kModelUpdateTopic, kTexturePatchTopic};
    const std::vector<std::string> to_site = {kSetpointTopic, kTaskRequestTopic, kImageReceiptTopic, kClockPingTopic};
    std::vector<std::string> everything = to_operator;
    everything.insert(everything.end(), to_site.begin(), to_site.end());
    std::vector<std::string> operator_publishes = to_site;
    operator_publishes.push_back(kAccuracyTopic);
    return std::vector<SecurityRole>{
        {"site", to_operator, to_site},
        {"operator", operator_publishes, to_operator},
        {"link", everything, everything},
        {"observer",
         {},
         {kCameraImageTopic, kCameraCompressedTopic, kCameraInfoTopic, kCameraPoseTopic, kJointStateTopic,
          kToolPoseTopic, kSiteStatusTopic, kAccuracyTopic, kModelUpdateTopic, kTexturePatchTopic}},
    };
  }();
  return roles;
}

Status SecurityInitOptions::Validate() const {
  if (validity_days < 1 || validity_days > 36500) {
    return Error(ErrorCode::kInvalidArgument, fmt::format("validity_days is {}; it must be 1..36500", validity_days));
  }
  if (last_domain_id > 230) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("last_domain_id is {}; DDS domain ids are 0..230", last_domain_id));
  }
  if (first_domain_id > last_domain_id) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("first_domain_id {} is above last_domain_id {}", first_domain_id, last_domain_id));
  }
  if (!IsName(organization, true)) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("organization '{}' must be letters, digits, '-', '_' and '.'", organization));
  }
  return OkStatus();
}

Result<SecuritySet> InitSecurity(const std::string& dir, const SecurityInitOptions& options) {
  PRESIGHT_TRY(options.Validate());
  if (dir.empty()) return Error(ErrorCode::kInvalidArgument, "the DDS Security folder name is empty");
  PRESIGHT_ASSIGN_OR_RETURN(const std::string openssl, FindOnPath("openssl"));
  const fs::path root(dir);
  const std::vector<std::string> files = SetFiles();
  if (!options.force) {
    for (const auto& f : files) {
      std::error_code ec;
      if (fs::exists(root / f, ec)) {
        return Error(ErrorCode::kRefused, fmt::format("{} already holds a DDS Security set ({} exists); pass "
                                                      "--force to replace it",
                                                      dir, (root / f).string()));
      }
    }
  }
  PRESIGHT_TRY(MakeFolder(root));

  // Everything is made in a staging folder inside `dir` (same file system: the files move by rename).
  static std::atomic<int> counter{0};
  const fs::path staging = root / fmt::format(".security-init-{}-{}", ::getpid(), counter++);
  {
    std::error_code ec;
    fs::remove_all(staging, ec);
  }
  PRESIGHT_TRY(MakeFolder(staging));
  const RemoveOnExit cleanup(staging);
  const std::string work = staging.string();
  PRESIGHT_TRY(WriteFileAtomically((staging / kOpensslConfig).string(), kOpensslConfigText));

  const auto now = std::chrono::system_clock::now();
  const std::string days = std::to_string(options.validity_days);
  const std::string not_before = UtcIso8601(now - std::chrono::hours(1));
  const std::string not_after = UtcIso8601(now + std::chrono::hours(24) * options.validity_days);

  // The CA: a self-signed EC P-256 certificate.
  PRESIGHT_TRY(RunProgram(openssl, {"req",         "-x509",
                                    "-config",     kOpensslConfig,
                                    "-extensions", "ca_extensions",
                                    "-newkey",     "ec",
                                    "-pkeyopt",    "ec_paramgen_curve:prime256v1",
                                    "-nodes",      "-sha256",
                                    "-days",       days,
                                    "-set_serial", "1",
                                    "-subj",       SubjectOption(options.organization + "-ca", options.organization),
                                    "-keyout",     kCaKey,
                                    "-out",        kCaCert},
                          work));
  // Governance, signed by the CA.
  PRESIGHT_TRY(WriteFileAtomically((staging / kGovernanceXml).string(), GovernanceXml(options)));
  PRESIGHT_TRY(RunProgram(openssl,
                          {"smime", "-sign", "-text", "-in", kGovernanceXml, "-out", kGovernanceSigned, "-signer",
                           kCaCert, "-inkey", kCaKey},
                          work));
  // The identities: a key, a certificate signed by the CA, and signed permissions.
  int serial = 2;
  for (const auto& role : SecurityRoles()) {
    PRESIGHT_TRY(MakeFolder(staging / role.name));
    const std::string key = role.name + "/" + kIdentityKey;
    const std::string cert = role.name + "/" + kIdentityCert;
    const std::string request = role.name + "/request.csr";
    const std::string permissions = role.name + "/" + kPermissionsXml;
    const std::string permissions_signed = role.name + "/" + kPermissionsSigned;
    PRESIGHT_TRY(RunProgram(
        openssl,
        {"req", "-new", "-config", kOpensslConfig, "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-sha256", "-subj", SubjectOption(role.name, options.organization), "-keyout", key, "-out", request},
        work));
    PRESIGHT_TRY(RunProgram(
        openssl,
        {"x509", "-req", "-in", request, "-CA", kCaCert, "-CAkey", kCaKey, "-set_serial", std::to_string(serial++),
         "-days", days, "-sha256", "-extfile", kOpensslConfig, "-extensions", "identity_extensions", "-out", cert},
        work));
    PRESIGHT_TRY(
        WriteFileAtomically((staging / permissions).string(), PermissionsXml(role, options, not_before, not_after)));
    PRESIGHT_TRY(RunProgram(openssl,
                            {"smime", "-sign", "-text", "-in", permissions, "-out", permissions_signed, "-signer",
                             kCaCert, "-inkey", kCaKey},
                            work));
  }

  // Modes (openssl made everything rw-------), then into place.
  for (const auto& f : files) {
    std::error_code ec;
    const fs::perms mode = IsPrivateKey(f) ? fs::perms::owner_read | fs::perms::owner_write
                                           : fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                                                 fs::perms::others_read;
    fs::permissions(staging / f, mode, fs::perm_options::replace, ec);
    if (ec)
      return Error(ErrorCode::kIo, fmt::format("cannot set the mode of {}: {}", (staging / f).string(), ec.message()));
  }
  for (const auto& role : SecurityRoles()) PRESIGHT_TRY(MakeFolder(root / role.name));
  for (const auto& f : files) {
    std::error_code ec;
    fs::rename(staging / f, root / f, ec);
    if (ec)
      return Error(ErrorCode::kIo, fmt::format("cannot move {} into place: {}", (root / f).string(), ec.message()));
  }
  return SecuritySet{dir, files, not_after};
}

Result<std::string> SecureLoopbackConfiguration(const std::string& dir, const std::string& identity) {
  if (!IsName(identity, false)) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("DDS Security identity '{}' must be letters, digits, '-' and '_'", identity));
  }
  std::error_code ec;
  const fs::path root = fs::absolute(fs::path(dir), ec);
  if (ec) return Error(ErrorCode::kInvalidArgument, fmt::format("DDS Security folder {}: {}", dir, ec.message()));
  const fs::path identity_dir = root / identity;
  const fs::path ca = root / kCaCert;
  const fs::path governance = root / kGovernanceSigned;
  const fs::path cert = identity_dir / kIdentityCert;
  const fs::path key = identity_dir / kIdentityKey;
  const fs::path permissions = identity_dir / kPermissionsSigned;
  for (const fs::path& f : {ca, governance, cert, key, permissions}) {
    if (!fs::is_regular_file(f, ec)) {
      return Error(ErrorCode::kNotFound,
                   fmt::format("DDS Security file {} is missing (make the set with `presight security init {}`)",
                               f.string(), dir));
    }
  }
  const auto uri = [](const fs::path& p) { return XmlEscape("file:" + p.lexically_normal().string()); };
  const std::string security = fmt::format(
      "<Security>"
      "<Authentication><IdentityCertificate>{}</IdentityCertificate><IdentityCA>{}</IdentityCA>"
      "<PrivateKey>{}</PrivateKey></Authentication>"
      "<AccessControl><Governance>{}</Governance><PermissionsCA>{}</PermissionsCA>"
      "<Permissions>{}</Permissions></AccessControl>"
      "</Security>",
      uri(cert), uri(ca), uri(key), uri(governance), uri(ca), uri(permissions));
  std::string config = LoopbackConfiguration();
  const std::size_t end = config.rfind("</Domain>");
  if (end == std::string::npos) {
    return Error(ErrorCode::kInternal, "LoopbackConfiguration() has no </Domain> to put the Security section in");
  }
  config.insert(end, security);
  return config;
}

}  // namespace presight::transport
