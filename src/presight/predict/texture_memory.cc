#include "presight/predict/texture_memory.h"

#include <algorithm>
#include <cmath>

#include "presight/util/text.h"

namespace presight::predict {
namespace {

int64_t TotalPixels(const Keyframe& k) {
  int64_t total = 0;
  for (const auto& [part, pixels] : k.part_pixels) total += pixels;
  return total;
}

}  // namespace

Status TextureMemoryOptions::Validate() const {
  if (slots < 1 || slots > render::kMaxSources) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("texture memory: slots = %d must be in 1..%d", slots, render::kMaxSources));
  }
  if (!std::isfinite(older_weight) || older_weight <= 0.0 || older_weight > 1.0) {
    return Error(ErrorCode::kInvalidArgument, "texture memory: older_weight must be in (0, 1]");
  }
  if (!std::isfinite(min_gain) || min_gain < 0.0 || !std::isfinite(max_age) || max_age <= 0.0) {
    return Error(ErrorCode::kInvalidArgument, "texture memory: min_gain >= 0 and max_age > 0 required");
  }
  return OkStatus();
}

TextureMemory::TextureMemory(TextureMemoryOptions options) : options_(options) {
  PRESIGHT_CHECK(options_.Validate().ok());
}

double TextureMemory::RecencyWeight(int rank) const {
  return std::pow(options_.older_weight, rank);
}

Status TextureMemory::Add(Keyframe keyframe) {
  if (!keyframes_.empty() && keyframe.time < keyframes_.front().time) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("texture memory: image of %s s is older than the newest held (%s s)",
                              FormatShortest(keyframe.time).c_str(), FormatShortest(keyframes_.front().time).c_str()));
  }
  keyframe.id = next_id_++;
  std::vector<Keyframe> candidates = std::move(keyframes_);
  keyframes_.clear();
  const double newest_time = keyframe.time;
  const double threshold = options_.min_gain * static_cast<double>(std::max<int64_t>(TotalPixels(keyframe), 1));
  std::map<int, int64_t> best = keyframe.part_pixels;
  keyframes_.push_back(std::move(keyframe));

  std::erase_if(candidates, [&](const Keyframe& k) { return newest_time - k.time > options_.max_age; });
  while (static_cast<int>(keyframes_.size()) < options_.slots && !candidates.empty()) {
    double best_gain = -1.0;
    std::size_t best_index = 0;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      double gain = 0.0;
      for (const auto& [part, pixels] : candidates[i].part_pixels) {
        const auto it = best.find(part);
        gain += static_cast<double>(std::max<int64_t>(0, pixels - (it == best.end() ? 0 : it->second)));
      }
      // Ties go to the newer keyframe (candidates are newest first).
      if (gain > best_gain) {
        best_gain = gain;
        best_index = i;
      }
    }
    if (best_gain < threshold || best_gain <= 0.0) break;
    Keyframe chosen = std::move(candidates[best_index]);
    candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(best_index));
    for (const auto& [part, pixels] : chosen.part_pixels) best[part] = std::max(best[part], pixels);
    keyframes_.push_back(std::move(chosen));
  }
  // Keep them newest first, so that the rank is the age order.
  std::stable_sort(keyframes_.begin(), keyframes_.end(),
                   [](const Keyframe& a, const Keyframe& b) { return a.time > b.time; });
  return OkStatus();
}

void TextureMemory::Invalidate(const std::vector<int>& part_ids) {
  if (keyframes_.size() <= 1) return;
  auto sees = [&](const Keyframe& k) {
    return std::any_of(part_ids.begin(), part_ids.end(), [&](int p) {
      const auto it = k.part_pixels.find(p);
      return it != k.part_pixels.end() && it->second > 0;
    });
  };
  keyframes_.erase(std::remove_if(keyframes_.begin() + 1, keyframes_.end(), sees), keyframes_.end());
}

void TextureMemory::ForgetOlder() {
  if (keyframes_.size() > 1) keyframes_.resize(1);
}

Status TextureMemory::Upload(render::SceneRenderer& renderer) {
  // Keyframes keep their slot while they are held, so that a new image costs one upload (its own).
  std::array<bool, render::kMaxSources> keep{};
  for (int slot = 0; slot < render::kMaxSources; ++slot) {
    keep[slot] = std::any_of(keyframes_.begin(), keyframes_.end(), [&](const Keyframe& k) {
      return slot_keyframe_[slot] != 0 && k.id == slot_keyframe_[slot];
    });
    if (!keep[slot] && slot_keyframe_[slot] != 0) {
      renderer.ClearSource(slot);
      slot_keyframe_[slot] = 0;
    }
  }
  for (std::size_t rank = 0; rank < keyframes_.size(); ++rank) {
    const Keyframe& k = keyframes_[rank];
    int slot = -1;
    for (int s = 0; s < render::kMaxSources; ++s) {
      if (slot_keyframe_[s] == k.id) slot = s;
    }
    if (slot < 0) {
      for (int s = 0; s < render::kMaxSources && slot < 0; ++s) {
        if (slot_keyframe_[s] == 0) slot = s;
      }
      PRESIGHT_CHECK(slot >= 0);  // at most kMaxSources keyframes are held
      PRESIGHT_TRY(renderer.SetSource(slot, k.source, k.snapshot));
      slot_keyframe_[slot] = k.id;
    }
    renderer.SetSourceWeight(slot, RecencyWeight(static_cast<int>(rank)));
  }
  return OkStatus();
}

}  // namespace presight::predict
