// `presight calibrate dlt` and `presight calibrate laser` as a user meets them: a text file in, the
// calibration out, and errors that name the file and line.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "presight/testing/testing.h"

#include "run_command.h"

namespace presight::testing {
namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Correspondences of the camera K = [1200 0 320; 0 1190 240; 0 0 1] at the world origin looking along +z,
// points in a box 2-3 m away: "X Y Z u v" lines, with a comment and a blank line.
std::string DltPoints(int count) {
  std::string text = "# X Y Z u v\n\n";
  std::mt19937_64 rng(kTestSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const double z = 2.5 + 0.5 * unit(rng);
    const double x = 0.25 * z * unit(rng), y = 0.19 * z * unit(rng);
    const double u = 1200.0 * x / z + 320.0, v = 1190.0 * y / z + 240.0;
    char line[200];
    std::snprintf(line, sizeof line, "%.12f %.12f %.12f %.9f %.9f  # point %d\n", x, y, z, u, v, i);
    text += line;
  }
  return text;
}

TEST(CalibrateGeometryCli, DltRecoversTheCamera) {
  const std::string path = WriteFile("points.txt", DltPoints(20));
  const CommandOutput r = RunPresight("calibrate dlt --points '" + path + "' --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  EXPECT_NEAR(out["K"][0][0].get<double>(), 1200.0, 1e-4);
  EXPECT_NEAR(out["K"][1][1].get<double>(), 1190.0, 1e-4);
  EXPECT_NEAR(out["K"][0][2].get<double>(), 320.0, 1e-4);
  EXPECT_NEAR(out["K"][1][2].get<double>(), 240.0, 1e-4);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out["t"][i].get<double>(), 0.0, 1e-6);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(out["R"][i][j].get<double>(), i == j ? 1.0 : 0.0, 1e-7);
  }
  EXPECT_LT(out["rms_px"].get<double>(), 1e-5);
  ASSERT_EQ(out["residuals_px"].size(), 20u);
  EXPECT_EQ(out["lines"][0].get<int>(), 3);  // after the comment and the blank line
  ASSERT_EQ(out["projection"].size(), 3u);
  ASSERT_EQ(out["projection"][0].size(), 4u);

  const CommandOutput text = RunPresight("calibrate dlt --points '" + path + "'");
  ASSERT_EQ(text.exit_status, 0) << text.err;
  EXPECT_NE(text.out.find("DLT from 20 correspondences"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("line   22"), std::string::npos) << text.out;
}

TEST(CalibrateGeometryCli, DltErrorsNameTheFileAndLine) {
  const CommandOutput missing = RunPresight("calibrate dlt --points /nonexistent/points.txt");
  EXPECT_EQ(missing.exit_status, 1);
  EXPECT_NE(missing.err.find("cannot open points file '/nonexistent/points.txt'"), std::string::npos) << missing.err;

  const std::string bad = WriteFile("bad.txt", "1 2 3 4 5\n# fine\n1 2 3 4\n");
  const CommandOutput short_line = RunPresight("calibrate dlt --points '" + bad + "'");
  EXPECT_EQ(short_line.exit_status, 1);
  EXPECT_NE(short_line.err.find(bad + ":3: expected 5 numbers (X Y Z u v), got 4"), std::string::npos)
      << short_line.err;

  const std::string word = WriteFile("word.txt", "1 2 3 4 5\n1 2 x 4 5\n");
  const CommandOutput not_number = RunPresight("calibrate dlt --points '" + word + "'");
  EXPECT_EQ(not_number.exit_status, 1);
  EXPECT_NE(not_number.err.find(word + ":2: 'x' is not a finite number"), std::string::npos) << not_number.err;

  const std::string few = WriteFile("few.txt", DltPoints(5));
  const CommandOutput too_few = RunPresight("calibrate dlt --points '" + few + "'");
  EXPECT_EQ(too_few.exit_status, 1);
  EXPECT_NE(too_few.err.find("at least 6 correspondences"), std::string::npos) << too_few.err;

  std::string planar_text;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double x = 0.1 * i, y = 0.1 * j, z = 2.0;
      planar_text += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + " " +
                     std::to_string(1200 * x / z + 320) + " " + std::to_string(1200 * y / z + 240) + "\n";
    }
  }
  const std::string planar = WriteFile("planar.txt", planar_text);
  const CommandOutput degenerate = RunPresight("calibrate dlt --points '" + planar + "'");
  EXPECT_EQ(degenerate.exit_status, 1);
  EXPECT_NE(degenerate.err.find("coplanar"), std::string::npos) << degenerate.err;

  const CommandOutput usage = RunPresight("calibrate dlt");
  EXPECT_EQ(usage.exit_status, 2);
}

TEST(CalibrateGeometryCli, LaserFitsThePlaneAndNamesOutliers) {
  // Points on 0.6 x + 0.8 z - 1.2 = 0 and two mismatches (lines 42 and 43 after the header).
  std::string text = "# X Y Z\n";
  std::mt19937_64 rng(kTestSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 40; ++i) {
    const double x = 0.3 * unit(rng), y = 0.3 * unit(rng);
    const double z = (1.2 - 0.6 * x) / 0.8;
    text += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
  }
  text += "0.1 0.1 2.5\n-0.2 0.05 0.4\n";
  const std::string path = WriteFile("stripe.txt", text);
  const CommandOutput r = RunPresight("calibrate laser --points '" + path + "' --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  Eigen::Vector4d p;
  for (int i = 0; i < 4; ++i) p(i) = out["plane"][i].get<double>();
  if (p(3) > 0) p = -p;
  EXPECT_NEAR(p(0), 0.6, 1e-5);
  EXPECT_NEAR(p(1), 0.0, 1e-5);
  EXPECT_NEAR(p(2), 0.8, 1e-5);
  EXPECT_NEAR(p(3), -1.2, 1e-5);
  EXPECT_EQ(out["num_points"].get<int>(), 42);
  EXPECT_EQ(out["num_inliers"].get<int>(), 40);
  EXPECT_EQ(out["outlier_lines"], nlohmann::json::parse("[42, 43]"));
  EXPECT_LT(out["rms_m"].get<double>(), 1e-5);

  const std::string line_path = WriteFile("line.txt", "0 0 1\n0.1 0 1\n0.2 0 1\n0.3 0 1\n");
  const CommandOutput collinear = RunPresight("calibrate laser --points '" + line_path + "'");
  EXPECT_EQ(collinear.exit_status, 1);
  EXPECT_NE(collinear.err.find("collinear"), std::string::npos) << collinear.err;

  const std::string bad = WriteFile("bad3.txt", "0 0 1\n0 0\n");
  const CommandOutput bad_line = RunPresight("calibrate laser --points '" + bad + "'");
  EXPECT_EQ(bad_line.exit_status, 1);
  EXPECT_NE(bad_line.err.find(bad + ":2: expected 3 numbers (X Y Z), got 2"), std::string::npos) << bad_line.err;
}

TEST(CalibrateGeometryCli, LaserFromTargetObservations) {
  // The laser plane cos(10 deg) x - sin(10 deg) z + 0.15 cos(10 deg) = 0 seen on targets z = 1.0, 1.2, 1.5 m
  // by the ideal camera fx = fy = 1200, cx = 319.5, cy = 239.5.
  const double nx = std::cos(10.0 * M_PI / 180.0), nz = -std::sin(10.0 * M_PI / 180.0), d = 0.15 * nx;
  std::string text = "# target poses and their stripe pixels\n";
  for (const double z : {1.0, 1.2, 1.5}) {
    text += "plane 0 0 1 " + std::to_string(-z) + "\n";
    const double x = -(nz * z + d) / nx;
    for (double y = -0.2; y <= 0.2; y += 0.02) {
      char line[100];
      std::snprintf(line, sizeof line, "%.9f %.9f\n", 1200.0 * x / z + 319.5, 1200.0 * y / z + 239.5);
      text += line;
    }
  }
  const std::string path = WriteFile("observations.txt", text);
  const std::string intrinsics = " --intrinsics '1200 1200 319.5 239.5'";
  const CommandOutput r = RunPresight("calibrate laser --observations '" + path + "'" + intrinsics + " --json");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  Eigen::Vector4d p;
  for (int i = 0; i < 4; ++i) p(i) = out["plane"][i].get<double>();
  if (p(0) < 0) p = -p;
  EXPECT_NEAR(p(0), nx, 1e-7);
  EXPECT_NEAR(p(1), 0.0, 1e-7);
  EXPECT_NEAR(p(2), nz, 1e-7);
  EXPECT_NEAR(p(3), d, 1e-7);
  EXPECT_EQ(out["num_poses"].get<int>(), 3);
  EXPECT_EQ(out["num_points"].get<int>(), 63);

  // One pose only: the light plane is not determined, and the message says what to add.
  const std::string one = WriteFile("one.txt", text.substr(0, text.find("plane 0 0 1 -1.2")));
  const CommandOutput single = RunPresight("calibrate laser --observations '" + one + "'" + intrinsics);
  EXPECT_EQ(single.exit_status, 1);
  EXPECT_NE(single.err.find("only one pose"), std::string::npos) << single.err;
  EXPECT_NE(single.err.find("another distance or tilt"), std::string::npos) << single.err;

  const std::string orphan = WriteFile("orphan.txt", "# no plane yet\n100 200\n");
  const CommandOutput no_plane = RunPresight("calibrate laser --observations '" + orphan + "'" + intrinsics);
  EXPECT_EQ(no_plane.exit_status, 1);
  EXPECT_NE(no_plane.err.find(orphan + ":2: a stripe pixel before the first 'plane a b c d' line"), std::string::npos)
      << no_plane.err;

  const CommandOutput no_intrinsics = RunPresight("calibrate laser --observations '" + path + "'");
  EXPECT_EQ(no_intrinsics.exit_status, 2);
  const CommandOutput bad_intrinsics =
      RunPresight("calibrate laser --observations '" + path + "' --intrinsics '1 2 3'");
  EXPECT_EQ(bad_intrinsics.exit_status, 1);
  EXPECT_NE(bad_intrinsics.err.find("--intrinsics"), std::string::npos) << bad_intrinsics.err;
}

}  // namespace
}  // namespace presight::testing
