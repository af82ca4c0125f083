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

bool LightingCache::Update(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                           const LinearTextures& textures, const LightingOptions& options) {
  bool same = built_ && key_ == snapshot.lighting_key && options_ == options && parts_.size() == snapshot.parts.size();
  for (std::size_t i = 0; same && i < parts_.size(); ++i) same = parts_[i].mesh == snapshot.parts[i].mesh.get();
  if (same) return false;

  Stopwatch stopwatch;
  const int64_t rays_before = scene.rays_traced();
  options_ = options;
  key_ = snapshot.lighting_key;
  parts_.assign(snapshot.parts.size(), PartMap{});
  texel_count_ = 0;
  light_count_ = static_cast<int>(snapshot.lights.size());
  // Lay out the grids.
  struct Chunk {
    int part, begin, end;
  };
  std::vector<Chunk> chunks;
  for (std::size_t p = 0; p < snapshot.parts.size(); ++p) {
    PartMap& map = parts_[p];
    const model::TriangleMesh& mesh = *snapshot.parts[p].mesh;
    map.mesh = &mesh;
    map.triangles.resize(mesh.triangles.size());
    int offset = 0;
    for (int t = 0; t < mesh.triangle_count(); ++t) {
      Eigen::Vector3d v[3];
      scene.TriangleInWorld(static_cast<int>(p), t, v);
      double lengths[3];
      for (int k = 0; k < 3; ++k) lengths[k] = (v[(k + 2) % 3] - v[(k + 1) % 3]).norm();  // opposite vertex k
      const int apex = static_cast<int>(std::min_element(lengths, lengths + 3) - lengths);
      const double long_side = std::max(lengths[(apex + 1) % 3], lengths[(apex + 2) % 3]);
      TriangleMap& tm = map.triangles[t];
      tm.apex = apex;
      tm.na = std::clamp(static_cast<int>(std::ceil(long_side / options.texel_size)), 1, options.max_texels_per_edge);
      tm.nb =
          std::clamp(static_cast<int>(std::ceil(lengths[apex] / options.texel_size)), 1, options.max_texels_per_edge);
      tm.offset = offset;
      offset += tm.na * tm.nb;
    }
    map.texels.assign(offset, Eigen::Vector3f::Zero());
    map.visibility.assign(static_cast<std::size_t>(offset) * light_count_, 1.0f);
    texel_count_ += offset;
    for (int begin = 0; begin < offset; begin += kChunk) {
      chunks.push_back({static_cast<int>(p), begin, std::min(offset, begin + kChunk)});
    }
  }
  // Fill the texels.
  ParallelFor(static_cast<int>(chunks.size()), options.threads, [&](int c) {
    const Chunk& chunk = chunks[c];
    PartMap& map = parts_[chunk.part];
    // The triangle holding the chunk's first texel, then walk forward.
    int t = static_cast<int>(std::upper_bound(map.triangles.begin(), map.triangles.end(), chunk.begin,
                                              [](int value, const TriangleMap& tm) { return value < tm.offset; }) -
                             map.triangles.begin()) -
            1;
    for (int k = chunk.begin; k < chunk.end; ++k) {
      while (k >= map.triangles[t].offset + map.triangles[t].na * map.triangles[t].nb) ++t;
      const TriangleMap& tm = map.triangles[t];
      const int local = k - tm.offset;
      const double a = (local / tm.nb + 0.5) / tm.na;
      const double b = (local % tm.nb + 0.5) / tm.nb;
      double w[3];
      w[tm.apex] = 1.0 - a;
      w[(tm.apex + 1) % 3] = a * (1.0 - b);
      w[(tm.apex + 2) % 3] = a * b;
      const SurfaceHit surface = scene.SurfaceAt(chunk.part, t, w[1], w[2]);
      const Eigen::Vector3d normal = FrontNormal(surface);
      const Eigen::Vector3d start =
          surface.point_in_world + RayEpsilon(surface.point_in_world) * surface.geometric_normal_in_world;
      SampleStream random(options.seed, kDomainTexel, static_cast<uint64_t>(chunk.part), static_cast<uint64_t>(k));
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
  built_ = true;
  ++builds_;
  build_seconds_ = stopwatch.ElapsedSeconds();
  build_rays_ = scene.rays_traced() - rays_before;
  return true;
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
