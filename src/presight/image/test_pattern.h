// A deterministic camera-like test picture for benchmarks and tests of image coding and transport.
#pragma once

#include "presight/image/image.h"

namespace presight {

// A 640x480 kRgb8 picture: smooth gradients, a pattern of blocks with sharp edges, rings and Gaussian
// sensor noise (sigma 3 grey levels, fixed seed), so that JPEG sizes behave as for a real work-cell
// image (about 36-40 kB at quality 85). The same pixels on every call.
Image CameraTestPattern();

}  // namespace presight
