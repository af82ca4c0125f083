#include "presight/predict/joint_history.h"

#include <algorithm>

#include "presight/util/text.h"

namespace presight::predict {
namespace {

// The index of the first sample with time > t.
std::size_t UpperBound(const std::vector<std::pair<double, robot::JointVector>>& samples, double t) {
  return static_cast<std::size_t>(
      std::upper_bound(samples.begin(), samples.end(), t, [](double v, const auto& s) { return v < s.first; }) -
      samples.begin());
}

}  // namespace

Status JointHistory::Add(double time, const robot::JointVector& q) {
  if (!std::isfinite(time) || !q.allFinite()) {
    return Error(ErrorCode::kInvalidArgument, "joint history: time and joint angles must be finite");
  }
  if (!samples_.empty() && time < samples_.back().first) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("joint history: sample at %s s is older than the last one at %s s",
                              FormatShortest(time).c_str(), FormatShortest(samples_.back().first).c_str()));
  }
  if (!samples_.empty() && time == samples_.back().first) {
    samples_.back().second = q;
  } else {
    samples_.emplace_back(time, q);
  }
  return OkStatus();
}

std::optional<robot::JointVector> JointHistory::At(double time) const {
  if (samples_.empty()) return std::nullopt;
  const std::size_t upper = UpperBound(samples_, time);
  if (upper == 0) return samples_.front().second;
  if (upper == samples_.size()) return samples_.back().second;
  const auto& [t0, q0] = samples_[upper - 1];
  const auto& [t1, q1] = samples_[upper];
  const double s = (time - t0) / (t1 - t0);
  return robot::JointVector(q0 + s * (q1 - q0));
}

robot::JointVector JointHistory::VelocityAt(double time) const {
  const std::size_t upper = UpperBound(samples_, time);
  if (samples_.size() < 2 || upper == 0 || upper == samples_.size()) return robot::JointVector::Zero();
  const auto& [t0, q0] = samples_[upper - 1];
  const auto& [t1, q1] = samples_[upper];
  return (q1 - q0) / (t1 - t0);
}

void JointHistory::DropBefore(double time) {
  const std::size_t upper = UpperBound(samples_, time);
  if (upper >= 2) samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(upper - 1));
}

}  // namespace presight::predict
