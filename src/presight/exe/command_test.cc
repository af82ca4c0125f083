#include "presight/exe/command.h"

#include <gtest/gtest.h>

namespace presight::exe {
namespace {

TEST(ParseNumberList, AcceptsSpacesCommasAndBrackets) {
  EXPECT_EQ(*ParseNumberList("1 2.5 -3", "--q"), (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(*ParseNumberList("[1, 2, 3e-1]", "--q", 3), (std::vector<double>{1, 2, 0.3}));
  EXPECT_TRUE(ParseNumberList("", "--q")->empty());
}

TEST(ParseNumberList, NamesTheBadValue) {
  const auto bad = ParseNumberList("0 0 x 0", "--q");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message(), "--q: value 3 'x' is not a finite number");
  const auto count = ParseNumberList("1 2 3", "--q", 6);
  ASSERT_FALSE(count.ok());
  EXPECT_EQ(count.error().message(), "--q: expected 6 numbers, got 3");
  EXPECT_FALSE(ParseNumberList("nan", "--q").ok());
  EXPECT_FALSE(ParseNumberList("1e999", "--q").ok());
}

TEST(CommandRegistry, RunsTheInvokedLeaf) {
  CLI::App app{"test"};
  CommandRegistry registry(app);
  int ran = 0;
  CLI::App* group = registry.AddGroup(nullptr, "robot", "robot commands");
  registry.AddCommand(group, "fk", "forward kinematics", [&] {
    ran = 1;
    return 0;
  });
  registry.AddCommand(group, "ik", "inverse kinematics", [&] {
    ran = 2;
    return 3;
  });
  EXPECT_EQ(registry.CommandNames(), (std::vector<std::string>{"robot fk", "robot ik"}));
  const char* argv[] = {"presight", "robot", "ik"};
  app.parse(3, argv);
  EXPECT_EQ(registry.RunParsed(), 3);
  EXPECT_EQ(ran, 2);
}

TEST(CommandRegistry, AddingAGroupTwiceReturnsTheSameGroup) {
  CLI::App app{"test"};
  CommandRegistry registry(app);
  CLI::App* first = registry.AddGroup(nullptr, "calibrate", "calibration");
  registry.AddCommand(first, "camera", "one camera", [] { return 0; });
  CLI::App* second = registry.AddGroup(nullptr, "calibrate", "calibration");
  EXPECT_EQ(first, second);
  registry.AddCommand(second, "dlt", "direct linear transform", [] { return 4; });
  // A group of the same name under another parent is a different group.
  CLI::App* other = registry.AddGroup(registry.AddGroup(nullptr, "robot", "robot"), "calibrate", "robot calibration");
  EXPECT_NE(other, first);
  EXPECT_EQ(registry.CommandNames(), (std::vector<std::string>{"calibrate camera", "calibrate dlt"}));
  const char* argv[] = {"presight", "calibrate", "dlt"};
  app.parse(3, argv);
  EXPECT_EQ(registry.RunParsed(), 4);
}

TEST(CommandRegistry, GroupWithoutLeafIsUsageError) {
  CLI::App app{"test"};
  CommandRegistry registry(app);
  CLI::App* group = registry.AddGroup(nullptr, "robot", "robot commands");
  registry.AddCommand(group, "fk", "forward kinematics", [] { return 0; });
  const char* argv[] = {"presight", "robot"};
  app.parse(2, argv);
  EXPECT_EQ(registry.RunParsed(), 2);
}

}  // namespace
}  // namespace presight::exe
