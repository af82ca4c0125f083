// Radiometry of the sim renderer: direct light from an area light against the exact polygon formula,
// the furnace test for interreflection, textures decoded from sRGB, and the camera's value pipeline.
#include "presight/sim/lighting_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "presight/model/mesh.h"
#include "presight/sim/renderer.h"
#include "presight/sim/sim_test_scenes.h"
#include "presight/testing/testing.h"

namespace presight::sim {
namespace {

using test::LookAt;
using test::Share;
using test::SimpleCamera;
using test::SnapshotBuilder;

constexpr double kPi = std::numbers::pi;

// Irradiance at `point` (unit normal `normal`) from a Lambertian polygon of radiance `radiance`
// (Lambert's formula: E = L/2 sum_i theta_i n . unit(r_i x r_i+1)), with no occlusion.
double PolygonIrradiance(const std::vector<Eigen::Vector3d>& polygon, const Eigen::Vector3d& point,
                         const Eigen::Vector3d& normal, double radiance) {
  double sum = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector3d a = (polygon[i] - point).normalized();
    const Eigen::Vector3d b = (polygon[(i + 1) % polygon.size()] - point).normalized();
    const Eigen::Vector3d c = a.cross(b);
    const double theta = std::atan2(c.norm(), a.dot(b));
    sum += theta * normal.dot(c.normalized());
  }
  return 0.5 * radiance * std::abs(sum);
}

TEST(Radiometry, LambertianPlaneUnderAnAreaLightMatchesTheExactIrradiance) {
  SnapshotBuilder b;
  const float albedo = 0.6f;
  const int floor = b.AddMaterial(Eigen::Vector3f::Constant(albedo));
  b.AddPart(Share(model::MakePlane(2.0, 2.0)), floor, Rigid3(), 1, 1, "floor");
  const double light_radiance = 40.0;
  const Eigen::Vector2d size(0.25, 0.15);
  const Rigid3 world_from_light(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()) *
                                                   Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
                                Eigen::Vector3d(0.1, -0.05, 0.8));
  b.AddAreaLight(world_from_light, size, Eigen::Vector3f::Constant(static_cast<float>(light_radiance)));
  model::CameraEffects effects;  // gamma 2.2, exposure 1
  effects.exposure = 2.0;
  b.AddCamera("cam", SimpleCamera(80, 60, 60.0), LookAt({0.9, -0.7, 1.1}, {0.0, 0.0, 0.0}), effects);
  const model::SceneSnapshot snapshot = b.Build();

  RenderOptions options;
  options.lighting.texel_size = 0.02;
  options.lighting.direct_samples = 16;
  options.lighting.indirect_samples = 0;
  Renderer renderer(options);
  const Result<CameraFrame> frame = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(frame.ok()) << frame.error().message();

  std::vector<Eigen::Vector3d> polygon;
  for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    polygon.push_back(world_from_light * Eigen::Vector3d(0.5 * sx * size.x(), 0.5 * sy * size.y(), 0.0));
  }
  const model::PosedCamera& camera = snapshot.cameras[0];
  int checked = 0;
  double worst = 0.0;
  for (int y = 0; y < 60; y += 3) {
    for (int x = 0; x < 80; x += 3) {
      if (frame->part_ids.At<int32_t>(x, y) != 1) continue;
      const Eigen::Vector3d direction =
          camera.world_from_camera.RotateVector(*camera.spec.model.UnprojectToRay(Eigen::Vector2d(x, y)));
      const Eigen::Vector3d eye = camera.world_from_camera.translation();
      const Eigen::Vector3d point = eye + (-eye.z() / direction.z()) * direction;
      const double expected =
          albedo / kPi * PolygonIrradiance(polygon, point, Eigen::Vector3d::UnitZ(), light_radiance);
      const double rendered = frame->radiance.At<cv::Vec3f>(x, y)[1];
      worst = std::max(worst, std::abs(rendered - expected) / expected);
      EXPECT_NEAR(rendered, expected, 0.02 * expected) << "pixel " << x << "," << y << " point " << point.transpose()
                                                       << " triangle " << frame->part_ids.At<int32_t>(x, y);
      // The camera's value: exposure, gamma 2.2, 8 bits.
      const double encoded = std::clamp(std::pow(effects.exposure * rendered, 1.0 / 2.2) * 255.0, 0.0, 255.0);
      EXPECT_EQ(frame->image.At<cv::Vec3b>(x, y)[1], static_cast<int>(std::lround(encoded)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// A closed cube whose six walls (normals inward) all emit Le and reflect rho.
model::SceneSnapshot Furnace(float emission, float rho) {
  SnapshotBuilder b;
  const int wall = b.AddMaterial(Eigen::Vector3f::Constant(rho), Eigen::Vector3f::Constant(emission));
  const auto plane = Share(model::MakePlane(1.0, 1.0, 2, 2));
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  const double h = 0.5;
  const std::vector<Rigid3> walls = {
      Rigid3(Eigen::Quaterniond::Identity(), Vector3d(0, 0, -h)),
      Rigid3(Eigen::Quaterniond(AngleAxisd(kPi, Vector3d::UnitX())), Vector3d(0, 0, h)),
      Rigid3(Eigen::Quaterniond(AngleAxisd(kPi / 2, Vector3d::UnitY())), Vector3d(-h, 0, 0)),
      Rigid3(Eigen::Quaterniond(AngleAxisd(-kPi / 2, Vector3d::UnitY())), Vector3d(h, 0, 0)),
      Rigid3(Eigen::Quaterniond(AngleAxisd(-kPi / 2, Vector3d::UnitX())), Vector3d(0, -h, 0)),
      Rigid3(Eigen::Quaterniond(AngleAxisd(kPi / 2, Vector3d::UnitX())), Vector3d(0, h, 0)),
  };
  for (std::size_t i = 0; i < walls.size(); ++i) b.AddPart(plane, wall, walls[i], 1, static_cast<int>(i) + 1);
  b.AddCamera("cam", SimpleCamera(48, 36, 20.0), LookAt({0.1, -0.2, 0.05}, {0.3, 0.4, -0.3}));
  return b.Build();
}

TEST(Radiometry, FurnaceConvergesToEmissionOverOneMinusAlbedo) {
  const float emission = 0.1f, rho = 0.5f;
  const model::SceneSnapshot snapshot = Furnace(emission, rho);
  RenderOptions options;
  options.lighting.texel_size = 0.25;
  options.lighting.indirect_samples = 8;
  options.lighting.max_bounces = 24;
  options.lighting.roulette_after = 24;
  Renderer renderer(options);
  const Result<CameraFrame> frame = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(frame.ok()) << frame.error().message();
  const double expected = emission / (1.0 - rho);
  int seen = 0;
  for (int y = 0; y < 36; ++y) {
    for (int x = 0; x < 48; ++x) {
      ASSERT_GT(frame->part_ids.At<int32_t>(x, y), 0) << "the camera sees out of the box at " << x << "," << y;
      EXPECT_NEAR(frame->radiance.At<cv::Vec3f>(x, y)[0], expected, 0.01 * expected) << x << "," << y;
      ++seen;
    }
  }
  EXPECT_EQ(seen, 48 * 36);
  // Without interreflection the walls show only their emission: the cache carries the indirect part.
  options.lighting.indirect_samples = 0;
  renderer.SetOptions(options);
  const Result<CameraFrame> direct_only = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(direct_only.ok());
  EXPECT_NEAR(direct_only->radiance.At<cv::Vec3f>(24, 18)[0], emission, 1e-6);
}

TEST(Radiometry, TexturesAreDecodedFromSrgb) {
  EXPECT_NEAR(SrgbToLinear(0.0f), 0.0f, 1e-7f);
  EXPECT_NEAR(SrgbToLinear(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(SrgbToLinear(0.5f), 0.21404f, 1e-4f);
  EXPECT_NEAR(LinearToSrgb(SrgbToLinear(0.73f)), 0.73f, 1e-5f);
  // A white-albedo plane with a uniform texture under a point light: radiance = linear(texture) E / pi.
  SnapshotBuilder b;
  const int textured = b.AddMaterial(Eigen::Vector3f::Constant(1.0f));
  b.AddPart(Share(model::MakePlane(1.0, 1.0)), textured, Rigid3(), 1, 1);
  model::PosedLight sun;
  sun.light.kind = model::Light::Kind::kPoint;
  sun.light.intensity = Eigen::Vector3f::Constant(4.0f);
  sun.world_from_light = Rigid3::Translation({0.0, 0.0, 2.0});
  model::SceneSnapshot snapshot = b.Build();
  snapshot.lights.push_back(sun);
  auto materials = std::make_shared<std::vector<model::Material>>(*snapshot.materials);
  (*materials)[0].texture = 0;
  snapshot.materials = materials;
  model::Texture texture;
  texture.name = "grey128";
  texture.image = Image(4, 4, PixelFormat::kRgb8);
  texture.image.mat().setTo(cv::Scalar(128, 64, 200));
  snapshot.textures = std::make_shared<const std::vector<model::Texture>>(std::vector<model::Texture>{texture});
  model::PosedCamera camera;
  camera.spec.name = "cam";
  camera.spec.model = SimpleCamera(9, 9, 30.0);
  camera.world_from_camera = LookAt({0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, Eigen::Vector3d::UnitY());
  RenderOptions options;
  options.lighting.indirect_samples = 0;
  options.lighting.direct_samples = 1;
  options.lighting.texel_size = 0.01;
  Renderer renderer(options);
  const Result<CameraFrame> frame = renderer.RenderCamera(snapshot, camera);
  ASSERT_TRUE(frame.ok()) << frame.error().message();
  const double e = 4.0 / 4.0;  // I / d^2 at the centre, normal incidence
  const cv::Vec3f l = frame->radiance.At<cv::Vec3f>(4, 4);
  EXPECT_NEAR(l[0], SrgbToLinear(128 / 255.0f) * e / kPi, 1e-3);
  EXPECT_NEAR(l[1], SrgbToLinear(64 / 255.0f) * e / kPi, 1e-3);
  EXPECT_NEAR(l[2], SrgbToLinear(200 / 255.0f) * e / kPi, 1e-3);
}

// A 6 m floor with two boxes under a square area light of side `lamp`; the first box moves by `shift`
// along x.
model::SceneSnapshot TwoBoxes(double shift, uint64_t key, double lamp = 0.5) {
  SnapshotBuilder b;
  const int grey = b.AddMaterial(Eigen::Vector3f::Constant(0.6f));
  const int red = b.AddMaterial(Eigen::Vector3f(0.7f, 0.2f, 0.1f));
  b.AddPart(Share(model::MakePlane(6.0, 6.0)), grey, Rigid3(), 1, 1, "floor");
  b.AddPart(Share(model::MakeBox(Eigen::Vector3d(0.3, 0.3, 0.3))), red, Rigid3::Translation({-1.5 + shift, 0.0, 0.15}),
            2, 2, "moving box");
  b.AddPart(Share(model::MakeBox(Eigen::Vector3d(0.3, 0.3, 0.3))), grey, Rigid3::Translation({2.2, 2.2, 0.15}), 3, 3,
            "still box");
  b.AddAreaLight(Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())), {-1.0, 0.3, 2.0}),
                 {lamp, lamp}, Eigen::Vector3f::Constant(30.0f));
  return b.Build(key);
}

TEST(LightingCacheUpdate, AnIncrementalUpdateEqualsAFullRebuildWithinNoise) {
  LightingOptions options;
  options.texel_size = 0.2;
  options.direct_samples = 4;
  options.indirect_samples = 6;
  options.max_bounces = 3;
  options.threads = 2;
  const model::SceneSnapshot before = TwoBoxes(0.0, 1);
  model::SceneSnapshot after = before;  // the same meshes and materials; only the box's pose changes
  after.parts[1].world_from_part = TwoBoxes(0.4, 2).parts[1].world_from_part;
  after.lighting_key = 2;
  const LinearTextures textures;

  EmbreeScene scene;
  scene.Update(before);
  LightingCache incremental;
  ASSERT_TRUE(incremental.Update(before, scene, textures, options));
  scene.Update(after);
  ASSERT_TRUE(incremental.Update(after, scene, textures, options));
  EXPECT_EQ(incremental.incremental_updates(), 1);

  EmbreeScene fresh_scene;
  fresh_scene.Update(after);
  LightingCache full;
  ASSERT_TRUE(full.Update(after, fresh_scene, textures, options));
  EXPECT_EQ(full.incremental_updates(), 0);
  ASSERT_EQ(incremental.texel_count(), full.texel_count());
  // The far parts of the floor and the far box are out of reach of the move.
  EXPECT_LT(incremental.last_update_texels(), full.texel_count() * 2 / 3);
  EXPECT_GT(incremental.last_update_texels(), incremental.part_texel_count(1));

  // The moved box's texels, the old and new shadows and the floor around the box are recomputed exactly;
  // elsewhere only light over several bounces via the box can differ.
  int exact = 0, compared = 0;
  double worst = 0.0, sum_difference = 0.0, sum_value = 0.0;
  for (int p = 0; p < 3; ++p) {
    ASSERT_EQ(incremental.part_texel_count(p), full.part_texel_count(p));
    for (int k = 0; k < full.part_texel_count(p); ++k) {
      const Eigen::Vector3f a = incremental.TexelIrradiance(p, k), b = full.TexelIrradiance(p, k);
      exact += a == b ? 1 : 0;
      ++compared;
      const double difference = (a - b).norm();
      worst = std::max(worst, difference / (b.norm() + 1.0));
      sum_difference += difference;
      sum_value += b.norm();
    }
  }
  // A kept texel may differ where one of its few paths reached the box: within the sampling noise of
  // a 6-path estimate, and rarely.
  EXPECT_GE(exact, incremental.last_update_texels());
  EXPECT_GE(exact, compared * 98 / 100);
  EXPECT_LT(worst, 0.25) << "a texel kept an irradiance that a rebuild changes";
  EXPECT_LT(sum_difference / sum_value, 0.002);
  // Without the incremental update the old shadow would stay: the box's move changes the floor a lot.
  LightingCache stale;
  EmbreeScene before_scene;
  before_scene.Update(before);
  ASSERT_TRUE(stale.Update(before, before_scene, textures, options));
  double stale_worst = 0.0;
  for (int k = 0; k < full.part_texel_count(0); ++k) {
    const Eigen::Vector3f a = stale.TexelIrradiance(0, k), b = full.TexelIrradiance(0, k);
    stale_worst = std::max(stale_worst, static_cast<double>((a - b).norm() / (b.norm() + 1.0)));
  }
  EXPECT_GT(stale_worst, 1.0);
  std::printf(
      "incremental update: %lld of %lld texels recomputed, %d of %d equal to a rebuild, worst %.4f, mean %.5f "
      "(without the update: worst %.3f)\n",
      static_cast<long long>(incremental.last_update_texels()), static_cast<long long>(full.texel_count()), exact,
      compared, worst, sum_difference / sum_value, stale_worst);
}

TEST(LightingCacheUpdate, WithDirectLightOnlyAnIncrementalUpdateIsExact) {
  // No indirect light and no view test: only shadow rays decide, and the conservative shadow test must
  // find every texel whose shadow rays the move can change.
  LightingOptions options;
  options.texel_size = 0.1;
  options.direct_samples = 9;
  options.indirect_samples = 0;
  options.update_view_fraction = 1e9;
  options.threads = 2;
  // A large lamp: wide penumbrae, so the test sees shadow rays to the lamp's edges.
  const model::SceneSnapshot before = TwoBoxes(0.0, 1, 1.6);
  model::SceneSnapshot after = before;
  after.parts[1].world_from_part = TwoBoxes(0.4, 2, 1.6).parts[1].world_from_part;
  after.lighting_key = 2;
  const LinearTextures textures;
  EmbreeScene scene;
  scene.Update(before);
  LightingCache incremental;
  ASSERT_TRUE(incremental.Update(before, scene, textures, options));
  scene.Update(after);
  ASSERT_TRUE(incremental.Update(after, scene, textures, options));
  EXPECT_EQ(incremental.incremental_updates(), 1);
  EmbreeScene fresh_scene;
  fresh_scene.Update(after);
  LightingCache full;
  ASSERT_TRUE(full.Update(after, fresh_scene, textures, options));
  EXPECT_LT(incremental.last_update_texels(), full.texel_count() / 5);
  int differing = 0;
  for (int p = 0; p < 3; ++p) {
    ASSERT_EQ(incremental.part_texel_count(p), full.part_texel_count(p));
    for (int k = 0; k < full.part_texel_count(p); ++k) {
      differing += incremental.TexelIrradiance(p, k) == full.TexelIrradiance(p, k) ? 0 : 1;
    }
  }
  EXPECT_EQ(differing, 0);
}

TEST(LightingCacheUpdate, ChangedLightsOrOptionsRebuildEverything) {
  LightingOptions options;
  options.texel_size = 0.3;
  options.direct_samples = 1;
  options.indirect_samples = 0;
  const model::SceneSnapshot before = TwoBoxes(0.0, 1);
  model::SceneSnapshot lamp_off = before;
  lamp_off.lights[0].light.on = false;
  lamp_off.lighting_key = 2;
  const LinearTextures textures;
  EmbreeScene scene;
  scene.Update(before);
  LightingCache cache;
  ASSERT_TRUE(cache.Update(before, scene, textures, options));
  ASSERT_TRUE(cache.Update(lamp_off, scene, textures, options));
  EXPECT_EQ(cache.incremental_updates(), 0);
  EXPECT_EQ(cache.last_update_texels(), cache.texel_count());
  // A move with incremental updates turned off is a full build too.
  model::SceneSnapshot moved = lamp_off;
  moved.parts[1].world_from_part = TwoBoxes(0.4, 3).parts[1].world_from_part;
  moved.lighting_key = 3;
  options.incremental_updates = false;
  scene.Update(moved);
  ASSERT_TRUE(cache.Update(moved, scene, textures, options));
  EXPECT_EQ(cache.incremental_updates(), 0);
  EXPECT_EQ(cache.last_update_texels(), cache.texel_count());
}

TEST(LightingOptions, ValidateNamesTheField) {
  LightingOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.texel_size = 0.0;
  const Status status = options.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().message(), "LightingOptions.texel_size = 0 must be positive");
  LightingOptions fraction;
  fraction.update_view_fraction = -0.5;
  const Status negative = fraction.Validate();
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().message(), "LightingOptions.update_view_fraction = -0.5 must be >= 0");
}

}  // namespace
}  // namespace presight::sim
