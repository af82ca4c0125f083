#include "presight/photometry/irradiance_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numbers>

#include "presight/model/mesh.h"

namespace presight::photometry {
namespace {

model::PosedLight Lamp(model::Light::Kind kind, const Eigen::Vector3d& at, const Eigen::Vector3f& power) {
  model::PosedLight posed;
  posed.light.kind = kind;
  posed.light.intensity = power;
  posed.light.radiance = power;
  posed.light.size = Eigen::Vector2d(0.5, 0.2);
  // Emitting downwards (-z of the world): the lamp's +z turned over.
  posed.world_from_light =
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())), at);
  return posed;
}

TEST(IrradianceModel, PointLampFallsOffWithTheSquareOfDistanceAndTheCosine) {
  model::SceneSnapshot snapshot;
  snapshot.lights.push_back(Lamp(model::Light::Kind::kPoint, Eigen::Vector3d(0, 0, 2), Eigen::Vector3f(8, 4, 2)));
  const IrradianceModel m = IrradianceModel::FromSnapshot(snapshot);
  ASSERT_EQ(m.lamps().size(), 1u);
  EXPECT_TRUE(m.ambient().isZero());  // no surfaces, no reflected light
  const Eigen::Vector3f facing = m.Irradiance(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(facing.x(), 8.0 / 4.0, 1e-5);
  EXPECT_NEAR(facing.z(), 2.0 / 4.0, 1e-5);
  const Eigen::Vector3d tilted(std::sin(std::numbers::pi / 3), 0.0, std::cos(std::numbers::pi / 3));
  EXPECT_NEAR(m.Irradiance(Eigen::Vector3d::Zero(), tilted).x(), 1.0, 1e-5);
  EXPECT_NEAR(m.Irradiance(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitZ()).x(), 8.0, 1e-5);
  EXPECT_EQ(m.Irradiance(Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ()).x(), 0.0f);  // faces away
}

TEST(IrradianceModel, SpotConeAreaLampAndLampsThatAreOff) {
  model::SceneSnapshot snapshot;
  model::PosedLight spot = Lamp(model::Light::Kind::kSpot, Eigen::Vector3d(0, 0, 1), Eigen::Vector3f(1, 1, 1));
  spot.light.spot_inner = 0.2;
  spot.light.spot_outer = 0.4;
  snapshot.lights.push_back(spot);
  model::PosedLight off = Lamp(model::Light::Kind::kPoint, Eigen::Vector3d(0, 0, 1), Eigen::Vector3f(100, 100, 100));
  off.light.on = false;
  snapshot.lights.push_back(off);
  const IrradianceModel m = IrradianceModel::FromSnapshot(snapshot);
  ASSERT_EQ(m.lamps().size(), 1u);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(m.Irradiance(Eigen::Vector3d::Zero(), up).x(), 1.0, 1e-5);        // on the axis
  EXPECT_EQ(m.Irradiance(Eigen::Vector3d(std::tan(0.5), 0, 0), up).x(), 0.0f);  // outside the cone
  const double half = 0.3;                                                      // half-way: smoothstep 1/2
  const Eigen::Vector3d at(std::tan(half), 0, 0);
  const double d2 = 1.0 + std::tan(half) * std::tan(half);
  EXPECT_NEAR(m.Irradiance(at, up).x(), 0.5 * std::cos(half) / d2, 1e-4);

  model::SceneSnapshot area_scene;
  area_scene.lights.push_back(Lamp(model::Light::Kind::kArea, Eigen::Vector3d(0, 0, 2), Eigen::Vector3f(10, 10, 10)));
  const IrradianceModel area = IrradianceModel::FromSnapshot(area_scene);
  EXPECT_NEAR(area.Irradiance(Eigen::Vector3d::Zero(), up).x(), 10.0 * 0.1 / 4.0, 1e-5);
  // Off the lamp's axis, both cosines apply.
  const Eigen::Vector3d aside(2, 0, 0);
  const double c = std::cos(std::numbers::pi / 4);
  EXPECT_NEAR(area.Irradiance(aside, up).x(), 10.0 * 0.1 * c * c / 8.0, 1e-5);
}

TEST(IrradianceModel, AmbientIsTheRadiosityTermOfTheMeanDirectLight) {
  model::SceneSnapshot snapshot;
  snapshot.lights.push_back(Lamp(model::Light::Kind::kPoint, Eigen::Vector3d(0, 0, 1), Eigen::Vector3f(4, 4, 4)));
  auto materials = std::make_shared<std::vector<model::Material>>(1);
  (*materials)[0].albedo = Eigen::Vector3f(0.5f, 0.25f, 0.0f);
  snapshot.materials = materials;
  model::PosedPart floor;
  floor.mesh = std::make_shared<const model::TriangleMesh>(model::MakePlane(2.0, 2.0));
  floor.material = 0;
  snapshot.parts.push_back(floor);
  const IrradianceModel m = IrradianceModel::FromSnapshot(snapshot);
  // The mean direct light over the plane's two triangles (equal areas), at their centroids.
  const model::TriangleMesh& mesh = *floor.mesh;
  double mean = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d centroid =
        (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]).cast<double>() / 3.0;
    mean += 0.5 * m.Direct(centroid, Eigen::Vector3d::UnitZ()).x();
  }
  EXPECT_GT(mean, 0.0);
  EXPECT_NEAR(m.ambient().x(), mean * 0.5 / 0.5, 1e-4);    // rho 0.5: rho / (1 - rho) = 1
  EXPECT_NEAR(m.ambient().y(), mean * 0.25 / 0.75, 1e-4);  // rho 0.25: 1/3
  EXPECT_EQ(m.ambient().z(), 0.0f);
  EXPECT_NEAR(m.Irradiance(Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ()).x(), m.ambient().x(), 1e-6);
}

TEST(IrradianceModel, KeepsTheBrightestLamps) {
  model::SceneSnapshot snapshot;
  for (int k = 0; k < IrradianceModel::kMaxLamps + 3; ++k) {
    snapshot.lights.push_back(
        Lamp(model::Light::Kind::kPoint, Eigen::Vector3d(k, 0, 2), Eigen::Vector3f::Constant(1.0f + k)));
  }
  const IrradianceModel m = IrradianceModel::FromSnapshot(snapshot);
  ASSERT_EQ(static_cast<int>(m.lamps().size()), IrradianceModel::kMaxLamps);
  for (const ModelLamp& lamp : m.lamps()) EXPECT_GE(lamp.power.x(), 4.0f);
}

}  // namespace
}  // namespace presight::photometry
