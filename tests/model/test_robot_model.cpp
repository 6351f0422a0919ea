#include <gtest/gtest.h>

#include <fstream>

#include "test_util.hpp"

using namespace cocarry;

TEST(RobotModel, ReadsTheArmChainFromTheUrdf) {
  const RobotModel& m = test::model();
  EXPECT_EQ(m.joints[0].name, "joint_1");
  EXPECT_EQ(m.joints[6].name, "joint_7");
  EXPECT_TRUE(m.joints[0].continuous);
  EXPECT_FALSE(m.joints[1].continuous);
  EXPECT_DOUBLE_EQ(m.joints[1].upper, 2.24);
  const Vector7d eff = m.effortLimits();
  EXPECT_DOUBLE_EQ(eff[0], 40);
  EXPECT_DOUBLE_EQ(eff[6], 16);
  // Arm mass (no vision bracelet) is 8.05 kg in robot-facts; the arm base link is not moved by a joint.
  double moving = 0;
  for (const auto& j : m.joints) moving += j.link.mass;
  EXPECT_NEAR(moving + 1.697, 8.05, 0.01);
  EXPECT_NEAR(m.toolMass(), 0.283 + 0.925, 1e-12);
}

TEST(RobotModel, WheelGeometryFromTheUrdf) {
  const RobotModel& m = test::model();
  EXPECT_DOUBLE_EQ(m.wheels.radius, 0.0762);
  EXPECT_DOUBLE_EQ(m.wheels.half_length, 0.25);
  EXPECT_DOUBLE_EQ(m.wheels.half_width, 0.25);
}

TEST(RobotModel, MissingFileIsAClearError) {
  try {
    RobotModel::load("/nonexistent/robot.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(RobotModel, MalformedFileIsAClearError) {
  const std::string path = ::testing::TempDir() + "/bad.urdf";
  std::ofstream(path) << "<robot name='x'><link name='a'/><joint name='j' type='revolute'>";
  EXPECT_THROW(RobotModel::load(path), ModelError);
}

TEST(RobotModel, WrongChainIsAClearError) {
  ModelFrames f;
  f.flange_link = "no_such_link";
  try {
    RobotModel::load(defaultUrdfPath(), f);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_link"), std::string::npos);
  }
}
