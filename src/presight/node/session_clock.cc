#include "presight/node/session_clock.h"

#include <chrono>
#include <cmath>
#include <thread>

#include "presight/util/text.h"

namespace presight::node {

Status SessionClock::Validate() const {
  if (!std::isfinite(epoch)) return Error(ErrorCode::kInvalidArgument, "session clock: epoch is not finite");
  if (!std::isfinite(scale) || scale <= 0.0 || scale > 100.0) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("session clock: time scale %s must be in (0, 100]", FormatShortest(scale).c_str()));
  }
  return OkStatus();
}

double WallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double SessionClock::Now() const {
  return scale * (WallNow() - epoch);
}

void SessionClock::SleepUntil(double t) const {
  const double wait = (t - Now()) / scale;
  if (wait > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
}

Duration SessionClock::WallDuration(double site_seconds) const {
  return FromSeconds(std::max(0.0, site_seconds / scale));
}

SiteTime SessionClockSource::Now() const {
  return SiteTimeFromSeconds(clock_->Now());
}

}  // namespace presight::node
