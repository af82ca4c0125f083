#include "presight/predict/baselines.h"

#include <opencv2/imgproc.hpp>

#include "presight/util/text.h"

namespace presight::predict {
namespace {

Status CheckSource(const Image& source, const CameraModel& source_camera) {
  if (source.format() != PixelFormat::kRgb8 || source.width() != source_camera.width ||
      source.height() != source_camera.height) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("baseline: the source must be rgb8 %s (its camera), got %s %s",
                              SizeText(source_camera.width, source_camera.height).c_str(),
                              std::string(PixelFormatName(source.format())).c_str(),
                              SizeText(source.width(), source.height()).c_str()));
  }
  return OkStatus();
}

// Remaps the source into the display through rays turned by source_from_display.
Result<BaselineImage> Remap(const Image& source, const CameraModel& source_camera, const CameraModel& display,
                            const Eigen::Matrix3d& source_from_display) {
  PRESIGHT_TRY(CheckSource(source, source_camera));
  if (display.width < 1 || display.height < 1 || !(display.fx > 0.0) || !(display.fy > 0.0)) {
    return Error(ErrorCode::kInvalidArgument, "baseline: the display camera needs a size and focal lengths");
  }
  cv::Mat map_x(display.height, display.width, CV_32FC1);
  cv::Mat map_y(display.height, display.width, CV_32FC1);
  Mask valid(display.width, display.height, false);
  cv::Mat valid_mat = valid.mat();
  for (int v = 0; v < display.height; ++v) {
    float* mx = map_x.ptr<float>(v);
    float* my = map_y.ptr<float>(v);
    uint8_t* ok = valid_mat.ptr<uint8_t>(v);
    for (int u = 0; u < display.width; ++u) {
      const Eigen::Vector3d ray((u - display.cx) / display.fx, (v - display.cy) / display.fy, 1.0);
      const Eigen::Vector3d in_source = source_from_display * ray;
      mx[u] = -1.0f;
      my[u] = -1.0f;
      if (in_source.z() <= 1e-9) continue;
      const std::optional<Eigen::Vector2d> pixel = source_camera.Project(in_source);
      if (!pixel || pixel->x() < -0.5 || pixel->y() < -0.5 || pixel->x() > source_camera.width - 0.5 ||
          pixel->y() > source_camera.height - 0.5) {
        continue;
      }
      mx[u] = static_cast<float>(pixel->x());
      my[u] = static_cast<float>(pixel->y());
      ok[u] = 255;
    }
  }
  BaselineImage out;
  out.image = Image(display.width, display.height, PixelFormat::kRgb8);
  cv::Mat dst = out.image.mat();
  cv::remap(source.mat(), dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  out.valid = std::move(valid);
  return out;
}

}  // namespace

Result<BaselineImage> DelayedVideo(const Image& source, const CameraModel& source_camera, const CameraModel& display) {
  return Remap(source, source_camera, display, Eigen::Matrix3d::Identity());
}

Result<BaselineImage> RotationReprojection(const Image& source, const CameraModel& source_camera,
                                           const Rigid3& world_from_source, const CameraModel& display,
                                           const Rigid3& world_from_display) {
  const Rigid3 source_from_display = world_from_source.Inverse() * world_from_display;
  return Remap(source, source_camera, display, source_from_display.rotation().toRotationMatrix());
}

}  // namespace presight::predict
