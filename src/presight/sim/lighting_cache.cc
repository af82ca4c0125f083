#include "presight/sim/lighting_cache.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "presight/sim/parallel.h"
#include "presight/util/clock.h"
#include "presight/util/text.h"

namespace presight::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kChunk = 64;

Status Positive(const char* field, double value) {
  if (std::isfinite(value) && value > 0) return OkStatus();
  return Error(ErrorCode::kInvalidArgument, StringPrintf("LightingOptions.%s = %g must be positive", field, value));
}

Status NonNegative(const char* field, int value) {
  if (value >= 0) return OkStatus();
  return Error(ErrorCode::kInvalidArgument, StringPrintf("LightingOptions.%s = %d must be >= 0", field, value));
}

// The direct irradiance of all lights; each light's visibility goes to visibility[l] when given.
Eigen::Vector3f DirectIrradiance(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                                 const Eigen::Vector3d& point, const Eigen::Vector3d& normal, int samples,
                                 SampleStream& random, float* visibility = nullptr) {
  Eigen::Vector3f e = Eigen::Vector3f::Zero();
  for (std::size_t l = 0; l < snapshot.lights.size(); ++l) {
    const DirectLight direct = ComputeDirectLight(scene, snapshot.lights[l], point, normal, samples, random);
    e += direct.irradiance;
    if (visibility != nullptr) visibility[l] = direct.visibility;
  }
  return e;
}

// The normal on the side a ray leaves from: the shading normal unless it points behind the triangle.
Eigen::Vector3d FrontNormal(const SurfaceHit& hit) {
  return hit.shading_normal_in_world.dot(hit.geometric_normal_in_world) > 0.0 ? hit.shading_normal_in_world
                                                                              : hit.geometric_normal_in_world;
}

}  // namespace

Status LightingOptions::Validate() const {
  PRESIGHT_TRY(Positive("texel_size", texel_size));
  PRESIGHT_TRY(Positive("max_texels_per_edge", max_texels_per_edge));
  PRESIGHT_TRY(Positive("direct_samples", direct_samples));
  PRESIGHT_TRY(NonNegative("indirect_samples", indirect_samples));
  PRESIGHT_TRY(Positive("max_bounces", max_bounces));
  PRESIGHT_TRY(NonNegative("roulette_after", roulette_after));
  PRESIGHT_TRY(NonNegative("threads", threads));
  if (!std::isfinite(update_view_fraction) || update_view_fraction < 0.0) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("LightingOptions.update_view_fraction = %g must be >= 0", update_view_fraction));
  }
  return OkStatus();
}

Eigen::Vector3f TracePathRadiance(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                                  const LinearTextures& textures, const LightingOptions& options,
                                  const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  SampleStream& random) {
  Eigen::Vector3f radiance = Eigen::Vector3f::Zero();
  Eigen::Vector3f throughput = Eigen::Vector3f::Ones();
  Eigen::Vector3d o = origin, d = direction;
  for (int bounce = 0; bounce < options.max_bounces; ++bounce) {
    const std::optional<SurfaceHit> hit = scene.Intersect(o, d, 0.0, std::numeric_limits<double>::infinity());
    if (!hit || !hit->front_face) break;
    const model::Material& material = MaterialOf(snapshot, *hit);
    const Eigen::Vector3f albedo = AlbedoAt(snapshot, textures, *hit);
    const Eigen::Vector3d normal = FrontNormal(*hit);
    const double eps = RayEpsilon(hit->point_in_world);
    const Eigen::Vector3d start = hit->point_in_world + eps * hit->geometric_normal_in_world;
    radiance += throughput.cwiseProduct(material.emission);
    if (albedo.maxCoeff() <= 0.0f) break;
    const Eigen::Vector3f direct = DirectIrradiance(snapshot, scene, start, normal, 1, random);
    radiance += throughput.cwiseProduct(albedo).cwiseProduct(direct) / static_cast<float>(kPi);
    if (bounce + 1 >= options.max_bounces) break;
    throughput = throughput.cwiseProduct(albedo);
    if (bounce + 1 >= options.roulette_after) {
      const double survive = std::min(0.95, static_cast<double>(albedo.maxCoeff()));
      if (random.Uniform() >= survive) break;
      throughput /= static_cast<float>(survive);
    }
    const double u1 = random.Uniform(), u2 = random.Uniform();
    o = start;
    d = SampleCosineHemisphere(normal, u1, u2);
  }
  return radiance;
}

namespace {

bool SamePose(const Rigid3& a, const Rigid3& b) {
  return a.translation() == b.translation() && a.rotation().coeffs() == b.rotation().coeffs();
}

bool SameLight(const model::PosedLight& a, const model::PosedLight& b) {
  const model::Light& x = a.light;
  const model::Light& y = b.light;
  return x.kind == y.kind && x.on == y.on && x.size == y.size && x.radiance == y.radiance &&
         x.intensity == y.intensity && x.spot_inner == y.spot_inner && x.spot_outer == y.spot_outer &&
         SamePose(a.world_from_light, b.world_from_light);
}

// The distance from `c` to the convex hull of the point `p` and the ball of radius `r` about `q` (the
// region that the shadow rays from p to a light inside that ball sweep); 0 inside.
double ShadowConeDistance(const Eigen::Vector3d& c, const Eigen::Vector3d& p, const Eigen::Vector3d& q, double r) {
  const Eigen::Vector3d axis = q - p;
  const double length = axis.norm();
  const double to_ball = (c - q).norm() - r;
  if (length <= r) return std::max(0.0, std::min(to_ball, (c - p).norm()));
  const Eigen::Vector3d u = axis / length;
  // In the plane of the axis and c: x along the axis, y away from it.
  const double x = (c - p).dot(u);
  const double y = (c - p - x * u).norm();
  const double sin_a = r / length, cos_a = std::sqrt(1.0 - sin_a * sin_a);
  const double along = x * cos_a + y * sin_a;   // along the cone's side from the apex
  const double across = y * cos_a - x * sin_a;  // out of the side (negative inside)
  const double side = length * cos_a;           // the side's length to where it touches the ball
  if (along < 0.0) return (c - p).norm();
  if (along > side) return std::max(0.0, to_ball);
  return std::max(0.0, across);
}

}  // namespace

LightingCache::Sphere LightingCache::BoundingSphere(const model::PosedPart& part) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  const Eigen::Matrix3d r = part.world_from_part.RotationMatrix();
  const Eigen::Vector3d& t = part.world_from_part.translation();
  for (const Eigen::Vector3f& v : part.mesh->positions) {
    const Eigen::Vector3d w = r * v.cast<double>() + t;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
  if (part.mesh->positions.empty()) return {t, 0.0, 0.0};
  double area = 0.0;
  for (const Eigen::Vector3i& tri : part.mesh->triangles) {
    const Eigen::Vector3d a = part.mesh->positions[tri[0]].cast<double>();
    area +=
        0.5 *
        (part.mesh->positions[tri[1]].cast<double>() - a).cross(part.mesh->positions[tri[2]].cast<double>() - a).norm();
  }
  return {0.5 * (lo + hi), 0.5 * (hi - lo).norm(), area};
}

int LightingCache::LayOut(int p, const model::SceneSnapshot& snapshot, const EmbreeScene& scene) {
  PartMap& map = parts_[p];
  const model::TriangleMesh& mesh = *snapshot.parts[p].mesh;
  map.mesh = &mesh;
  map.triangles.assign(mesh.triangles.size(), TriangleMap{});
  int offset = 0;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    Eigen::Vector3d v[3];
    scene.TriangleInWorld(p, t, v);
    double lengths[3];
    for (int k = 0; k < 3; ++k) lengths[k] = (v[(k + 2) % 3] - v[(k + 1) % 3]).norm();  // opposite vertex k
    const int apex = static_cast<int>(std::min_element(lengths, lengths + 3) - lengths);
    const double long_side = std::max(lengths[(apex + 1) % 3], lengths[(apex + 2) % 3]);
    TriangleMap& tm = map.triangles[t];
    tm.apex = apex;
    tm.na = std::clamp(static_cast<int>(std::ceil(long_side / options_.texel_size)), 1, options_.max_texels_per_edge);
    tm.nb =
        std::clamp(static_cast<int>(std::ceil(lengths[apex] / options_.texel_size)), 1, options_.max_texels_per_edge);
    tm.offset = offset;
    offset += tm.na * tm.nb;
  }
  map.texels.assign(offset, Eigen::Vector3f::Zero());
  map.visibility.assign(static_cast<std::size_t>(offset) * light_count_, 1.0f);
  return offset;
}

int LightingCache::TriangleOf(const PartMap& map, int texel) {
  return static_cast<int>(std::upper_bound(map.triangles.begin(), map.triangles.end(), texel,
                                           [](int value, const TriangleMap& tm) { return value < tm.offset; }) -
                          map.triangles.begin()) -
         1;
}

SurfaceHit LightingCache::TexelSurface(const EmbreeScene& scene, int part, int triangle, int texel) const {
  const TriangleMap& tm = parts_[part].triangles[triangle];
  const int local = texel - tm.offset;
  const double a = (local / tm.nb + 0.5) / tm.na;
  const double b = (local % tm.nb + 0.5) / tm.nb;
  double w[3];
  w[tm.apex] = 1.0 - a;
  w[(tm.apex + 1) % 3] = a * (1.0 - b);
  w[(tm.apex + 2) % 3] = a * b;
  return scene.SurfaceAt(part, triangle, w[1], w[2]);
}

void LightingCache::FillTexels(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                               const LinearTextures& textures, const std::vector<TexelRef>& texels) {
  const LightingOptions& options = options_;
  const int chunks = static_cast<int>((texels.size() + kChunk - 1) / kChunk);
  ParallelFor(chunks, options.threads, [&](int c) {
    const std::size_t end = std::min(texels.size(), static_cast<std::size_t>(c + 1) * kChunk);
    for (std::size_t i = static_cast<std::size_t>(c) * kChunk; i < end; ++i) {
      const int p = texels[i].part, k = texels[i].texel;
      PartMap& map = parts_[p];
      const SurfaceHit surface = TexelSurface(scene, p, TriangleOf(map, k), k);
      const Eigen::Vector3d normal = FrontNormal(surface);
      const Eigen::Vector3d start =
          surface.point_in_world + RayEpsilon(surface.point_in_world) * surface.geometric_normal_in_world;
      SampleStream random(options.seed, kDomainTexel, static_cast<uint64_t>(p), static_cast<uint64_t>(k));
      Eigen::Vector3f h =
          DirectIrradiance(snapshot, scene, start, normal, options.direct_samples, random,
                           light_count_ > 0 ? &map.visibility[static_cast<std::size_t>(k) * light_count_] : nullptr);
      if (options.indirect_samples > 0) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        const int n = options.indirect_samples;
        // Stratified in the first coordinate of the hemisphere sample.
        for (int s = 0; s < n; ++s) {
          const double u1 = (s + random.Uniform()) / n, u2 = random.Uniform();
          const Eigen::Vector3d direction = SampleCosineHemisphere(normal, u1, u2);
          sum += TracePathRadiance(snapshot, scene, textures, options, start, direction, random);
        }
        h += sum * static_cast<float>(kPi / n);
      }
      map.texels[k] = h;
    }
  });
}

bool LightingCache::Update(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                           const LinearTextures& textures, const LightingOptions& options) {
  bool same = built_ && key_ == snapshot.lighting_key && options_ == options && parts_.size() == snapshot.parts.size();
  for (std::size_t i = 0; same && i < parts_.size(); ++i) same = parts_[i].mesh == snapshot.parts[i].mesh.get();
  if (same) return false;

  Stopwatch stopwatch;
  const int64_t rays_before = scene.rays_traced();
  // Only poses changed (same meshes, materials, textures, lights and options): an incremental update.
  bool incremental = built_ && options.incremental_updates && options_ == options &&
                     parts_.size() == snapshot.parts.size() && materials_ == snapshot.materials.get() &&
                     textures_ == snapshot.textures.get() && lights_.size() == snapshot.lights.size();
  for (std::size_t i = 0; incremental && i < parts_.size(); ++i) {
    incremental = parts_[i].mesh == snapshot.parts[i].mesh.get() && part_materials_[i] == snapshot.parts[i].material;
  }
  for (std::size_t l = 0; incremental && l < lights_.size(); ++l) {
    incremental = SameLight(lights_[l], snapshot.lights[l]);
  }
  options_ = options;
  key_ = snapshot.lighting_key;
  light_count_ = static_cast<int>(snapshot.lights.size());
  std::vector<TexelRef> work;
  if (incremental) {
    // The moved parts' bounds before and after.
    std::vector<Sphere> moved;
    std::vector<int> moved_parts;
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      if (SamePose(poses_[p], snapshot.parts[p].world_from_part)) continue;
      moved_parts.push_back(static_cast<int>(p));
      moved.push_back(bounds_[p]);
      bounds_[p] = BoundingSphere(snapshot.parts[p]);
      moved.push_back(bounds_[p]);
    }
    // The lights as spheres that hold them (shadow rays end inside them).
    std::vector<Sphere> lights;
    for (const model::PosedLight& light : snapshot.lights) {
      if (!light.light.on) continue;
      const double radius = light.light.kind == model::Light::Kind::kArea ? 0.5 * light.light.size.norm() : 0.0;
      lights.push_back({light.world_from_light.translation(), radius, 0.0});
    }
    std::vector<uint8_t> is_moved(parts_.size(), 0);
    texel_count_ = 0;
    for (int p : moved_parts) {
      is_moved[p] = 1;
      LayOut(p, snapshot, scene);
    }
    for (std::size_t p = 0; p < parts_.size(); ++p) texel_count_ += static_cast<int64_t>(parts_[p].texels.size());
    // A static texel is recomputed when a shadow ray to a light may pass through a moved part's old or
    // new bounds, or when those bounds cover more than update_view_fraction of its cosine-weighted
    // hemisphere (its indirect light may then change by more than the sampling noise).
    std::vector<std::vector<uint8_t>> marks(parts_.size());
    const double fraction = options.update_view_fraction;
    ParallelFor(static_cast<int>(parts_.size()), options.threads, [&](int p) {
      const PartMap& map = parts_[p];
      marks[p].assign(map.texels.size(), is_moved[p]);
      if (is_moved[p] != 0 || moved.empty()) return;
      for (int t = 0; t < static_cast<int>(map.triangles.size()); ++t) {
        const TriangleMap& tm = map.triangles[t];
        for (int k = tm.offset; k < tm.offset + tm.na * tm.nb; ++k) {
          const SurfaceHit surface = TexelSurface(scene, p, t, k);
          const Eigen::Vector3d normal = FrontNormal(surface);
          const Eigen::Vector3d& point = surface.point_in_world;
          bool affected = false;
          for (const Sphere& b : moved) {
            const Eigen::Vector3d to_centre = b.centre - point;
            const double d = to_centre.norm();
            if (d <= b.radius) {
              affected = true;
            } else if (normal.dot(to_centre) > -b.radius - 1e-3) {
              // In front: the part's share of the cosine-weighted hemisphere is at most its projected
              // solid angle over pi, bounded by the sphere's, (r / d)^2, and by its area seen from the
              // sphere's nearest point, area / (pi (d - r)^2), whichever is smaller (long thin links).
              const double gap = d - b.radius;
              const double share = std::min(b.radius * b.radius / (d * d), b.area / (kPi * gap * gap));
              affected = share > fraction;
              for (std::size_t l = 0; !affected && l < lights.size(); ++l) {
                affected = ShadowConeDistance(b.centre, point, lights[l].centre, lights[l].radius) <= b.radius;
              }
            }
            if (affected) break;
          }
          marks[p][k] = affected ? 1 : 0;
        }
      }
    });
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      poses_[p] = snapshot.parts[p].world_from_part;
      for (int k = 0; k < static_cast<int>(marks[p].size()); ++k) {
        if (marks[p][k] != 0) work.push_back({static_cast<int>(p), k});
      }
    }
    ++incremental_updates_;
  } else {
    parts_.assign(snapshot.parts.size(), PartMap{});
    texel_count_ = 0;
    poses_.clear();
    bounds_.clear();
    part_materials_.clear();
    for (std::size_t p = 0; p < snapshot.parts.size(); ++p) {
      const int count = LayOut(static_cast<int>(p), snapshot, scene);
      texel_count_ += count;
      for (int k = 0; k < count; ++k) work.push_back({static_cast<int>(p), k});
      poses_.push_back(snapshot.parts[p].world_from_part);
      bounds_.push_back(BoundingSphere(snapshot.parts[p]));
      part_materials_.push_back(snapshot.parts[p].material);
    }
    lights_ = snapshot.lights;
    materials_ = snapshot.materials.get();
    textures_ = snapshot.textures.get();
  }
  FillTexels(snapshot, scene, textures, work);
  built_ = true;
  ++builds_;
  last_update_texels_ = static_cast<int64_t>(work.size());
  build_seconds_ = stopwatch.ElapsedSeconds();
  build_rays_ = scene.rays_traced() - rays_before;
  return true;
}

Eigen::Vector3f LightingCache::TexelIrradiance(int part, int texel) const {
  return parts_[part].texels[texel];
}

int LightingCache::part_texel_count(int part) const {
  return part >= 0 && part < static_cast<int>(parts_.size()) ? static_cast<int>(parts_[part].texels.size()) : 0;
}

bool LightingCache::Lookup(const SurfaceHit& hit, int texels[4], float weights[4]) const {
  if (hit.part_index < 0 || hit.part_index >= static_cast<int>(parts_.size())) return false;
  const PartMap& map = parts_[hit.part_index];
  if (hit.triangle < 0 || hit.triangle >= static_cast<int>(map.triangles.size())) return false;
  const TriangleMap& tm = map.triangles[hit.triangle];
  const double w[3] = {1.0 - hit.b1 - hit.b2, hit.b1, hit.b2};
  const double a = std::clamp(1.0 - w[tm.apex], 0.0, 1.0);
  const double b = a > 1e-12 ? std::clamp(w[(tm.apex + 2) % 3] / a, 0.0, 1.0) : 0.5;
  // Bilinear inside the grid, linear extrapolation over the half texel at its borders.
  const double x = std::clamp(a * tm.na - 0.5, -0.5, tm.na - 0.5);
  const double y = std::clamp(b * tm.nb - 0.5, -0.5, tm.nb - 0.5);
  const int x0 = tm.na > 1 ? std::clamp(static_cast<int>(std::floor(x)), 0, tm.na - 2) : 0;
  const int y0 = tm.nb > 1 ? std::clamp(static_cast<int>(std::floor(y)), 0, tm.nb - 2) : 0;
  const int x1 = std::min(x0 + 1, tm.na - 1), y1 = std::min(y0 + 1, tm.nb - 1);
  const float fx = tm.na > 1 ? static_cast<float>(x - x0) : 0.0f;
  const float fy = tm.nb > 1 ? static_cast<float>(y - y0) : 0.0f;
  texels[0] = tm.offset + x0 * tm.nb + y0;
  texels[1] = tm.offset + x0 * tm.nb + y1;
  texels[2] = tm.offset + x1 * tm.nb + y0;
  texels[3] = tm.offset + x1 * tm.nb + y1;
  weights[0] = (1 - fx) * (1 - fy);
  weights[1] = (1 - fx) * fy;
  weights[2] = fx * (1 - fy);
  weights[3] = fx * fy;
  return true;
}

Eigen::Vector3f LightingCache::Irradiance(const SurfaceHit& hit) const {
  int texels[4];
  float weights[4];
  if (!Lookup(hit, texels, weights)) return Eigen::Vector3f::Zero();
  const PartMap& map = parts_[hit.part_index];
  Eigen::Vector3f value = Eigen::Vector3f::Zero();
  for (int i = 0; i < 4; ++i) value += weights[i] * map.texels[texels[i]];
  return value.cwiseMax(0.0f);
}

Eigen::Vector3f LightingCache::IrradianceAndVisibility(const SurfaceHit& hit, int light_count,
                                                       float* visibility) const {
  int texels[4];
  float weights[4];
  if (!Lookup(hit, texels, weights)) {
    std::fill(visibility, visibility + light_count, 1.0f);
    return Eigen::Vector3f::Zero();
  }
  const PartMap& map = parts_[hit.part_index];
  Eigen::Vector3f value = Eigen::Vector3f::Zero();
  for (int i = 0; i < 4; ++i) value += weights[i] * map.texels[texels[i]];
  for (int light = 0; light < light_count; ++light) {
    if (light >= light_count_) {
      visibility[light] = 1.0f;
      continue;
    }
    float v = 0.0f;
    for (int i = 0; i < 4; ++i)
      v += weights[i] * map.visibility[static_cast<std::size_t>(texels[i]) * light_count_ + light];
    visibility[light] = std::clamp(v, 0.0f, 1.0f);
  }
  return value.cwiseMax(0.0f);
}

float LightingCache::Visibility(const SurfaceHit& hit, int light) const {
  int texels[4];
  float weights[4];
  if (light < 0 || light >= light_count_ || !Lookup(hit, texels, weights)) return 1.0f;
  const PartMap& map = parts_[hit.part_index];
  float value = 0.0f;
  for (int i = 0; i < 4; ++i)
    value += weights[i] * map.visibility[static_cast<std::size_t>(texels[i]) * light_count_ + light];
  return std::clamp(value, 0.0f, 1.0f);
}

}  // namespace presight::sim
