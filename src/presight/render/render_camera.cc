#include "presight/render/render_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "presight/util/text.h"

namespace presight::render {

Status RenderCamera::Validate() const {
  CameraModel pinhole = UndistortedCamera(model);
  PRESIGHT_TRY(pinhole.Validate());
  PRESIGHT_TRY(model.distortion.Validate());
  if (!(near_plane > 0.0) || !std::isfinite(near_plane)) {
    return Error(ErrorCode::kInvalidArgument,
                 "near_plane = " + FormatShortest(near_plane) + " must be positive and finite");
  }
  if (!(far_plane > near_plane) || !std::isfinite(far_plane)) {
    return Error(ErrorCode::kInvalidArgument,
                 "far_plane = " + FormatShortest(far_plane) +
                     " must be finite and greater than near_plane = " + FormatShortest(near_plane));
  }
  return OkStatus();
}

Eigen::Matrix4d ClipFromCamera(const CameraModel& model, double near_plane, double far_plane) {
  const double w = model.width;
  const double h = model.height;
  const double n = near_plane;
  const double f = far_plane;
  Eigen::Matrix4d clip_from_camera = Eigen::Matrix4d::Zero();
  clip_from_camera(0, 0) = 2.0 * model.fx / w;
  clip_from_camera(0, 2) = 2.0 * (model.cx + 0.5) / w - 1.0;
  clip_from_camera(1, 1) = 2.0 * model.fy / h;
  clip_from_camera(1, 2) = 2.0 * (model.cy + 0.5) / h - 1.0;
  clip_from_camera(2, 2) = -n / (f - n);
  clip_from_camera(2, 3) = n * f / (f - n);
  clip_from_camera(3, 2) = 1.0;
  return clip_from_camera;
}

CameraModel UndistortedCamera(const CameraModel& model) {
  CameraModel pinhole = model;
  pinhole.distortion = Distortion();
  return pinhole;
}

CameraModel CoveringPinholeCamera(const CameraModel& model, int step, int max_size) {
  step = std::max(step, 1);
  double min_u = -0.5;
  double max_u = model.width - 0.5;
  double min_v = -0.5;
  double max_v = model.height - 0.5;
  if (!model.distortion.IsZero()) {
    auto include = [&](double u, double v) {
      const std::optional<Eigen::Vector2d> ideal = model.UndistortPixel(Eigen::Vector2d(u, v));
      if (!ideal || !ideal->allFinite()) return;
      min_u = std::min(min_u, ideal->x());
      max_u = std::max(max_u, ideal->x());
      min_v = std::min(min_v, ideal->y());
      max_v = std::max(max_v, ideal->y());
    };
    const double right = model.width - 0.5;
    const double bottom = model.height - 0.5;
    for (int u = 0; u <= model.width; u += step) {
      const double uu = std::min(u - 0.5, right);
      include(uu, -0.5);
      include(uu, bottom);
    }
    for (int v = 0; v <= model.height; v += step) {
      const double vv = std::min(v - 0.5, bottom);
      include(-0.5, vv);
      include(right, vv);
    }
    include(right, bottom);
  }
  // One pixel of margin on every side, then clamp the size.
  min_u = std::floor(min_u - 1.0);
  min_v = std::floor(min_v - 1.0);
  max_u = std::ceil(max_u + 1.0);
  max_v = std::ceil(max_v + 1.0);
  CameraModel covering = UndistortedCamera(model);
  const double half = 0.5 * max_size;
  // Clamp around the principal point so the optical axis stays inside.
  min_u = std::max(min_u, model.cx - half);
  max_u = std::min(max_u, model.cx + half);
  min_v = std::max(min_v, model.cy - half);
  max_v = std::min(max_v, model.cy + half);
  covering.width = std::clamp(static_cast<int>(max_u - min_u), 1, max_size);
  covering.height = std::clamp(static_cast<int>(max_v - min_v), 1, max_size);
  // The edge min_u of the original pixel plane becomes the left edge (-0.5) of the covering image.
  covering.cx = model.cx - min_u - 0.5;
  covering.cy = model.cy - min_v - 0.5;
  return covering;
}

}  // namespace presight::render
