// LightingCache: the view-independent irradiance H of every surface (direct + indirect), stored in
// world-space light maps, built once per SceneSnapshot::lighting_key.
//
// Each triangle of each posed part gets a small grid of texels of about `texel_size` metres: the grid
// is laid over the triangle with one corner collapsed onto the vertex opposite its shortest edge
// (parameters a from that vertex to the opposite edge, b along that edge), so slivers get few texels and
// no texel falls outside its triangle. At each texel centre the cache stores the front-side irradiance
//   H = sum over lights of E_l (stratified shadow rays, `direct_samples` per area light)
//     + the indirect irradiance, estimated by cosine-weighted Monte Carlo path tracing with
//       next-event estimation (`indirect_samples` paths; Russian roulette after `roulette_after`
//       bounces; at most `max_bounces`); paths pick up emission (Le) of the surfaces they hit,
// so that a surface's radiosity is B = pi Le + rho H (seed 001 eq. 5; textured surfaces reflect with
// their local albedo at render time, the path tracer uses the albedo at each hit). Lookups interpolate
// bilinearly within a triangle's grid.
//
// Builds are deterministic: texel k of part p draws from SampleStream(seed, kDomainTexel, p, k). When
// only part poses change, Update recomputes only the texels the move can change (see Update).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "presight/model/scene.h"
#include "presight/sim/embree_scene.h"
#include "presight/sim/shading.h"
#include "presight/util/status.h"

namespace presight::sim {

struct LightingOptions {
  double texel_size = 0.04;       // [m] light-map texel edge
  int max_texels_per_edge = 256;  // cap on a triangle's grid along either direction
  int direct_samples = 9;         // shadow rays per area light per texel (rounded to a square)
  int indirect_samples = 12;      // paths per texel for the indirect irradiance; 0 = direct only
  int max_bounces = 6;            // path length limit
  int roulette_after = 3;         // bounces before Russian roulette starts
  uint64_t seed = 1;              // light-map sampling (independent of the camera seed)
  int threads = 0;                // 0 = one per hardware thread
  // When only part poses changed since the last build, recompute only the texels whose irradiance can
  // change (see LightingCache::Update); false rebuilds every texel.
  bool incremental_updates = true;
  // An incremental update recomputes a static texel when a moved part (before or after the move,
  // bounded by its sphere and its surface area) may cover more than this fraction of the texel's
  // cosine-weighted hemisphere, so that the indirect light it keeps differs from a full rebuild's by
  // less than the sampling noise.
  double update_view_fraction = 0.01;

  // kInvalidArgument naming the field: "LightingOptions.texel_size = 0 must be positive".
  Status Validate() const;
  bool operator==(const LightingOptions&) const = default;
};

class LightingCache {
 public:
  LightingCache() = default;

  // Rebuilds the light maps when snapshot.lighting_key, the parts' meshes or the options differ from
  // the last build; `scene` must already hold `snapshot`. Returns true when it rebuilt. Precondition:
  // options valid.
  //
  // When only part poses changed (the same meshes, materials, textures, lights and options, and
  // options.incremental_updates), the update is incremental: the moved parts get new grids and all their
  // texels are recomputed, and a static texel is recomputed when one of its shadow rays to a light (in
  // the cone from the texel to a ball holding the light) may pass through a moved part's bounding
  // sphere before or after the move, or when such a sphere lies in front of it and the part may cover
  // more than options.update_view_fraction of its cosine-weighted hemisphere (the smaller of
  // (r / d)^2 and area / (pi (d - r)^2)). Every recomputed texel draws from
  // the same stream as in a full build, so it equals a full rebuild's value exactly; the others keep
  // values that differ from a rebuild's only by light that reaches them over two or more bounces via
  // the moved parts, or via parts that fill a small part of their view (below the sampling noise).
  bool Update(const model::SceneSnapshot& snapshot, const EmbreeScene& scene, const LinearTextures& textures,
              const LightingOptions& options);

  // The cached front-side irradiance H [W/m^2] at a hit (bilinear within the triangle's grid). Zero for
  // a part that has no light map.
  Eigen::Vector3f Irradiance(const SurfaceHit& hit) const;
  // The cached fraction [0, 1] of light `light` (index into snapshot.lights) that reaches the hit
  // (bilinear like Irradiance): the shadow term of the specular highlights, so frames need no shadow
  // rays. 1 for an index or part without a map.
  float Visibility(const SurfaceHit& hit, int light) const;
  // Irradiance(hit), and Visibility(hit, l) into visibility[l] for l in [0, light_count), from one
  // lookup (the renderer's per-pixel call).
  Eigen::Vector3f IrradianceAndVisibility(const SurfaceHit& hit, int light_count, float* visibility) const;

  bool built() const { return built_; }
  uint64_t key() const { return key_; }
  int64_t texel_count() const { return texel_count_; }
  double build_seconds() const { return build_seconds_; }
  int64_t build_rays() const { return build_rays_; }
  int64_t builds() const { return builds_; }
  // Incremental updates since construction (counted in builds() too).
  int64_t incremental_updates() const { return incremental_updates_; }
  // Texels computed by the last update (texel_count() for a full build).
  int64_t last_update_texels() const { return last_update_texels_; }
  // The stored irradiance [W/m^2] of texel `texel` of part `part` (for tests: 0 <= texel <
  // part_texel_count(part)), and a part's number of texels (0 for an index out of range).
  Eigen::Vector3f TexelIrradiance(int part, int texel) const;
  int part_texel_count(int part) const;

 private:
  struct TriangleMap {
    int offset = 0;      // first texel in PartMap::texels
    int na = 1, nb = 1;  // grid size along a (apex to opposite edge) and b (along that edge)
    int apex = 0;        // the vertex (0, 1, 2) opposite the shortest edge
  };
  struct PartMap {
    const model::TriangleMesh* mesh = nullptr;
    std::vector<TriangleMap> triangles;
    std::vector<Eigen::Vector3f> texels;
    std::vector<float> visibility;  // light_count per texel
  };
  struct Sphere {
    Eigen::Vector3d centre;
    double radius;
    double area = 0.0;  // [m^2] surface area of what the sphere holds (its projected area is at most this)
  };
  struct TexelRef {
    int part, texel;
  };
  // The four texels and weights of a bilinear lookup; false when the hit has no map.
  bool Lookup(const SurfaceHit& hit, int texels[4], float weights[4]) const;
  // Lays out part p's grids (zeroed texels) for its pose in `scene`; returns its texel count.
  int LayOut(int p, const model::SceneSnapshot& snapshot, const EmbreeScene& scene);
  // The triangle of `map` that holds texel `texel`.
  static int TriangleOf(const PartMap& map, int texel);
  // The surface point at the centre of texel `texel` (of triangle `triangle`) of part `part`.
  SurfaceHit TexelSurface(const EmbreeScene& scene, int part, int triangle, int texel) const;
  // Computes the listed texels (in parallel; each from its own stream).
  void FillTexels(const model::SceneSnapshot& snapshot, const EmbreeScene& scene, const LinearTextures& textures,
                  const std::vector<TexelRef>& texels);
  // A sphere holding the part's vertices in the world, with the part's surface area.
  static Sphere BoundingSphere(const model::PosedPart& part);
  int light_count_ = 0;

  bool built_ = false;
  uint64_t key_ = 0;
  LightingOptions options_;
  std::vector<PartMap> parts_;
  int64_t texel_count_ = 0;
  double build_seconds_ = 0.0;
  int64_t build_rays_ = 0;
  int64_t builds_ = 0;
  int64_t incremental_updates_ = 0;
  int64_t last_update_texels_ = 0;
  // What the light maps were computed for (to tell whether an incremental update is possible).
  std::vector<Rigid3> poses_;
  std::vector<Sphere> bounds_;
  std::vector<int> part_materials_;
  std::vector<model::PosedLight> lights_;
  const void* materials_ = nullptr;
  const void* textures_ = nullptr;
};

// The outgoing radiance carried back along a path from `origin` in `direction` (unit): the radiance
// of the first surface hit, Le + rho (E_direct + H_indirect) / pi, with the indirect part estimated
// recursively. Exposed for tests of the estimator; used by the light-map build.
Eigen::Vector3f TracePathRadiance(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                                  const LinearTextures& textures, const LightingOptions& options,
                                  const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  SampleStream& random);

}  // namespace presight::sim
