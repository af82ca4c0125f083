// DDS Security for presight's processes: a certificate authority, one identity per kind of node,
// signed governance and permissions, and the Cyclone DDS configuration that uses them.
//
// DDS Security (OMG DDS-Security 1.1, through the authentication, access-control and cryptography
// plugins Cyclone DDS ships) gives each participant an X.509 identity signed by a certificate
// authority (CA). Two participants talk only after each has checked the other's certificate against
// its own CA and a challenge-response handshake; then
//   - the governance document (signed by the CA, the same for every node) says that discovery,
//     liveliness and every topic are authenticated and encrypted (AES-256-GCM) and that participants
//     without credentials are not admitted;
//   - each identity's permissions document (signed by the CA) lists the topics that identity may
//     publish and subscribe to, on domains first_domain_id..last_domain_id; everything else is denied.
//
// The identities (SecurityRoles()):
//   site      publishes site -> operator (joint states, tool pose, images, camera info and pose, task
//             status, site status, clock pongs, accuracy); subscribes operator -> site (setpoints,
//             task requests, image receipts, clock pings)
//   operator  the reverse, and accuracy both ways
//   link      the wide-area link emulator, which bridges both directions: every topic both ways
//   observer  subscribes to images, camera info and pose, joint states, tool pose, site status and
//             accuracy; publishes nothing, so it cannot command the site
//
//   auto made = InitSecurity("keys", SecurityInitOptions{});          // runs `openssl`
//   auto xml = SecureLoopbackConfiguration("keys", "operator");
//   auto participant = Participant::Create(7, *xml);
//
// A writer the permissions do not allow fails to be created: dds_create_writer's error
// "Not Allowed By Security (-13)" (see dds.h). A participant with a certificate from another CA, or
// with none, is never matched: nothing it publishes arrives and it receives nothing.
//
// Files under DIR (private keys rw------- , the rest rw-r--r--):
//   ca_cert.pem ca_key.pem                the CA (identity CA and permissions CA); keep ca_key.pem off
//                                         the nodes once the identities are made
//   governance.xml governance.p7s         the governance document and its signed form (S/MIME)
//   <identity>/cert.pem <identity>/key.pem             the identity's certificate and private key
//   <identity>/permissions.xml <identity>/permissions.p7s  its permissions, plain and signed
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "presight/util/status.h"

namespace presight::transport {

// What one identity may do.
struct SecurityRole {
  std::string name;                    // "site", "operator", "link", "observer"
  std::vector<std::string> publish;    // topic names (topics.h, clock_sync.h)
  std::vector<std::string> subscribe;  // topic names
};

// The four identities InitSecurity makes, in the order above.
const std::vector<SecurityRole>& SecurityRoles();

struct SecurityInitOptions {
  // Certificates and permissions are valid from now (permissions from an hour ago, for clocks a
  // little behind) for this many days. Validity is checked against each node's clock.
  int validity_days = 365;
  // The domain ids governance and permissions cover (Cyclone's range is 0..230; the link emulator
  // bridges two domains, so the default covers them all).
  uint32_t first_domain_id = 0;
  uint32_t last_domain_id = 230;
  // The organisation (O=) of every certificate's subject: letters, digits, '-', '_' and '.'.
  std::string organization = "presight";
  // Replace an existing set in the folder (otherwise InitSecurity refuses).
  bool force = false;

  // validity_days 1..36500, first <= last <= 230, organisation as above; the error names the field.
  Status Validate() const;
};

// What InitSecurity made.
struct SecuritySet {
  std::string dir;                 // the folder, as given
  std::vector<std::string> files;  // every file written, relative to dir, in the order made
  std::string not_after;           // end of validity, UTC, ISO 8601 ("2026-05-01T12:00:00Z")
};

// Makes a complete set in `dir` (created with its parents when missing) by running the `openssl`
// command line: the CA (EC P-256, self-signed), the governance document, and for each of
// SecurityRoles() a key, a certificate signed by the CA and a permissions document; both kinds of
// document are signed by the CA with `openssl smime -sign -text`. Everything is made in a fresh
// folder inside `dir` first and moved into place only when all of it succeeded, so a failure leaves
// `dir` as it was. Errors: the option's Validate error; kNotFound when `openssl` is not on PATH;
// kRefused when `dir` already holds a set (any of its files) and options.force is false, naming the
// file; kIo for folders or files that cannot be made; kInternal with the openssl command and its
// error output when it fails.
Result<SecuritySet> InitSecurity(const std::string& dir, const SecurityInitOptions& options);

// A Cyclone DDS XML configuration: LoopbackConfiguration() (dds.h) with a DDS Security section that
// makes the participant the identity `identity` of the set in `dir` (file: URIs of absolute paths).
// All participants of one process on one domain share this configuration, so one process is one
// identity per domain. Errors: kInvalidArgument for an identity name other than letters, digits, '-'
// and '_'; kNotFound naming the first missing file (ca_cert.pem, governance.p7s, the identity's
// cert.pem, key.pem or permissions.p7s).
Result<std::string> SecureLoopbackConfiguration(const std::string& dir, const std::string& identity);

}  // namespace presight::transport
