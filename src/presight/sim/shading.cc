#include "presight/sim/shading.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace presight::sim {
namespace {
constexpr double kPi = std::numbers::pi;

// x^m: by repeated squaring for whole exponents up to 4096 (the usual Phong exponents; equal to
// std::pow to a few ulp, several times faster), std::pow otherwise.
double PowerOf(double x, double m) {
  if (m >= 0.0 && m <= 4096.0 && m == std::floor(m)) {
    unsigned n = static_cast<unsigned>(m);
    double result = 1.0, base = x;
    while (n != 0) {
      if ((n & 1u) != 0) result *= base;
      base *= base;
      n >>= 1;
    }
    return result;
  }
  return std::pow(x, m);
}
}  // namespace

LinearTextures::LinearTextures(std::shared_ptr<const std::vector<model::Texture>> textures) : source_(textures) {
  for (int i = 0; i < 256; ++i) linear_[i] = SrgbToLinear(static_cast<float>(i) / 255.0f);
  if (source_ == nullptr) return;
  decoded_.resize(textures->size());
  for (std::size_t t = 0; t < textures->size(); ++t) {
    const Image& image = (*textures)[t].image;
    Decoded& d = decoded_[t];
    if (image.empty()) continue;
    d.width = image.width();
    d.height = image.height();
    d.codes.resize(static_cast<std::size_t>(d.width) * d.height);
    for (int y = 0; y < d.height; ++y) {
      for (int x = 0; x < d.width; ++x) {
        std::array<uint8_t, 3> code;
        if (image.format() == PixelFormat::kRgb8) {
          const cv::Vec3b& p = image.At<cv::Vec3b>(x, y);
          code = {p[0], p[1], p[2]};
        } else if (image.format() == PixelFormat::kGrey8) {
          const uint8_t g = image.At<uint8_t>(x, y);
          code = {g, g, g};
        } else {
          code = {0, 0, 0};  // the image samples as white (below)
        }
        d.codes[static_cast<std::size_t>(y) * d.width + x] = code;
      }
    }
    if (image.format() != PixelFormat::kRgb8 && image.format() != PixelFormat::kGrey8) d.white = true;
  }
}

Eigen::Vector3f LinearTextures::Sample(int index, const Eigen::Vector2f& uv) const {
  if (index < 0 || index >= static_cast<int>(decoded_.size()) || decoded_[index].codes.empty() ||
      decoded_[index].white) {
    return Eigen::Vector3f::Ones();
  }
  const Decoded& d = decoded_[index];
  const double x = (uv.x() - std::floor(uv.x())) * d.width - 0.5;
  const double y = (uv.y() - std::floor(uv.y())) * d.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  // x and y lie in [-1, n - 0.5), so the neighbours are at most one period out: no division needed.
  auto wrap = [](int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); };
  const int x0 = wrap(static_cast<int>(fx), d.width), x1 = wrap(static_cast<int>(fx) + 1, d.width);
  const int y0 = wrap(static_cast<int>(fy), d.height), y1 = wrap(static_cast<int>(fy) + 1, d.height);
  auto at = [&](int xx, int yy) {
    const std::array<uint8_t, 3>& c = d.codes[static_cast<std::size_t>(yy) * d.width + xx];
    return Eigen::Vector3f(linear_[c[0]], linear_[c[1]], linear_[c[2]]);
  };
  return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x1, y0)) + ay * ((1 - ax) * at(x0, y1) + ax * at(x1, y1));
}

const model::Material& MaterialOf(const model::SceneSnapshot& snapshot, const SurfaceHit& hit) {
  static const model::Material kDefault;
  const int index = snapshot.parts[hit.part_index].material;
  if (snapshot.materials == nullptr || index < 0 || index >= static_cast<int>(snapshot.materials->size())) {
    return kDefault;
  }
  return (*snapshot.materials)[index];
}

Eigen::Vector3f AlbedoAt(const model::SceneSnapshot& snapshot, const LinearTextures& textures, const SurfaceHit& hit) {
  const model::Material& material = MaterialOf(snapshot, hit);
  if (material.texture < 0) return material.albedo;
  return material.albedo.cwiseProduct(textures.Sample(material.texture, hit.uv * material.uv_scale));
}

Eigen::Vector3d SampleCosineHemisphere(const Eigen::Vector3d& normal, double u1, double u2) {
  const double r = std::sqrt(u1);
  const double phi = 2.0 * kPi * u2;
  const double x = r * std::cos(phi), y = r * std::sin(phi);
  const double z = std::sqrt(std::max(0.0, 1.0 - u1));
  // An orthonormal basis around the normal (Duff et al., "Building an orthonormal basis, revisited").
  const double sign = std::copysign(1.0, normal.z());
  const double a = -1.0 / (sign + normal.z());
  const double b = normal.x() * normal.y() * a;
  const Eigen::Vector3d t(1.0 + sign * normal.x() * normal.x() * a, sign * b, -sign * normal.x());
  const Eigen::Vector3d s(b, sign + normal.y() * normal.y() * a, -normal.y());
  return (x * t + y * s + z * normal).normalized();
}

double RayEpsilon(const Eigen::Vector3d& point) {
  return 1e-5 * (1.0 + point.cwiseAbs().maxCoeff());
}

namespace {

// Adds one light sample at `sample_point` carrying irradiance `e` (before the cosine at the receiver
// and visibility), returning whether it was visible.
void AddSample(const EmbreeScene& scene, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
               const Eigen::Vector3d& to_light, double distance, const Eigen::Vector3f& e_unshadowed,
               const Eigen::Vector3d* to_eye, float k_s, float shininess, DirectLight& out) {
  const double cos_receiver = normal.dot(to_light);
  if (cos_receiver <= 0.0) return;
  const double eps = RayEpsilon(point);
  if (scene.Occluded(point + eps * normal, to_light, 0.0, distance - 2.0 * eps)) return;
  const Eigen::Vector3f e = e_unshadowed * static_cast<float>(cos_receiver);
  out.irradiance += e;
  if (to_eye != nullptr && k_s > 0.0f) {
    const Eigen::Vector3d half = (to_light + *to_eye).normalized();
    const double h_dot_n = std::max(0.0, half.dot(normal));
    out.specular += e * static_cast<float>(k_s / kPi * std::pow(h_dot_n, static_cast<double>(shininess)));
  }
}

}  // namespace

DirectLight ComputeDirectLight(const EmbreeScene& scene, const model::PosedLight& posed, const Eigen::Vector3d& point,
                               const Eigen::Vector3d& normal, int area_samples, SampleStream& random,
                               const Eigen::Vector3d* to_eye, float k_s, float shininess) {
  DirectLight out;
  const model::Light& light = posed.light;
  if (!light.on) return out;
  const Eigen::Vector3d light_z = posed.world_from_light.RotateVector(Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d origin = posed.world_from_light.translation();
  if (light.kind == model::Light::Kind::kArea) {
    const int n = std::max(1, static_cast<int>(std::lround(std::sqrt(std::max(1, area_samples)))));
    const double area = light.size.x() * light.size.y();
    const Eigen::Vector3f weight = light.radiance * static_cast<float>(area / (n * n));
    // Monte Carlo over the rectangle, keeping the unshadowed geometric sum for the ratio estimate below.
    double geometric_all = 0.0, geometric_visible = 0.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double sx = ((i + random.Uniform()) / n - 0.5) * light.size.x();
        const double sy = ((j + random.Uniform()) / n - 0.5) * light.size.y();
        const Eigen::Vector3d q = posed.world_from_light * Eigen::Vector3d(sx, sy, 0.0);
        const Eigen::Vector3d d = q - point;
        const double dist2 = d.squaredNorm();
        if (dist2 <= 0.0) continue;
        const double dist = std::sqrt(dist2);
        const Eigen::Vector3d to_light = d / dist;
        const double cos_light = -light_z.dot(to_light);
        const double cos_receiver = normal.dot(to_light);
        if (cos_light <= 0.0 || cos_receiver <= 0.0) continue;
        const double g = cos_light * cos_receiver / dist2;
        geometric_all += g;
        const Eigen::Vector3f before = out.irradiance;
        AddSample(scene, point, normal, to_light, dist, weight * static_cast<float>(cos_light / dist2), to_eye, k_s,
                  shininess, out);
        if (out.irradiance != before) geometric_visible += g;
      }
    }
    // Where the whole rectangle lies above the receiver's horizon and faces the point, its unshadowed
    // irradiance is known exactly (Lambert's polygon formula); the samples then only estimate which
    // fraction of it is visible, so unshadowed surfaces get exact direct light.
    const Eigen::Vector3d centre = posed.world_from_light.translation();
    if (geometric_all > 0.0 && light_z.dot(point - centre) > 0.0) {
      Eigen::Vector3d corners[4];
      bool above = true;
      const double hx = 0.5 * light.size.x(), hy = 0.5 * light.size.y();
      const double signs[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (int c = 0; c < 4; ++c) {
        corners[c] = posed.world_from_light * Eigen::Vector3d(signs[c][0] * hx, signs[c][1] * hy, 0.0);
        above = above && normal.dot(corners[c] - point) > 0.0;
      }
      if (above) {
        double sum = 0.0;
        for (int c = 0; c < 4; ++c) {
          const Eigen::Vector3d a = (corners[c] - point).normalized();
          const Eigen::Vector3d b = (corners[(c + 1) % 4] - point).normalized();
          const Eigen::Vector3d axb = a.cross(b);
          const double sin_theta = axb.norm();
          if (sin_theta <= 0.0) continue;
          sum += std::atan2(sin_theta, a.dot(b)) * normal.dot(axb / sin_theta);
        }
        const double exact = 0.5 * std::abs(sum);
        out.irradiance = light.radiance * static_cast<float>(exact * geometric_visible / geometric_all);
      }
    }
    if (geometric_all > 0.0) out.visibility = static_cast<float>(geometric_visible / geometric_all);
    return out;
  }
  const Eigen::Vector3d d = origin - point;
  const double dist2 = d.squaredNorm();
  if (dist2 <= 0.0) return out;
  const double dist = std::sqrt(dist2);
  const Eigen::Vector3d to_light = d / dist;
  double falloff = 1.0;
  if (light.kind == model::Light::Kind::kSpot) {
    const double angle = std::acos(std::clamp(-light_z.dot(to_light), -1.0, 1.0));
    if (angle >= light.spot_outer) return out;
    if (angle > light.spot_inner && light.spot_outer > light.spot_inner) {
      const double t = (light.spot_outer - angle) / (light.spot_outer - light.spot_inner);
      falloff = t * t * (3.0 - 2.0 * t);
    }
  }
  AddSample(scene, point, normal, to_light, dist, light.intensity * static_cast<float>(falloff / dist2), to_eye, k_s,
            shininess, out);
  if (normal.dot(to_light) > 0.0 && out.irradiance.isZero()) out.visibility = 0.0f;
  return out;
}

SpecularLight::SpecularLight(const model::PosedLight& light)
    : posed(&light),
      axis(light.world_from_light.RotateVector(Eigen::Vector3d::UnitZ())),
      centre(light.world_from_light.translation()),
      cos_inner(std::cos(light.light.spot_inner)),
      cos_outer(std::cos(light.light.spot_outer)) {}

Eigen::Vector3f SpecularFromLight(const model::PosedLight& posed, const Eigen::Vector3d& point,
                                  const Eigen::Vector3d& normal, const Eigen::Vector3d& to_eye, float k_s,
                                  float shininess) {
  return SpecularFromLight(SpecularLight(posed), point, normal, to_eye, k_s, shininess);
}

Eigen::Vector3f SpecularFromLight(const SpecularLight& prepared, const Eigen::Vector3d& point,
                                  const Eigen::Vector3d& normal, const Eigen::Vector3d& to_eye, float k_s,
                                  float shininess) {
  const model::Light& light = prepared.posed->light;
  if (!light.on || k_s <= 0.0f) return Eigen::Vector3f::Zero();
  const Eigen::Vector3d& light_z = prepared.axis;
  const Eigen::Vector3d d = prepared.centre - point;
  const double dist2 = d.squaredNorm();
  if (dist2 <= 0.0) return Eigen::Vector3f::Zero();
  const Eigen::Vector3d to_light = d / std::sqrt(dist2);
  const double cos_receiver = normal.dot(to_light);
  if (cos_receiver <= 0.0) return Eigen::Vector3f::Zero();
  const double cos_light = -light_z.dot(to_light);
  Eigen::Vector3f e;
  if (light.kind == model::Light::Kind::kArea) {
    if (cos_light <= 0.0) return Eigen::Vector3f::Zero();
    e = light.radiance * static_cast<float>(light.size.x() * light.size.y() * cos_light * cos_receiver / dist2);
  } else {
    double falloff = 1.0;
    if (light.kind == model::Light::Kind::kSpot) {
      // The angle only inside the cone's soft edge (cosines order the angles outside it).
      if (cos_light <= prepared.cos_outer) return Eigen::Vector3f::Zero();
      if (cos_light < prepared.cos_inner) {
        const double angle = std::acos(std::clamp(cos_light, -1.0, 1.0));
        if (angle >= light.spot_outer) return Eigen::Vector3f::Zero();
        if (angle > light.spot_inner && light.spot_outer > light.spot_inner) {
          const double t = (light.spot_outer - angle) / (light.spot_outer - light.spot_inner);
          falloff = t * t * (3.0 - 2.0 * t);
        }
      }
    }
    e = light.intensity * static_cast<float>(falloff * cos_receiver / dist2);
  }
  const Eigen::Vector3d half = (to_light + to_eye).normalized();
  const double h_dot_n = std::max(0.0, half.dot(normal));
  return e * static_cast<float>(k_s / kPi * PowerOf(h_dot_n, static_cast<double>(shininess)));
}

}  // namespace presight::sim
