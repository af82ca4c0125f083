#include "presight/predict/local_model.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "presight/util/text.h"

namespace presight::predict {
namespace {

Eigen::Vector3d RandomUnitVector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (;;) {
    const Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

bool IsDefaultTarget(const model::SceneObject& object) {
  if (!object.parent.empty() || object.parts.empty() || !object.known) return false;
  const auto it = object.properties.find("background");
  return it == object.properties.end() || it->second == 0.0;
}

}  // namespace

Status PoseErrorOptions::Validate() const {
  auto range = [](double lo, double hi, const char* name) -> Status {
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo < 0.0 || hi < lo) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("pose errors: %s range [%s, %s] must be finite, >= 0 and not inverted", name,
                                FormatShortest(lo).c_str(), FormatShortest(hi).c_str()));
    }
    return OkStatus();
  };
  PRESIGHT_TRY(range(translation_min, translation_max, "translation"));
  PRESIGHT_TRY(range(rotation_min, rotation_max, "rotation"));
  return OkStatus();
}

Result<LocalModel> MakeLocalModel(const model::Scene& truth, const PoseErrorOptions& options) {
  PRESIGHT_TRY(options.Validate());
  LocalModel local;
  local.scene = truth;

  // Leave out what the station does not know.
  std::vector<model::SceneObject> kept;
  for (const model::SceneObject& object : local.scene.objects) {
    if (object.known) {
      kept.push_back(object);
    } else {
      local.removed.push_back(object.name);
    }
  }
  local.scene.objects = std::move(kept);

  std::vector<int> targets;
  if (options.objects.empty()) {
    for (int i = 0; i < static_cast<int>(local.scene.objects.size()); ++i) {
      if (IsDefaultTarget(local.scene.objects[i])) targets.push_back(i);
    }
  } else {
    for (const std::string& name : options.objects) {
      const int index = local.scene.FindObject(name);
      if (index < 0) {
        return Error(ErrorCode::kNotFound,
                     "pose errors: object '" + name + "' is not in the local model (unknown to the station or absent)");
      }
      targets.push_back(index);
    }
  }

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int index : targets) {
    model::SceneObject& object = local.scene.objects[index];
    InjectedPoseError error;
    error.object = object.name;
    error.rotation = options.rotation_min + unit(rng) * (options.rotation_max - options.rotation_min);
    error.translation = options.translation_min + unit(rng) * (options.translation_max - options.translation_min);
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const Eigen::Vector3d direction = RandomUnitVector(rng);
    // Rotate about the object's origin (in the parent frame), then shift.
    const Eigen::Quaterniond rotation(Eigen::AngleAxisd(error.rotation, axis));
    const Eigen::Vector3d origin = object.parent_from_object.translation();
    const Rigid3 about_origin = Rigid3::Translation(origin) * Rigid3::Rotation(rotation) * Rigid3::Translation(-origin);
    error.error = Rigid3::Translation(error.translation * direction) * about_origin;
    object.parent_from_object = error.error * object.parent_from_object;
    local.errors.push_back(error);
  }
  if (Status valid = local.scene.Validate(); !valid.ok()) {
    return Error(valid.error().code(), "local model: " + valid.error().message());
  }
  return local;
}

}  // namespace presight::predict
