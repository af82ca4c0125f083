#include "presight/eval/session_script.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "presight/geometry/rotation.h"
#include "presight/model/workcell.h"

namespace presight::eval {
namespace {

// The operator's eye, which the truth is rendered from, must never be inside a solid of the scene
// (the camera's own body, its lens, the pan-tilt plate below it): the simulator then sees the inside
// of a closed part, a black frame. Checked against every part's bounding box in the part's frame, with
// the sensor head at both ends of its pan sweep and in the middle, over two periods of every motion.
TEST(HeadOffset, TheEyeStaysOutsideEverySolidOfTheWorkCell) {
  auto scene = model::LoadBuiltinScene("workcell");
  ASSERT_TRUE(scene.ok()) << scene.error().message();
  model::SceneState state = scene->InitialState();
  const double pan0 = state.variables.at("head.pan");
  int checked = 0;
  for (const double pan : {pan0 - DegToRad(4.0), pan0, pan0 + DegToRad(4.0)}) {
    state.variables["head.pan"] = pan;
    auto snapshot = scene->Snapshot(state);
    ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
    const model::PosedCamera* left = snapshot->FindCamera("left");
    ASSERT_NE(left, nullptr);
    for (double t = 0.0; t <= 40.0; t += 0.05) {
      const Eigen::Vector3d eye = (left->world_from_camera * HeadOffset(t, 1.0)).translation();
      for (const model::PosedPart& part : snapshot->parts) {
        const Eigen::Vector3d in_part = part.world_from_part.Inverse() * eye;
        ASSERT_FALSE(part.mesh->Bounds().contains(in_part))
            << "t = " << t << " s, pan " << pan << ": the eye is inside " << part.name;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * 801);
}

TEST(HeadOffset, ScaleZeroKeepsTheEyeOnTheCamera) {
  for (const double t : {0.0, 1.3, 7.7}) {
    const Rigid3 still = HeadOffset(t, 0.0);  // scale 0: on the camera itself
    EXPECT_LT(still.translation().norm(), 1e-12);
    EXPECT_LT(still.rotation().angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
  }
  // And it moves when it is not still.
  EXPECT_GT(HeadOffset(1.3, 1.0).translation().norm(), 0.01);
}

TEST(HeadPan, TheSurveySweepsWideFirstThenTheTaskSweepFollowsFromItsEnd) {
  const double pan0 = 0.3, survey = 3.0;
  double lo = pan0, hi = pan0;
  for (double t = 0.0; t < survey; t += 0.01) {
    lo = std::min(lo, HeadPan(pan0, t, survey));
    hi = std::max(hi, HeadPan(pan0, t, survey));
  }
  EXPECT_NEAR(hi - pan0, DegToRad(kSurveyPanDegrees), 1e-4);
  EXPECT_NEAR(pan0 - lo, DegToRad(kSurveyPanDegrees), 1e-4);
  // Continuous at the end of the survey, and the task's sweep is the one without a survey, shifted.
  EXPECT_NEAR(HeadPan(pan0, survey - 1e-9, survey), pan0, 1e-6);
  for (const double t : {0.0, 1.0, 4.5, 9.0}) {
    EXPECT_NEAR(HeadPan(pan0, survey + t, survey), HeadPan(pan0, t, 0.0), 1e-12) << t;
  }
  // The task sweep stays inside what the survey showed.
  for (double t = 0.0; t < 24.0; t += 0.05) {
    EXPECT_LE(std::abs(HeadPan(pan0, t, 0.0) - pan0), DegToRad(kSurveyPanDegrees) - DegToRad(5.0));
  }
}

TEST(SessionPreroll, TheTaskStartsAfterTheSurveysImagesHaveComeBack) {
  EXPECT_DOUBLE_EQ(SessionPreroll(1.0, 10.0, 3.0) - SessionPreroll(1.0, 10.0, 0.0), 3.0);
  // An image taken at the end of the survey is back (round trip) before the task starts.
  EXPECT_GT(SessionPreroll(2.0, 10.0, 3.0), 3.0 + 2.0);
}

}  // namespace
}  // namespace presight::eval
