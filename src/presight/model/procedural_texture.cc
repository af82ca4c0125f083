#include "presight/model/procedural_texture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "presight/image/colour.h"
#include "presight/util/text.h"

namespace presight::model {
namespace {

constexpr double kPi = std::numbers::pi;

std::uint64_t Mix(std::uint64_t x) {  // splitmix64's finalizer
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A value in [0, 1) from a seed and integer coordinates.
double Hash(std::uint64_t seed, std::int64_t a, std::int64_t b = 0, std::int64_t c = 0) {
  const std::uint64_t h =
      Mix(seed * 0xd1b54a32d192ed03ull ^ static_cast<std::uint64_t>(a) * 0x9e3779b97f4a7c15ull ^
          static_cast<std::uint64_t>(b) * 0x632be59bd9b4e019ull ^ static_cast<std::uint64_t>(c) * 0x85157af5ull);
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double Smooth(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

int Wrap(std::int64_t i, int period) {
  const std::int64_t m = i % period;
  return static_cast<int>(m < 0 ? m + period : m);
}

// Value noise in [0, 1] on the unit square with cells_x by cells_y lattice cells, periodic with period 1.
double Noise(std::uint64_t seed, double u, double v, int cells_x, int cells_y, int layer) {
  const double fx = u * cells_x;
  const double fy = v * cells_y;
  const double x0 = std::floor(fx);
  const double y0 = std::floor(fy);
  const auto ix = static_cast<std::int64_t>(x0);
  const auto iy = static_cast<std::int64_t>(y0);
  const double tx = Smooth(fx - x0);
  const double ty = Smooth(fy - y0);
  auto h = [&](std::int64_t x, std::int64_t y) { return Hash(seed, Wrap(x, cells_x), Wrap(y, cells_y), layer); };
  const double a = h(ix, iy) + tx * (h(ix + 1, iy) - h(ix, iy));
  const double b = h(ix, iy + 1) + tx * (h(ix + 1, iy + 1) - h(ix, iy + 1));
  return a + ty * (b - a);
}

// Sum of `octaves` noise layers from cells_x by cells_y cells, each twice as fine and half as strong;
// normalized to [0, 1].
double Fbm(std::uint64_t seed, double u, double v, int cells_x, int cells_y, int octaves, double gain = 0.5) {
  double sum = 0.0, weight = 1.0, total = 0.0;
  for (int o = 0; o < octaves; ++o) {
    sum += weight * Noise(seed, u, v, cells_x << o, cells_y << o, o);
    total += weight;
    weight *= gain;
  }
  return sum / total;
}

double Frac(double x) {
  return x - std::floor(x);
}

Eigen::Vector3f Base(const ProceduralTextureOptions& options, const Eigen::Vector3f& fallback) {
  return (options.colour.array() < 0.0f).any() ? fallback : options.colour;
}

// The colour of pixel centre (u, v) in [0, 1)^2 (v down the image), sRGB in [0, 1].
using Shader = Eigen::Vector3f (*)(const ProceduralTextureOptions&, double, double);

Eigen::Vector3f Concrete(const ProceduralTextureOptions& o, double u, double v) {
  const Eigen::Vector3f base = Base(o, Eigen::Vector3f(0.60f, 0.59f, 0.56f));
  const double stain = Fbm(o.seed, u, v, 2, 2, 2);
  const double grain = Fbm(o.seed + 1, u, v, 8, 8, 6, 0.55);
  const double fine = Noise(o.seed + 2, u, v, 256, 256, 0);
  double f = 0.72 + 0.35 * stain + 0.30 * (grain - 0.5) + 0.06 * (fine - 0.5);
  if (Noise(o.seed + 3, u, v, 160, 160, 1) > 0.90) f *= 0.55;  // pores
  const double warm = 0.03 * (Fbm(o.seed + 4, u, v, 3, 3, 2) - 0.5);
  return Eigen::Vector3f(base.x() * (f + warm), base.y() * f, base.z() * (f - warm));
}

Eigen::Vector3f Brick(const ProceduralTextureOptions& o, double u, double v) {
  constexpr int kBricks = 4, kCourses = 12;
  constexpr double kUnitX = 0.225, kUnitY = 0.075, kMortar = 0.010;  // [m]
  const int course = std::min(kCourses - 1, static_cast<int>(v * kCourses));
  const double shifted = u * kBricks + 0.5 * (course % 2);
  const int brick = Wrap(static_cast<std::int64_t>(std::floor(shifted)), kBricks);
  const double lx = Frac(shifted) * kUnitX;
  const double ly = Frac(v * kCourses) * kUnitY;
  const double noise = Fbm(o.seed + 7, u, v, 16, 16, 4);
  if (lx < kMortar || ly < kMortar) {
    const Eigen::Vector3f mortar(0.70f, 0.68f, 0.63f);
    return mortar * static_cast<float>(0.85 + 0.3 * (noise - 0.5));
  }
  const Eigen::Vector3f base = Base(o, Eigen::Vector3f(0.60f, 0.29f, 0.19f));
  const double tint = Hash(o.seed, course, brick, 1);
  const double hue = Hash(o.seed, course, brick, 2);
  const double grain = Fbm(o.seed + 8, u, v, 64, 64, 3);
  // Darker near the mortar joints (the arris).
  const double edge = std::min({lx - kMortar, kUnitX - lx, ly - kMortar, kUnitY - ly});
  const double arris = std::clamp(edge / 0.006, 0.0, 1.0);
  const double f = (0.78 + 0.32 * tint) * (0.85 + 0.3 * grain) * (0.88 + 0.12 * arris);
  return Eigen::Vector3f(base.x() * f, base.y() * f * (0.9 + 0.2 * hue), base.z() * f * (0.85 + 0.3 * hue));
}

Eigen::Vector3f Tiles(const ProceduralTextureOptions& o, double u, double v) {
  constexpr int kTiles = 8;
  constexpr double kGrout = 0.05;  // fraction of a tile
  const double tx = Frac(u * kTiles), ty = Frac(v * kTiles);
  const int ix = static_cast<int>(u * kTiles), iy = static_cast<int>(v * kTiles);
  const double noise = Fbm(o.seed + 11, u, v, 32, 32, 3);
  if (tx < kGrout || ty < kGrout) {
    return Eigen::Vector3f(0.52f, 0.52f, 0.49f) * static_cast<float>(0.9 + 0.2 * noise);
  }
  const Eigen::Vector3f base = Base(o, Eigen::Vector3f(0.88f, 0.89f, 0.86f));
  const double tint = Hash(o.seed, ix, iy, 3);
  const double f = (0.95 + 0.06 * tint) * (0.97 + 0.06 * noise);
  return base * static_cast<float>(f);
}

Eigen::Vector3f Signage(const ProceduralTextureOptions& o, double u, double v) {
  const Eigen::Vector3f yellow = Base(o, Eigen::Vector3f(0.98f, 0.80f, 0.06f));
  const Eigen::Vector3f black(0.05f, 0.05f, 0.05f);
  const double wear = 0.94 + 0.06 * Fbm(o.seed + 13, u, v, 8, 8, 3);
  if (u < 0.04 || u > 0.96 || v < 0.04 || v > 0.96) return black * static_cast<float>(wear);
  // The trefoil: a central disc and three blades of 60 degrees, one pointing down.
  const double x = u - 0.5, y = 0.38 - v;  // y up
  const double radius = 0.24;
  const double r = std::hypot(x, y) / radius;
  if (r < 0.2) return black * static_cast<float>(wear);
  if (r > 0.3 && r < 1.0) {
    const double angle = std::atan2(y, x) * 180.0 / kPi;
    for (const double centre : {30.0, 150.0, 270.0}) {
      double d = std::fmod(std::abs(angle - centre), 360.0);
      d = std::min(d, 360.0 - d);
      if (d < 30.0) return black * static_cast<float>(wear);
    }
  }
  // Three lines of text-like stripes: words of random lengths.
  const std::array<std::array<double, 2>, 3> lines = {{{0.70, 0.755}, {0.79, 0.83}, {0.86, 0.89}}};
  for (int line = 0; line < 3; ++line) {
    if (v < lines[line][0] || v > lines[line][1]) continue;
    double at = 0.12;
    for (int word = 0; word < 12 && at < 0.88; ++word) {
      const double length = 0.05 + 0.12 * Hash(o.seed, line, word, 4);
      const double end = std::min(at + length, 0.88);
      if (u >= at && u < end) {
        // Letters: gaps inside the word.
        const double letter = Frac((u - at) / 0.022);
        return letter < 0.78 ? black * static_cast<float>(wear) : yellow * static_cast<float>(wear);
      }
      at = end + 0.03;
    }
  }
  return yellow * static_cast<float>(wear);
}

Eigen::Vector3f Metal(const ProceduralTextureOptions& o, double u, double v) {
  const Eigen::Vector3f base = Base(o, Eigen::Vector3f(0.62f, 0.63f, 0.66f));
  const double streaks = Fbm(o.seed + 17, u, v, 4, 256, 3);
  const double fine = Noise(o.seed + 18, u, v, 16, 512, 0);
  const double patches = Fbm(o.seed + 19, u, v, 3, 3, 3);
  const double f = 0.86 + 0.16 * (streaks - 0.5) + 0.08 * (fine - 0.5) + 0.14 * (patches - 0.5);
  return base * static_cast<float>(f);
}

Eigen::Vector3f Wood(const ProceduralTextureOptions& o, double u, double v) {
  const Eigen::Vector3f base = Base(o, Eigen::Vector3f(0.62f, 0.42f, 0.24f));
  const double warp = Fbm(o.seed + 23, u, v, 2, 4, 4);
  const double rings = Frac(v * 10.0 + 1.5 * warp);
  const double late = std::pow(std::sin(kPi * rings), 6.0);  // dark late wood
  const double grain = Fbm(o.seed + 24, u, v, 8, 256, 2);
  const double f = (1.0 - 0.30 * late) * (0.88 + 0.24 * grain);
  return Eigen::Vector3f(base.x() * f, base.y() * f * (1.0 - 0.08 * late), base.z() * f * (1.0 - 0.15 * late));
}

Eigen::Vector3f SrgbClamp(const Eigen::Vector3f& c) {
  return c.cwiseMax(0.0f).cwiseMin(1.0f);
}

}  // namespace

std::string_view ProceduralPatternName(ProceduralPattern pattern) {
  switch (pattern) {
    case ProceduralPattern::kConcrete: return "concrete";
    case ProceduralPattern::kBrick: return "brick";
    case ProceduralPattern::kTiles: return "tiles";
    case ProceduralPattern::kSignage: return "signage";
    case ProceduralPattern::kMetal: return "metal";
    case ProceduralPattern::kWood: return "wood";
    case ProceduralPattern::kChecker: return "checker";
  }
  return "?";
}

Result<ProceduralPattern> ParseProceduralPattern(std::string_view name) {
  for (const ProceduralPattern p :
       {ProceduralPattern::kConcrete, ProceduralPattern::kBrick, ProceduralPattern::kTiles, ProceduralPattern::kSignage,
        ProceduralPattern::kMetal, ProceduralPattern::kWood, ProceduralPattern::kChecker}) {
    if (ProceduralPatternName(p) == name) return p;
  }
  return Error(ErrorCode::kInvalidArgument, "unknown procedural texture '" + std::string(name) +
                                                "' (textures: concrete, brick, tiles, signage, metal, wood, checker)");
}

Result<Image> MakeProceduralTexture(const ProceduralTextureOptions& options) {
  const int width = options.width;
  const int height = options.height == 0 ? options.width : options.height;
  if (width < 8 || width > 4096 || height < 8 || height > 4096) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("procedural texture size %dx%d must be within 8..4096 pixels", width, height));
  }
  if (options.pattern == ProceduralPattern::kChecker &&
      (options.squares_x < 1 || options.squares_y < 1 || !(options.border >= 0.0) || options.border > 100.0)) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("checker: %d x %d squares with border %g: squares must be >= 1 "
                              "and the border within 0..100 squares",
                              options.squares_x, options.squares_y, options.border));
  }
  if ((options.colour.array() > 1.0f).any()) {
    return Error(ErrorCode::kInvalidArgument, "procedural texture colour must lie in [0, 1]");
  }
  Image image(width, height, PixelFormat::kRgb8);
  if (options.pattern == ProceduralPattern::kChecker) {
    const double across = options.squares_x + 2.0 * options.border;
    const double down = options.squares_y + 2.0 * options.border;
    for (int y = 0; y < height; ++y) {
      cv::Vec3b* row = image.Row<cv::Vec3b>(y);
      for (int x = 0; x < width; ++x) {
        const double sx = (x + 0.5) / width * across - options.border;
        const double sy = (y + 0.5) / height * down - options.border;
        bool black = false;
        if (sx >= 0.0 && sy >= 0.0 && sx < options.squares_x && sy < options.squares_y) {
          black = (static_cast<int>(sx) + static_cast<int>(sy)) % 2 == 0;
        }
        const std::uint8_t value = black ? 16 : 240;
        row[x] = cv::Vec3b(value, value, value);
      }
    }
    return image;
  }
  Shader shader = nullptr;
  switch (options.pattern) {
    case ProceduralPattern::kConcrete: shader = Concrete; break;
    case ProceduralPattern::kBrick: shader = Brick; break;
    case ProceduralPattern::kTiles: shader = Tiles; break;
    case ProceduralPattern::kSignage: shader = Signage; break;
    case ProceduralPattern::kMetal: shader = Metal; break;
    case ProceduralPattern::kWood: shader = Wood; break;
    case ProceduralPattern::kChecker: break;
  }
  for (int y = 0; y < height; ++y) {
    cv::Vec3b* row = image.Row<cv::Vec3b>(y);
    const double v = (y + 0.5) / height;
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3f c = SrgbClamp(shader(options, (x + 0.5) / width, v));
      row[x] = cv::Vec3b(static_cast<std::uint8_t>(std::lround(c.x() * 255.0f)),
                         static_cast<std::uint8_t>(std::lround(c.y() * 255.0f)),
                         static_cast<std::uint8_t>(std::lround(c.z() * 255.0f)));
    }
  }
  return image;
}

Eigen::Vector3f MeanLinearColour(const Image& srgb) {
  PRESIGHT_CHECK(srgb.format() == PixelFormat::kRgb8, "MeanLinearColour needs an rgb8 image");
  if (srgb.empty()) return Eigen::Vector3f::Zero();
  std::array<float, 256> table;
  for (int i = 0; i < 256; ++i) table[i] = SrgbToLinear(static_cast<float>(i) / 255.0f);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int y = 0; y < srgb.height(); ++y) {
    const cv::Vec3b* row = srgb.Row<cv::Vec3b>(y);
    for (int x = 0; x < srgb.width(); ++x) {
      sum += Eigen::Vector3d(table[row[x][0]], table[row[x][1]], table[row[x][2]]);
    }
  }
  return (sum / (static_cast<double>(srgb.width()) * srgb.height())).cast<float>();
}

}  // namespace presight::model
