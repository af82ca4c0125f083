// The baselines presight is measured against, in the same harness (predictive display issue):
//   D0  the delayed video as it is: the newest received image shown in the display camera as if the
//       display camera were the source camera (only the intrinsics and image size are converted);
//   D1  rotation-only reprojection of the delayed frame (as VR "timewarp"): every display ray is
//       turned by the rotation between the display camera now and the source camera at t_r, then
//       looked up in the source image; translation is ignored;
//   D2  depth-based reprojection of the delayed frame (as "positional timewarp"), with the depth of the
//       model at t_r: PredictiveDisplay::RenderDepthReprojection.
// D0 and D1 are image remaps on the CPU through the source camera's full lens model; display pixels
// whose ray misses the source image are left black and reported in the valid mask.
#pragma once

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight::predict {

struct BaselineImage {
  Image image;  // kRgb8, the display camera's size
  Mask valid;   // pixels that took a value from the source
};

// D0. `source` is kRgb8 of the size of `source_camera`; `display` any pinhole camera (its distortion
// is ignored: displays draw pinhole images). Errors (kInvalidArgument) for mismatched sizes or formats.
Result<BaselineImage> DelayedVideo(const Image& source, const CameraModel& source_camera, const CameraModel& display);

// D1: as D0, with every display ray turned by the rotation source_from_display =
// (world_from_source)^-1 * world_from_display (its translation is ignored).
Result<BaselineImage> RotationReprojection(const Image& source, const CameraModel& source_camera,
                                           const Rigid3& world_from_source, const CameraModel& display,
                                           const Rigid3& world_from_display);

}  // namespace presight::predict
