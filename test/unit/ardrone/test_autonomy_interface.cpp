// ardrone_autonomy's service numbering and odometry (autonomy_interface.hpp), no ROS.
#include "pf_tracker/core/ardrone/autonomy_interface.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace pf_tracker::ardrone;

TEST(AutonomyLed, MapsArdroneAutonomyIdsToFirmwareIds) {
  // teleop_twist.cpp ledAnimMap: BLINK_GREEN_RED .. BLANK keep their ids; LEFT_GREEN_RIGHT_RED,
  // LEFT_RED_RIGHT_GREEN, BLINK_STANDARD are firmware ids 18, 19, 20.
  for (int t = 0; t <= 10; ++t) EXPECT_EQ(firmwareLedAnimation(t), t);
  EXPECT_EQ(firmwareLedAnimation(11), 18);
  EXPECT_EQ(firmwareLedAnimation(12), 19);
  EXPECT_EQ(firmwareLedAnimation(13), 20);
  try {
    firmwareLedAnimation(14);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0..13"), std::string::npos) << e.what();
  }
  EXPECT_THROW(firmwareLedAnimation(-1), std::invalid_argument);
}

TEST(AutonomyFlightAnimation, DefaultDurationsAreTheSdksMaydayTimeouts) {
  EXPECT_EQ(defaultFlightAnimationMs(0), 1000);   // PHI_M30
  EXPECT_EQ(defaultFlightAnimationMs(6), 5000);   // TURNAROUND
  EXPECT_EQ(defaultFlightAnimationMs(8), 2000);   // YAW_SHAKE
  EXPECT_EQ(defaultFlightAnimationMs(13), 5000);  // WAVE
  EXPECT_EQ(defaultFlightAnimationMs(16), 15);    // FLIP_AHEAD
  EXPECT_EQ(defaultFlightAnimationMs(19), 15);    // FLIP_RIGHT
  EXPECT_THROW(defaultFlightAnimationMs(20), std::invalid_argument);
}

TEST(AutonomyOdometryTest, IntegratesBodyVelocityByTheRep103Yaw) {
  AutonomyOdometry odo;
  NavdataDemo d;
  d.vx = 1000.f;          // 1 m/s forward
  d.psi = -90000.f;       // raw clockwise -90 deg = REP-103 yaw +90 deg (facing +y)
  d.altitude = 800;
  odo.update(d, 10.0);    // starts the clock
  const auto& p = odo.update(d, 12.0);
  EXPECT_NEAR(p.x_m, 0.0, 1e-9);
  EXPECT_NEAR(p.y_m, 2.0, 1e-9) << "forward at yaw +90 deg moves along +y";
  EXPECT_NEAR(p.z_m, 0.8, 1e-12);
  EXPECT_NEAR(p.yaw_rad, M_PI / 2, 1e-9);
  d.vy = 500.f;           // raw right 0.5 m/s = REP-103 left -0.5
  d.vx = 0.f;
  const auto& q = odo.update(d, 13.0);
  EXPECT_NEAR(q.vy_mps, -0.5, 1e-9);
  EXPECT_NEAR(q.x_m, 0.5, 1e-9) << "moving right while facing +y goes along +x";
  const auto before = odo.pose();
  odo.update(d, 12.5);  // an older stamp integrates nothing
  EXPECT_NEAR(odo.pose().x_m, before.x_m, 1e-12);
  d.vx = std::nanf("");
  EXPECT_THROW(odo.update(d, 14.0), std::invalid_argument);
  EXPECT_NEAR(odo.pose().x_m, before.x_m, 1e-12);
}
