// `presight security init DIR`: a DDS Security set for presight's processes (transport/security.h):
// a certificate authority, the site, operator, link and observer identities, and the governance and
// permissions documents signed by the authority.
#include <cstdio>
#include <memory>
#include <string>

#include "presight/exe/command.h"
#include "presight/transport/security.h"

namespace presight::exe {
namespace {

struct SecurityInitArguments {
  std::string dir;
  bool force = false;
  int validity_days = transport::SecurityInitOptions().validity_days;
};

int RunSecurityInit(const SecurityInitArguments& args) {
  transport::SecurityInitOptions options;
  options.force = args.force;
  options.validity_days = args.validity_days;
  auto made = transport::InitSecurity(args.dir, options);
  if (!made) return ReportError(made.error());
  std::printf("DDS Security set in %s, valid until %s, domains %u..%u:\n", made->dir.c_str(), made->not_after.c_str(),
              options.first_domain_id, options.last_domain_id);
  for (const auto& f : made->files) std::printf("  %s/%s\n", made->dir.c_str(), f.c_str());
  std::printf("identities:\n");
  for (const auto& role : transport::SecurityRoles()) {
    std::printf("  %-9s publishes %zu topics, subscribes to %zu\n", role.name.c_str(), role.publish.size(),
                role.subscribe.size());
  }
  std::printf(
      "private keys are rw------- ; keep %s/ca_key.pem off the nodes, and give each node only the CA\n"
      "certificate, the governance and its own identity folder\n",
      made->dir.c_str());
  return 0;
}

}  // namespace

void RegisterSecurityCommands(CommandRegistry& registry) {
  CLI::App* group = registry.AddGroup(nullptr, "security", "DDS Security: certificates, governance and permissions");
  auto args = std::make_shared<SecurityInitArguments>();
  CLI::App* init = registry.AddCommand(
      group, "init",
      "Make a certificate authority, the site, operator, link and observer identities, and signed governance "
      "and permissions in DIR (runs openssl)",
      [args] { return RunSecurityInit(*args); });
  init->add_option("dir", args->dir, "The folder of the set (made when missing)")->required();
  init->add_flag("--force", args->force, "Replace a set that DIR holds already");
  init->add_option("--validity-days", args->validity_days, "Days the certificates and permissions are valid")
      ->check(CLI::Range(1, 36500))
      ->capture_default_str();
}

}  // namespace presight::exe
