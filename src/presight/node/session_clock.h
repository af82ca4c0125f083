// Site time for the distributed nodes: every process derives it from the wall clock,
//
//   site time [s] = scale * (wall clock [s since the Unix epoch] - epoch)
//
// with the same epoch and scale (command-line options of `presight site`, `link` and `operator`). With
// scale 1 it runs at the speed of the real world; a simulated site that cannot render as fast as the
// world moves runs all three slower (scale < 1), and then every delay, deadline and rate of the
// session is in site time. On one machine the processes share the clock; across machines the operator
// measures the offset to the site with the clock-sync exchange (transport/clock_sync.h).
#pragma once

#include "presight/util/clock.h"
#include "presight/util/status.h"

namespace presight::node {

struct SessionClock {
  double epoch = 0.0;  // [s since the Unix epoch] wall-clock time of site time 0
  double scale = 1.0;  // site seconds per wall second, in (0, 100]

  // Checks that epoch is finite and scale within (0, 100]; the error names the value.
  Status Validate() const;
  // Site time now [s].
  double Now() const;
  // Sleeps until site time `t` (returns at once when it has passed).
  void SleepUntil(double t) const;
  // A wall-clock duration for `site_seconds` of site time.
  Duration WallDuration(double site_seconds) const;
};

// Wall-clock seconds since the Unix epoch now.
double WallNow();

// SessionClock::Now as a SiteClockSource (for the clock-sync server and client). `clock` must outlive it.
class SessionClockSource final : public SiteClockSource {
 public:
  explicit SessionClockSource(const SessionClock& clock) : clock_(&clock) {}
  SiteTime Now() const override;

 private:
  const SessionClock* clock_;
};

}  // namespace presight::node
