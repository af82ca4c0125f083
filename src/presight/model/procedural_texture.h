// Procedural textures: the images of the built-in scenes' materials, made from fixed seeds so that a
// scene looks the same on every machine.
//
// Patterns (sRGB-encoded kRgb8 images; every pattern but signage and checker tiles seamlessly, so a
// material may repeat it with uv_scale):
//   concrete  value noise at several scales (from about 1/4 of the image down to a few pixels) with
//             small dark pores
//   brick     running bond of 4 bricks by 12 courses (215 x 65 mm bricks, 10 mm mortar: 0.9 m square at
//             uv_scale 1/0.9), each brick with its own tint and grain
//   tiles     8 x 8 square glazed tiles with grout lines and a slight tint per tile
//   signage   a yellow warning sign with a black border, the radiation trefoil and text-like stripes
//   metal     brushed steel: fine streaks along the image rows
//   wood      growth rings disturbed by noise, and grain along the rows
//   checker   squares_x by squares_y black and white squares (the top-left one black) with a white
//             margin `border` squares wide; the image is width x height
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string_view>

#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight::model {

enum class ProceduralPattern { kConcrete, kBrick, kTiles, kSignage, kMetal, kWood, kChecker };

// "concrete", "brick", "tiles", "signage", "metal", "wood", "checker".
std::string_view ProceduralPatternName(ProceduralPattern pattern);
// The pattern of that name; kInvalidArgument lists the names.
Result<ProceduralPattern> ParseProceduralPattern(std::string_view name);

struct ProceduralTextureOptions {
  ProceduralPattern pattern = ProceduralPattern::kConcrete;
  std::uint64_t seed = 1;
  int width = 512;  // pixels, 8..4096
  int height = 0;   // pixels, 8..4096; 0: square (width)
  // The base colour, sRGB in [0, 1]; negative components: the pattern's own colour.
  Eigen::Vector3f colour = Eigen::Vector3f::Constant(-1.0f);
  int squares_x = 8;  // checker: squares across and down
  int squares_y = 8;
  double border = 0.0;  // checker: the white margin, in squares
};

// The texture image (kRgb8, sRGB). Errors (kInvalidArgument) name the bad option.
Result<Image> MakeProceduralTexture(const ProceduralTextureOptions& options);

// The mean linear reflectance of an sRGB kRgb8 image (each pixel decoded, then averaged).
Eigen::Vector3f MeanLinearColour(const Image& srgb);

}  // namespace presight::model
