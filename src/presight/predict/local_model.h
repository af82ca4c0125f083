// The operator's local model: the scene as the operator station knows it, never exactly the world.
//
// It is loaded from the same scene format as the simulated work cell, but (1) objects the station does
// not know a priori (SceneObject::known == false) are absent, and (2) the poses of known objects carry
// errors, as the seeds report for objects located by the virtualization (1-3 cm, 1-2 degrees). Inject
// them with MakeLocalModel to evaluate the display honestly: each perturbed object gets a rotation
// about a random axis by an angle drawn uniformly from [rotation_min, rotation_max] and a translation
// in a random direction by a length drawn uniformly from [translation_min, translation_max], applied in
// its parent frame (parent_from_object <- error * parent_from_object, about the object's origin).
// Objects hanging from a perturbed object move with it. The robot, cameras, lights and lasers are
// calibrated and are not perturbed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/model/scene.h"
#include "presight/util/status.h"

namespace presight::predict {

struct PoseErrorOptions {
  double translation_min = 0.01;               // [m]
  double translation_max = 0.03;               // [m]
  double rotation_min = 0.017453292519943295;  // [rad] (1 degree)
  double rotation_max = 0.03490658503988659;   // [rad] (2 degrees)
  // The objects to perturb. Empty: every object whose parent is the world, that has parts, and whose
  // property "background" is absent or zero (walls and floor are surveyed, not located).
  std::vector<std::string> objects;
  std::uint64_t seed = 1;

  // kInvalidArgument naming the field for negative, non-finite or inverted ranges.
  Status Validate() const;
};

struct InjectedPoseError {
  std::string object;
  Rigid3 error;              // model parent_from_object = error * true parent_from_object
  double translation = 0.0;  // [m]
  double rotation = 0.0;     // [rad]
};

struct LocalModel {
  model::Scene scene;
  std::vector<InjectedPoseError> errors;
  std::vector<std::string> removed;  // unknown objects left out
};

// The local model of `truth` with pose errors. Errors: invalid options, an object in
// options.objects that the scene lacks or does not know (kNotFound names it), or a scene that no longer
// validates without its unknown objects (an object known to the station hanging from an unknown one).
Result<LocalModel> MakeLocalModel(const model::Scene& truth, const PoseErrorOptions& options);

}  // namespace presight::predict
