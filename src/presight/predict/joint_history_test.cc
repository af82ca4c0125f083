#include "presight/predict/joint_history.h"

#include <gtest/gtest.h>

#include <cmath>

#include "presight/testing/testing.h"

namespace presight::predict {
namespace {

robot::JointVector Q(double v) {
  return robot::JointVector::Constant(v);
}

TEST(JointHistoryTest, InterpolatesBetweenSamplesAndHoldsTheEnds) {
  JointHistory history;
  EXPECT_FALSE(history.At(0.0).has_value());
  ASSERT_TRUE(history.Add(1.0, Q(0.0)).ok());
  ASSERT_TRUE(history.Add(2.0, Q(1.0)).ok());
  ASSERT_TRUE(history.Add(4.0, Q(3.0)).ok());
  EXPECT_MATRIX_NEAR(*history.At(0.0), Q(0.0), 0.0);
  EXPECT_MATRIX_NEAR(*history.At(1.5), Q(0.5), 1e-15);
  EXPECT_MATRIX_NEAR(*history.At(3.0), Q(2.0), 1e-15);
  EXPECT_MATRIX_NEAR(*history.At(9.0), Q(3.0), 0.0);
  EXPECT_MATRIX_NEAR(history.VelocityAt(1.5), Q(1.0), 1e-15);
  EXPECT_MATRIX_NEAR(history.VelocityAt(9.0), Q(0.0), 0.0);
}

TEST(JointHistoryTest, RefusesOlderAndNonFiniteSamplesAndReplacesEqualTimes) {
  JointHistory history;
  ASSERT_TRUE(history.Add(1.0, Q(0.0)).ok());
  const Status older = history.Add(0.5, Q(1.0));
  ASSERT_FALSE(older.ok());
  EXPECT_NE(older.error().message().find("older than the last one at 1 s"), std::string::npos);
  EXPECT_FALSE(history.Add(2.0, Q(NAN)).ok());
  ASSERT_TRUE(history.Add(1.0, Q(2.0)).ok());
  EXPECT_EQ(history.size(), 1u);
  EXPECT_MATRIX_NEAR(*history.At(1.0), Q(2.0), 0.0);
}

TEST(JointHistoryTest, DropBeforeKeepsTheValueAtTheCutOff) {
  JointHistory history;
  for (int i = 0; i <= 10; ++i) ASSERT_TRUE(history.Add(i, Q(i)).ok());
  history.DropBefore(5.5);
  EXPECT_EQ(history.size(), 6u);  // 5 .. 10
  EXPECT_MATRIX_NEAR(*history.At(5.5), Q(5.5), 1e-15);
  EXPECT_EQ(history.first_time(), 5.0);
  EXPECT_EQ(history.last_time(), 10.0);
}

}  // namespace
}  // namespace presight::predict
