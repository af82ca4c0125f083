// TextureMemory: the received images the display keeps as texture, beyond the seed's memory-less method.
//
// Seed 000 textures the model from the latest image only, so a surface hidden in it shows black. The
// texture memory keeps up to `slots` keyframes (received images with the model at their time t_r): the
// newest always, and older ones chosen for what the newer ones do not show. For each keyframe the
// display measures how many source pixels each surface (part id) covers (the model at t_r drawn from
// the source camera: resolution and viewing angle together, and visibility, since hidden surfaces get
// no pixels). After every new image the older keyframes are chosen greedily: the next one kept is the
// one that adds the most coverage, sum over parts of max(0, pixels_k(p) - best so far(p)), as long as it
// adds at least `min_gain` of the newest frame's pixels; the others are forgotten.
//
// When the renderer blends the keyframes, each is weighted (besides its own per-pixel resolution and
// angle, scene_renderer.h) by recency: 1 for the newest, `older_weight`^rank for the rank-th older
// one, so that the newest image wins wherever it sees a surface and older images only fill what it
// does not see. Old texture is replaced when illumination or content changes: Invalidate drops every
// older keyframe that sees a changed surface (flagged by the accuracy monitor), and a lighting change
// drops all of them (ForgetOlder).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "presight/model/scene.h"
#include "presight/render/scene_renderer.h"
#include "presight/util/status.h"

namespace presight::predict {

struct Keyframe {
  int64_t id = 0;     // assigned by TextureMemory::Add, increasing
  double time = 0.0;  // t_r [s]
  render::SourceImage source;
  model::SceneSnapshot snapshot;       // the model at t_r
  std::map<int, int64_t> part_pixels;  // source pixels per part id (coverage)
};

struct TextureMemoryOptions {
  int slots = render::kMaxSources;  // keyframes kept, newest included (1 .. kMaxSources)
  double older_weight = 0.05;       // recency factor per rank of age
  double min_gain = 0.01;           // fraction of the newest keyframe's pixels an older one must add
  double max_age = 300.0;           // [s] keyframes older than this (relative to the newest) are dropped

  Status Validate() const;
};

class TextureMemory {
 public:
  explicit TextureMemory(TextureMemoryOptions options = {});

  // Adds the newest keyframe (its time must not be older than the newest held: kInvalidArgument) and
  // re-chooses the older ones.
  Status Add(Keyframe keyframe);
  // Drops the older keyframes that see any of `part_ids` (the newest stays: it shows the change).
  void Invalidate(const std::vector<int>& part_ids);
  // Drops every keyframe but the newest (a lighting change).
  void ForgetOlder();

  // Newest first.
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  // The recency weight of the keyframe at `rank` (0 = newest).
  double RecencyWeight(int rank) const;

  // Puts the keyframes into the renderer's source slots: a keyframe keeps its slot while it is held,
  // so only new keyframes are uploaded; slots of forgotten keyframes are emptied; every slot's weight
  // is set to its keyframe's recency weight.
  Status Upload(render::SceneRenderer& renderer);

  const TextureMemoryOptions& options() const { return options_; }

 private:
  TextureMemoryOptions options_;
  std::vector<Keyframe> keyframes_;
  std::array<int64_t, render::kMaxSources> slot_keyframe_{};  // keyframe id in each slot, 0 = empty
  int64_t next_id_ = 1;
};

}  // namespace presight::predict
