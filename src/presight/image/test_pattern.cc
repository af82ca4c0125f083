#include "presight/image/test_pattern.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <random>

namespace presight {

Image CameraTestPattern() {
  cv::Mat mat(480, 640, CV_8UC3);
  std::mt19937_64 rng(20261213);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int y = 0; y < mat.rows; ++y) {
    for (int x = 0; x < mat.cols; ++x) {
      const double block = ((x / 48 + y / 40) % 3) * 25.0;
      const double ring = 30.0 * std::sin(std::hypot(x - 400.0, y - 200.0) / 9.0);
      const double r = 50.0 + 120.0 * x / 640.0 + block + noise(rng);
      const double g = 70.0 + 100.0 * y / 480.0 + ring + noise(rng);
      const double b = 110.0 + 50.0 * std::sin((x + 2.0 * y) / 53.0) + 0.5 * block + noise(rng);
      mat.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(r), cv::saturate_cast<uint8_t>(g), cv::saturate_cast<uint8_t>(b));
    }
  }
  return Image(mat);
}

}  // namespace presight
