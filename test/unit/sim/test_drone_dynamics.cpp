// DroneDynamics: ardrone_autonomy sign conventions, the identified model's figures (tilt lag, 2.1 m/s^2
// from rest and 3.7 m/s terminal speed at 12 degrees), vertical and yaw rates, own hover, input checks.
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace pf_tracker;

namespace {

DroneDynamics flying(double yaw) {
  DroneDynamics d(DynamicsParams{}, DroneLimits{});
  DynamicsState s;
  s.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.yaw_rad = yaw;
  d.reset(s);
  return d;
}

CommandFractions cmd(double x, double y, double z = 0.0, double yaw = 0.0) {
  CommandFractions c;
  c.linear_x = x;
  c.linear_y = y;
  c.linear_z = z;
  c.angular_z = yaw;
  return c;
}

void fly(DroneDynamics& d, double seconds) {
  for (double t = 0.0; t < seconds - 1e-9; t += 0.01) d.step(0.01);
}

}  // namespace

TEST(DroneDynamics, SignsMatchArdroneAutonomyAtHeadingZeroAndNinety) {
  struct Case {
    double yaw, x, y;
    Eigen::Vector2d direction_W;
  };
  const Case cases[] = {
      {0.0, 0.5, 0.0, {1.0, 0.0}},         // forward = world +x
      {0.0, 0.0, 0.5, {0.0, 1.0}},         // left = world +y
      {M_PI / 2, 0.5, 0.0, {0.0, 1.0}},    // nose along +y: forward = +y
      {M_PI / 2, 0.0, 0.5, {-1.0, 0.0}},   // left of +y is -x
      {M_PI, -0.5, 0.0, {1.0, 0.0}},       // backward while facing -x = +x
  };
  for (const Case& c : cases) {
    DroneDynamics d = flying(c.yaw);
    d.setCommand(cmd(c.x, c.y));
    fly(d, 1.0);
    const Eigen::Vector2d v = d.state().velocity_W.head<2>();
    EXPECT_GT(v.norm(), 0.5);
    EXPECT_GT(v.normalized().dot(c.direction_W), 0.999) << "yaw " << c.yaw << " cmd " << c.x << "," << c.y
                                                         << " -> v " << v.transpose();
  }
  // REP-103 angle signs: forward flight is nose down (pitch > 0), leftward is left side down (roll < 0).
  DroneDynamics d = flying(0.0);
  d.setCommand(cmd(0.5, 0.5));
  fly(d, 0.5);
  EXPECT_GT(d.state().pitch_rad, 0.0);
  EXPECT_LT(d.state().roll_rad, 0.0);
}

TEST(DroneDynamics, IdentifiedFiguresTiltLagAccelerationTerminalSpeed) {
  DroneDynamics d = flying(0.0);
  const double e_max = d.limits().euler_angle_max_rad;
  d.setCommand(cmd(1.0, 0.0));
  fly(d, 0.1);  // one time constant
  EXPECT_NEAR(d.state().pitch_rad / e_max, 1.0 - std::exp(-1.0), 0.01);
  fly(d, 0.4);  // tilt settled, speed still small: a = c1 (c2 sin(12 deg) - v)
  const double a_expected = 0.58 * (17.8 * std::sin(e_max) - d.state().velocity_W.x());
  EXPECT_NEAR(d.acceleration_W().x(), a_expected, 0.05);
  EXPECT_GT(d.acceleration_W().x(), 1.6);
  fly(d, 12.0);
  EXPECT_NEAR(d.state().velocity_W.x(), 17.8 * std::sin(0.21), 0.02);  // about 3.7 m/s
  EXPECT_NEAR(d.state().velocity_W.x(), 3.7, 0.05);
}

TEST(DroneDynamics, VerticalAndYawRatesFollowTheLimits) {
  DroneDynamics d = flying(0.0);
  d.setCommand(cmd(0.0, 0.0, 1.0, 0.5));
  fly(d, 4.0);
  EXPECT_NEAR(d.state().velocity_W.z(), 0.7, 0.01);
  EXPECT_NEAR(d.state().yaw_rate_radps, 0.875, 0.001);  // CCW: angular_z > 0 turns left
  d.setCommand(cmd(0.0, 0.0, -0.5, 0.0));
  fly(d, 4.0);
  EXPECT_NEAR(d.state().velocity_W.z(), -0.35, 0.01);
  EXPECT_NEAR(d.state().yaw_rate_radps, 0.0, 0.001);
  EXPECT_GT(d.state().yaw_rad, -M_PI);
  EXPECT_LE(d.state().yaw_rad, M_PI);
}

TEST(DroneDynamics, OwnHoverBrakesToZeroVelocity) {
  DroneDynamics d = flying(0.3);
  d.setCommand(cmd(1.0, -0.6, 0.5, 0.2));
  fly(d, 3.0);
  ASSERT_GT(d.state().velocity_W.head<2>().norm(), 2.0);
  d.setHover();
  EXPECT_TRUE(d.hovering());
  fly(d, 4.0);
  EXPECT_LT(d.state().velocity_W.norm(), 0.02);
  EXPECT_LT(std::abs(d.state().yaw_rate_radps), 0.01);
  // An all-zero command is the same hover, as ardrone_autonomy sends the hover flag for it.
  d.setCommand(cmd(0.5, 0.0));
  fly(d, 1.0);
  d.setCommand(cmd(0.0, 0.0));
  EXPECT_TRUE(d.hovering());
}

TEST(DroneDynamics, GroundAndDisturbance) {
  DroneDynamics d = flying(0.0);
  d.setCommand(cmd(0.0, 0.0, -1.0));
  fly(d, 5.0);
  EXPECT_DOUBLE_EQ(d.state().position_W.z(), 0.0);
  EXPECT_GE(d.state().velocity_W.z(), 0.0);
  DroneDynamics w = flying(0.0);
  w.setHover();
  w.setDisturbance(Eigen::Vector3d(0.5, 0.0, 0.0));
  fly(w, 1.0);
  EXPECT_GT(w.state().velocity_W.x(), 0.05);  // the gust pushes, the hover loop resists
  EXPECT_LT(w.state().velocity_W.x(), 0.5);
}

TEST(DroneDynamics, RejectsBadInputNamingIt) {
  DroneDynamics d = flying(0.0);
  try {
    d.setCommand(cmd(0.0, std::numeric_limits<double>::quiet_NaN()));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("command.linear_y"), std::string::npos) << e.what();
  }
  EXPECT_THROW(d.step(0.0), std::invalid_argument);
  EXPECT_THROW(d.step(0.5), std::invalid_argument);
  DynamicsState bad;
  bad.velocity_W.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(d.reset(bad), std::invalid_argument);
  DynamicsParams p;
  p.drag_per_s = -1.0;
  try {
    DroneDynamics x(p, DroneLimits{});
    FAIL() << "negative drag accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DynamicsParams.drag_per_s"), std::string::npos);
  }
  // Out-of-range fractions are clamped like the firmware does.
  d.setCommand(cmd(5.0, 0.0));
  fly(d, 1.0);
  EXPECT_NEAR(d.state().pitch_rad, d.limits().euler_angle_max_rad, 1e-3);
}
