// `presight sim` end to end: the scene list, a rendered stereo pair with its ground truth files, the
// laser stripe with true points, and errors that name their cause.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "presight/image/image_io.h"
#include "presight/testing/testing.h"
#include "run_command.h"

namespace presight::testing {
namespace {

// Fast settings: coarse light maps, direct light only.
const std::string kFast = " --texel-size 0.25 --indirect-samples 0";

TEST(SimCli, ScenesListsTheBuiltInScenes) {
  const CommandOutput r = RunPresight("sim scenes");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("workcell"), std::string::npos) << r.out;
}

TEST(SimCli, RenderWritesImagesDepthIdsAndTruth) {
  const std::string dir = TempDir() + "/out";
  const CommandOutput r =
      RunPresight("sim render --scene workcell --time 2.0 --camera both --seed 3 --out " + dir + kFast);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (const char* camera : {"left", "right"}) {
    const std::string prefix = dir + "/" + camera;
    const Result<Image> image = ReadImage(prefix + ".png");
    ASSERT_TRUE(image.ok()) << image.error().message();
    EXPECT_EQ(image->format(), PixelFormat::kRgb8);
    const Result<Image> depth = ReadDepthMillimetres(prefix + "_depth_mm.png");
    ASSERT_TRUE(depth.ok()) << depth.error().message();
    EXPECT_EQ(depth->width(), image->width());
    // The work cell is closed: nearly every pixel has a depth between 0.1 m and 10 m.
    int measured = 0;
    for (int y = 0; y < depth->height(); y += 8) {
      for (int x = 0; x < depth->width(); x += 8) {
        const int mm = depth->At<uint16_t>(x, y);
        if (mm > 100 && mm < 10000) ++measured;
      }
    }
    EXPECT_GT(measured, depth->width() * depth->height() / 64 * 9 / 10);
    EXPECT_TRUE(ReadDepthMillimetres(prefix + "_part_ids.png").ok());
    EXPECT_TRUE(ReadDepthMillimetres(prefix + "_object_ids.png").ok());
  }
  std::ifstream in(dir + "/truth.json");
  ASSERT_TRUE(in.good());
  const auto truth = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(truth["time"].get<double>(), 2.0);
  ASSERT_EQ(truth["cameras"].size(), 2u);
  const auto& left = truth["cameras"][0];
  EXPECT_EQ(left["name"], "left");
  EXPECT_EQ(left["width"].get<int>(), 640);
  EXPECT_EQ(left["distortion"].size(), 8u);
  EXPECT_EQ(left["world_from_camera"].size(), 16u);
  EXPECT_GT(truth["objects"].size(), 5u);
  EXPECT_GT(truth["parts"].size(), 10u);
}

TEST(SimCli, StripeWritesImagesAndTruePoints) {
  const std::string dir = TempDir() + "/stripe";
  const CommandOutput r = RunPresight("sim stripe --scene workcell --laser-pan 5 --out " + dir + kFast);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const Result<Image> image = ReadImage(dir + "/stripe_left.png");
  ASSERT_TRUE(image.ok()) << image.error().message();
  EXPECT_EQ(image->format(), PixelFormat::kGrey8);
  std::ifstream points(dir + "/stripe_left_points.txt");
  ASSERT_TRUE(points.good());
  std::string line;
  int count = 0;
  while (std::getline(points, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double row, column, x, y, z;
    int part;
    ASSERT_TRUE(fields >> row >> column >> x >> y >> z >> part) << line;
    EXPECT_GT(part, 0);
    ++count;
  }
  EXPECT_GT(count, 50);
  EXPECT_TRUE(std::filesystem::exists(dir + "/stripe.json"));
}

TEST(SimCli, BadInputIsAnErrorThatNamesIt) {
  const std::string dir = TempDir();
  CommandOutput r = RunPresight("sim render --scene nowhere --out " + dir + "/a");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("presight: error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nowhere"), std::string::npos) << r.err;

  const std::string bad_scene = dir + "/bad.yaml";
  {
    std::ofstream out(bad_scene);
    out << "name: broken\nobjects: [\n";
  }
  r = RunPresight("sim render --scene " + bad_scene + " --out " + dir + "/b");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("bad.yaml"), std::string::npos) << r.err;

  r = RunPresight("sim render --scene workcell --camera middle --out " + dir + "/c");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("no camera 'middle'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("left"), std::string::npos) << r.err;

  {
    std::ofstream blocker(dir + "/file");
    blocker << "not a folder\n";
  }
  r = RunPresight("sim render --scene workcell --out " + dir + "/file/sub" + kFast);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("output folder"), std::string::npos) << r.err;

  r = RunPresight("sim render --scene workcell --time soon --out " + dir + "/d");
  EXPECT_EQ(r.exit_status, 2);
  r = RunPresight("sim stripe --scene workcell");  // --out is required
  EXPECT_EQ(r.exit_status, 2);
}

}  // namespace
}  // namespace presight::testing
