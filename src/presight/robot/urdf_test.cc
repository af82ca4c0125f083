#include "presight/robot/urdf.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "presight/geometry/rotation.h"
#include "presight/robot/puma560.h"
#include "presight/testing/testing.h"
#include "presight/util/random.h"

namespace presight::robot {
namespace {

// The few parts of a URDF joint this test reads back.
struct UrdfJoint {
  std::string name, type, parent, child;
  Rigid3 parent_from_joint;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower = 0.0, upper = 0.0;
};

std::string Attribute(const std::string& element, const std::string& name) {
  const std::regex pattern("\\b" + name + "=\"([^\"]*)\"");
  std::smatch match;
  return std::regex_search(element, match, pattern) ? match[1].str() : std::string();
}

Eigen::Vector3d Triple(const std::string& text) {
  std::istringstream in(text);
  Eigen::Vector3d v;
  in >> v.x() >> v.y() >> v.z();
  EXPECT_FALSE(in.fail()) << "'" << text << "'";
  return v;
}

std::string Element(const std::string& block, const std::string& tag) {
  const std::regex pattern("<" + tag + "\\b[^>]*>");
  std::smatch match;
  return std::regex_search(block, match, pattern) ? match[0].str() : std::string();
}

std::map<std::string, UrdfJoint> ParseJoints(const std::string& urdf) {
  std::map<std::string, UrdfJoint> joints;
  const std::regex block_pattern("<joint\\b[^>]*>[\\s\\S]*?</joint>");
  for (auto it = std::sregex_iterator(urdf.begin(), urdf.end(), block_pattern); it != std::sregex_iterator(); ++it) {
    const std::string block = it->str();
    UrdfJoint joint;
    const std::string head = Element(block, "joint");
    joint.name = Attribute(head, "name");
    joint.type = Attribute(head, "type");
    joint.parent = Attribute(Element(block, "parent"), "link");
    joint.child = Attribute(Element(block, "child"), "link");
    const std::string origin = Element(block, "origin");
    const Eigen::Vector3d rpy = Triple(Attribute(origin, "rpy"));
    joint.parent_from_joint =
        Rigid3(RotationFromRollPitchYaw(rpy.x(), rpy.y(), rpy.z()), Triple(Attribute(origin, "xyz")));
    if (const std::string axis = Element(block, "axis"); !axis.empty()) joint.axis = Triple(Attribute(axis, "xyz"));
    if (const std::string limit = Element(block, "limit"); !limit.empty()) {
      joint.lower = std::stod(Attribute(limit, "lower"));
      joint.upper = std::stod(Attribute(limit, "upper"));
    }
    joints[joint.child] = joint;
  }
  return joints;
}

// base_link_from_link(q) by walking the joints from `link` back to the root.
Rigid3 UrdfForwardKinematics(const std::map<std::string, UrdfJoint>& joints_by_child, const std::string& link,
                             const JointVector& q) {
  Rigid3 root_from_link;
  std::string current = link;
  while (current != "base_link") {
    const auto it = joints_by_child.find(current);
    EXPECT_NE(it, joints_by_child.end()) << "no joint has child " << current;
    if (it == joints_by_child.end()) break;
    const UrdfJoint& joint = it->second;
    Rigid3 step = joint.parent_from_joint;
    if (joint.type == "revolute") {
      const int index = std::stoi(joint.name.substr(std::string("joint").size())) - 1;
      step = step * Rigid3::Rotation(Eigen::Quaterniond(Eigen::AngleAxisd(q[index], joint.axis.normalized())));
    }
    root_from_link = step * root_from_link;
    current = joint.parent;
  }
  return root_from_link;
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Urdf, HasTheLinksAndJointsOfTheArmAndTools) {
  const std::string urdf = Puma560Urdf();
  EXPECT_EQ(urdf.rfind("<?xml version=\"1.0\"?>", 0), 0u);
  EXPECT_NE(urdf.find("<robot name=\"puma560\">"), std::string::npos);
  EXPECT_EQ(Count(urdf, "<link name="), 11);  // base_link, link1..6, flange, three tool frames
  EXPECT_EQ(Count(urdf, "<joint name="), 10);
  EXPECT_EQ(Count(urdf, "type=\"revolute\""), 6);
  EXPECT_EQ(Count(urdf, "type=\"fixed\""), 4);
  EXPECT_EQ(Count(urdf, "<inertial>"), 6);
  EXPECT_GE(Count(urdf, "<visual>"), 9);
  for (const char* name : {"tool_gripper", "tool_gator_grip", "tool_torch"}) {
    EXPECT_NE(urdf.find(std::string("<link name=\"") + name + "\">"), std::string::npos) << name;
  }
  EXPECT_EQ(Count(urdf, "<robot"), Count(urdf, "</robot>"));
  EXPECT_EQ(Count(urdf, "<link name="), Count(urdf, "</link>"));
}

TEST(Urdf, JointLimitsAndMassesComeFromTheParameters) {
  const Puma560Parameters p = Puma560Parameters::CorkeArmstrong();
  const std::map<std::string, UrdfJoint> joints = ParseJoints(Puma560Urdf(p));
  for (int i = 0; i < kNumJoints; ++i) {
    const UrdfJoint& joint = joints.at("link" + std::to_string(i + 1));
    EXPECT_EQ(joint.type, "revolute");
    EXPECT_NEAR(joint.lower, p.limits[i].position_min, 1e-11);
    EXPECT_NEAR(joint.upper, p.limits[i].position_max, 1e-11);
  }
  const std::string urdf = Puma560Urdf(p);
  EXPECT_NE(urdf.find("<mass value=\"17.4\"/>"), std::string::npos);
  EXPECT_NE(urdf.find("<mass value=\"4.8\"/>"), std::string::npos);
}

TEST(Urdf, ForwardKinematicsOfTheJointOriginsMatchesTheDhModel) {
  const Puma560 robot;
  const std::map<std::string, UrdfJoint> joints = ParseJoints(Puma560Urdf());
  std::vector<JointVector> poses = {QZero(), QReady(), QStretch(), QNominal()};
  for (int trial = 0; trial < 10; ++trial) {
    JointVector q;
    for (int i = 0; i < kNumJoints; ++i) {
      const JointLimits& lim = robot.parameters().limits[i];
      q[i] = std::uniform_real_distribution<double>(lim.position_min, lim.position_max)(GlobalRng());
    }
    poses.push_back(q);
  }
  for (const JointVector& q : poses) {
    EXPECT_MATRIX_NEAR(UrdfForwardKinematics(joints, "flange", q).ToMatrix(), robot.BaseFromFlange(q).ToMatrix(), 1e-9);
    for (const Tool& tool : StandardTools()) {
      EXPECT_MATRIX_NEAR(UrdfForwardKinematics(joints, "tool_" + tool.name, q).ToMatrix(),
                         (robot.BaseFromFlange(q) * tool.flange_from_tool).ToMatrix(), 1e-9)
          << tool.name;
    }
  }
}

TEST(Urdf, MountedToolAddsItsGeometryAndMass) {
  UrdfOptions options;
  options.mounted_tool = GripperTool();
  options.pedestal = false;
  const std::string with_tool = Puma560Urdf(Puma560Parameters::CorkeArmstrong(), options);
  options.mounted_tool.reset();
  const std::string bare = Puma560Urdf(Puma560Parameters::CorkeArmstrong(), options);
  EXPECT_EQ(Count(with_tool, "<visual>") - Count(bare, "<visual>"), static_cast<int>(GripperTool().shapes.size()));
  EXPECT_EQ(Count(with_tool, "<inertial>"), 7);
  EXPECT_NE(with_tool.find("<mass value=\"0.9\"/>"), std::string::npos);
}

TEST(Urdf, LinkFramesAndShapesMatchTheUrdfText) {
  const Puma560 robot;
  const Puma560Parameters& p = robot.parameters();
  const std::string urdf = Puma560Urdf();
  const std::map<std::string, UrdfJoint> joints = ParseJoints(urdf);
  const std::vector<JointVector> poses = {QZero(), QReady(), QNominal(),
                                          (JointVector() << 0.3, -0.4, 0.5, -0.6, 0.7, -0.8).finished()};
  for (const JointVector& q : poses) {
    EXPECT_MATRIX_NEAR(BaseFromUrdfLink(p, q, 0).ToMatrix(), Eigen::Matrix4d::Identity(), 1e-12);
    for (int link = 1; link <= kNumJoints; ++link) {
      const std::string name = "link" + std::to_string(link);
      EXPECT_MATRIX_NEAR(BaseFromUrdfLink(p, q, link).ToMatrix(), UrdfForwardKinematics(joints, name, q).ToMatrix(),
                         1e-9)
          << name;
      // URDF link i is DH frame i-1 turned by q_i.
      EXPECT_MATRIX_NEAR(BaseFromUrdfLink(p, q, link).translation(), robot.BaseFromLink(q, link - 1).translation(),
                         1e-9);
    }
    for (int frame = 0; frame <= kNumJoints; ++frame) {
      EXPECT_MATRIX_NEAR(BaseFromDhFrame(p, q, frame).ToMatrix(), robot.BaseFromLink(q, frame).ToMatrix(), 1e-9);
    }
    EXPECT_MATRIX_NEAR(BaseFromUrdfLink(p, q, 7).ToMatrix(), robot.BaseFromFlange(q).ToMatrix(), 1e-9);
  }
  // The shapes of every link are the visuals of the text: as many, pedestal included.
  std::size_t shapes = 0;
  for (int link = 0; link <= kNumJoints + 1; ++link) shapes += Puma560LinkShapes(p, link).size();
  EXPECT_EQ(static_cast<int>(shapes), Count(urdf, "<visual>"));
  EXPECT_EQ(Puma560LinkShapes(p, 0).size(), 2u);
  UrdfOptions options;
  options.pedestal = false;
  options.mounted_tool = TorchTool();
  EXPECT_TRUE(Puma560LinkShapes(p, 0, options).empty());
  EXPECT_EQ(Puma560LinkShapes(p, 7, options).size(), TorchTool().shapes.size());
}

}  // namespace
}  // namespace presight::robot
