// The link node (`presight link`): a wide-area link between the site's DDS domain and the operator's,
// emulated (the kernel here has no netem). Like a DDS routing service it bridges every topic of
// transport/topics.h (and the clock-sync pair) between the two domains with the same QoS, and puts
// each sample through an emulated link per direction (transport/link_emulator.h, in site time):
// one-way delay, jitter, a bandwidth cap shared by all topics of that direction, random loss,
// reordering, a queue limit and scheduled outages.
//
// Loss and outages follow the topic's reliability: a best-effort sample (setpoints, images) is gone;
// a reliable one (task requests and status, joint states, site status, receipts, clock sync) is sent
// again one round trip later, as DDS's own repair would, so that commands keep exactly-once
// delivery across a lossy link. The link's own writers assert liveliness on each side, so liveliness
// there tells that the link is up; that the far end still speaks is seen from the data itself (the
// site's deadman is its controller's watchdog on the setpoints it receives).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>

#include "presight/node/session_clock.h"
#include "presight/transport/link_emulator.h"
#include "presight/util/status.h"

namespace presight::node {

struct LinkOptions {
  uint32_t site_domain = 0;
  uint32_t operator_domain = 1;
  std::string site_config;      // Cyclone XML for the site-side participant
  std::string operator_config;  // ... and the operator side
  SessionClock clock;
  double duration = 30.0;          // [s] site time to run
  transport::LinkConfig uplink;    // operator -> site (delay etc. in site seconds)
  transport::LinkConfig downlink;  // site -> operator

  Status Validate() const;
};

struct LinkDirectionReport {
  transport::LinkStatistics statistics;
  int64_t resent = 0;                        // reliable samples sent again after a loss
  std::map<std::string, int64_t> delivered;  // per topic
  int64_t rejected = 0;                      // malformed samples taken and dropped
};

struct LinkReport {
  LinkDirectionReport uplink;
  LinkDirectionReport downlink;
};

// Runs until `duration` of site time has passed or `stop` becomes true.
Result<LinkReport> RunLink(const LinkOptions& options, const std::atomic<bool>& stop);
std::string LinkReportJson(const LinkReport& report);

}  // namespace presight::node
