// JointHistory: a time series of joint angles (commanded or measured), interpolated at any time.
//
// The operator station keeps the trajectory it commanded (site time at which each setpoint takes
// effect) and the joint states the site reports (site time of the measurement); the predictive display
// reads both at t_p and t_r. Between samples the angles are interpolated linearly; before the first
// sample and after the last they are held.
#pragma once

#include <optional>
#include <utility>
#include <vector>

#include "presight/robot/puma560_parameters.h"
#include "presight/util/status.h"

namespace presight::predict {

class JointHistory {
 public:
  // Adds a sample. Times must not decrease (kInvalidArgument names both times); a sample at the time
  // of the last one replaces it. Non-finite values are refused.
  Status Add(double time, const robot::JointVector& q);

  // The angles at `time`, or nullopt when the history is empty.
  std::optional<robot::JointVector> At(double time) const;
  // The velocity of the segment containing `time` [rad/s] (zero outside the samples or when empty).
  robot::JointVector VelocityAt(double time) const;

  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  double first_time() const { return samples_.empty() ? 0.0 : samples_.front().first; }
  double last_time() const { return samples_.empty() ? 0.0 : samples_.back().first; }

  // Forgets samples older than `time`, keeping the last one before it so that At(time) is unchanged.
  void DropBefore(double time);

 private:
  std::vector<std::pair<double, robot::JointVector>> samples_;
};

}  // namespace presight::predict
