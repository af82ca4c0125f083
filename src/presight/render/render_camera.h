// RenderCamera: the camera a rasterizer draws through, and its OpenGL projection.
//
// The rasterizer draws ideal pinhole images: a CameraModel's fx, fy, cx, cy and image size are used and
// its lens distortion is not (UndistortedCamera gives the model that the rendered image really follows).
// The projection below puts every pixel centre exactly where CameraModel::Project puts it, in
// OpenCV's convention (the centre of the top-left pixel is (0, 0), u right, v down):
//
//   x_clip = (2 fx / W) x + (2 (cx + 0.5) / W - 1) z,      w_clip = z,
//   y_clip = (2 fy / H) y + (2 (cy + 0.5) / H - 1) z,
//   z_clip = n (f - z) / (f - n),
//
// for a point (x, y, z) in the camera frame (OpenCV: x right, y down, z forward; metres), near plane n
// and far plane f. OpenGL's window y then grows with the image row v, so a framebuffer drawn with this
// projection holds the top image row first in memory, as images do (read-back needs no flip; a window
// blit flips). Depth is reversed (1 at the near plane, 0 at the far plane) for use with
// glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE), a floating-point depth buffer and GL_GREATER: nearly
// uniform relative precision at every distance. Because the image rows run downwards in window
// coordinates, a triangle that winds counter-clockwise seen from the camera is clockwise in window
// coordinates (front faces are GL_CW).
#pragma once

#include <Eigen/Core>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::render {

struct RenderCamera {
  CameraModel model;         // intrinsics and image size; the distortion is ignored
  Rigid3 world_from_camera;  // the camera's pose (OpenCV camera frame)
  double near_plane = 0.05;  // [m], > 0
  double far_plane = 100.0;  // [m], > near_plane

  // Checks the model's size, focal lengths and principal point (distortion may be anything finite)
  // and the planes; kInvalidArgument names the bad field: "near_plane = 0 must be positive".
  Status Validate() const;
};

// The 4x4 matrix from the camera frame to clip coordinates (see the top of the file). Precondition:
// the camera passes Validate().
Eigen::Matrix4d ClipFromCamera(const CameraModel& model, double near_plane, double far_plane);

// The model of the image the rasterizer draws for `model`: the same intrinsics and size, no distortion.
CameraModel UndistortedCamera(const CameraModel& model);

// A pinhole camera with the focal lengths of `model` whose image covers every ray that `model` sees:
// the bounding box of the undistorted image border (sampled every `step` pixels along each edge) plus
// a one-pixel margin, at most `max_size` pixels on a side. Its principal point is shifted so that it
// looks along the same optical axis. A camera without distortion comes back unchanged (plus margin).
// Used for visibility maps of distorted source cameras.
CameraModel CoveringPinholeCamera(const CameraModel& model, int step = 8, int max_size = 4096);

}  // namespace presight::render
