// The built-in scenes: `workcell` (the decommissioning work cell of the seeds) and small test scenes.
//
// `workcell` is a room about 6 m x 5 m x 3 m: concrete floor, brick and tiled walls with signage,
// pipes and valves on the walls (cylinders and a torus-section elbow), a table carrying the motor of the
// seed's disassembly task (housing, end cap `cap`, bolts `bolt_1` and `bolt_2`, at the positions the
// robot's disassembly program uses), a tool rack with `gripper`, `gator_grip` and `torch` in the slots
// the robot's tool rack uses, a bolt container, the PUMA 560 on its pedestal, a sphere and a curved
// quadric panel, ceiling lamps (area lights) and a spot lamp, and the sensor head: a stereo pair
// (640x480, 0.12 m baseline, 12 mm lenses, radial distortion) and a 690 nm laser line projector (30°
// fan), each on its own pan-tilt unit (variables head.pan, head.tilt, laser.pan, laser.tilt [rad]).
// Textures are generated procedurally with fixed seeds, so the scene is identical on every machine.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "presight/model/scene.h"
#include "presight/util/status.h"

namespace presight::model {

struct BuiltinSceneInfo {
  std::string name;
  std::string description;  // one line
};

std::vector<BuiltinSceneInfo> BuiltinScenes();

// The named built-in scene (kNotFound lists the names).
Result<Scene> LoadBuiltinScene(std::string_view name);

// A scene argument as users write it: a built-in name, or a path to a YAML scene file.
Result<Scene> LoadSceneArgument(std::string_view name_or_path);

}  // namespace presight::model
