// Trajectories of simulated targets and obstacles: kinematic consistency (velocity is the derivative
// of position), shapes, limits of the walking person, determinism, and the YAML factory.
#include "pf_tracker/core/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

using namespace pf_tracker;

namespace {

// Property: the reported velocity equals the numerical derivative of position (central difference),
// except within h of a velocity discontinuity (waypoint corners), which the caller excludes by count.
int velocityMismatches(Trajectory& tr, double t0, double t1, double dt, double tol) {
  const double h = 1e-4;
  int bad = 0;
  for (double t = t0 + h; t < t1; t += dt) {
    const Eigen::Vector3d num = (tr.sample(t + h).position_W - tr.sample(t - h).position_W) / (2 * h);
    if ((num - tr.sample(t).velocity_W).norm() > tol) ++bad;
  }
  return bad;
}

}  // namespace

TEST(Trajectory, CircleIsARoundConstantSpeedPath) {
  CircleTrajectory c(Eigen::Vector3d(1, 2, 1), 1.5, 0.75, false, 0.2);
  for (double t = 0; t < 30; t += 0.37) {
    const TrajectorySample s = c.sample(t);
    EXPECT_NEAR((s.position_W - Eigen::Vector3d(1, 2, 1)).norm(), 1.5, 1e-9);
    EXPECT_NEAR(s.velocity_W.norm(), 0.75, 1e-9);
    EXPECT_NEAR(s.yaw_rate_radps, 0.5, 1e-12);
    EXPECT_NEAR(std::remainder(s.yaw_rad - std::atan2(s.velocity_W.y(), s.velocity_W.x()), 2 * M_PI), 0, 1e-9);
  }
  EXPECT_EQ(velocityMismatches(c, 0, 30, 0.1, 1e-5), 0);
  CircleTrajectory cw(Eigen::Vector3d::Zero(), 1.0, 1.0, true, 0.0);
  EXPECT_LT(cw.sample(0.1).position_W.y(), 0.0) << "clockwise starts toward -y";
  EXPECT_THROW(CircleTrajectory(Eigen::Vector3d::Zero(), 0.0, 1.0, false, 0.0), std::invalid_argument);
}

TEST(Trajectory, FigureEightCrossesItsCentreAndIsConsistent) {
  FigureEightTrajectory f(Eigen::Vector3d(0, 0, 1), 2.0, 1.0, 16.0);
  EXPECT_NEAR((f.sample(8.0).position_W - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.sample(4.0).position_W.x(), 2.0, 1e-9);
  EXPECT_NEAR(f.sample(16.0).position_W.x(), f.sample(0.0).position_W.x(), 1e-9);
  EXPECT_EQ(velocityMismatches(f, 0, 32, 0.1, 1e-5), 0);
  // yaw rate is the derivative of the heading
  for (double t = 0.5; t < 16; t += 0.5) {
    const double h = 1e-5;
    const double num = std::remainder(f.sample(t + h).yaw_rad - f.sample(t - h).yaw_rad, 2 * M_PI) / (2 * h);
    EXPECT_NEAR(num, f.sample(t).yaw_rate_radps, 1e-4) << t;
  }
}

TEST(Trajectory, RectangleOfFig8VisitsItsCornersAtConstantSpeed) {
  auto r = makeRectangle(Eigen::Vector3d(0, 0, 1), 3.0, 2.0, 0.5, 0.0);
  EXPECT_NEAR(r->period(), 10.0 / 0.5, 1e-12);
  EXPECT_NEAR((r->sample(0).position_W - Eigen::Vector3d(-1.5, -1, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((r->sample(6.0).position_W - Eigen::Vector3d(1.5, -1, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((r->sample(10.0).position_W - Eigen::Vector3d(1.5, 1, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((r->sample(16.0).position_W - Eigen::Vector3d(-1.5, 1, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((r->sample(20.0).position_W - r->sample(0.0).position_W).norm(), 0, 1e-12) << "loops";
  for (double t = 0.05; t < 40; t += 0.3) {
    const TrajectorySample s = r->sample(t);
    EXPECT_NEAR(s.velocity_W.norm(), 0.5, 1e-12);
    // always on the boundary
    const bool on_x = std::abs(std::abs(s.position_W.x()) - 1.5) < 1e-9;
    const bool on_y = std::abs(std::abs(s.position_W.y()) - 1.0) < 1e-9;
    EXPECT_TRUE(on_x || on_y) << t;
  }
  EXPECT_LE(velocityMismatches(*r, 0, 40, 0.01, 1e-6), 8) << "only at the 8 corner passes";
}

TEST(Trajectory, WaypointsDwellAndStopWithoutLoop) {
  WaypointTrajectory w({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(1, 2, 1)}, 1.0, 0.5, false);
  EXPECT_NEAR(w.period(), 1.0 + 0.5 + 2.0 + 0.5, 1e-12);
  EXPECT_EQ(w.sample(1.2).velocity_W, Eigen::Vector3d::Zero()) << "dwelling";
  EXPECT_NEAR(w.sample(1.2).position_W.x(), 1.0, 1e-12);
  EXPECT_NEAR(w.sample(2.5).position_W.y(), 1.0, 1e-12);
  EXPECT_NEAR((w.sample(100).position_W - Eigen::Vector3d(1, 2, 1)).norm(), 0, 1e-12);
  EXPECT_EQ(w.sample(100).velocity_W, Eigen::Vector3d::Zero());
  EXPECT_THROW(WaypointTrajectory({Eigen::Vector3d::Zero()}, 1.0, 0.0, true), std::invalid_argument);
  EXPECT_THROW(WaypointTrajectory({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}, 1.0, 0.0, true),
               std::invalid_argument);
  EXPECT_THROW(WaypointTrajectory({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}, -1.0, 0.0, true),
               std::invalid_argument);
}

TEST(Trajectory, StaticStaysPut) {
  StaticTrajectory s(Eigen::Vector3d(1, 2, 3), 0.5);
  EXPECT_EQ(s.sample(0).position_W, s.sample(99).position_W);
  EXPECT_EQ(s.sample(5).velocity_W, Eigen::Vector3d::Zero());
}

TEST(WalkingPerson, RespectsLimitsPausesAndStopsSuddenly) {
  WalkingPersonConfig c;
  c.pause_rate_hz = 0.1;
  c.stop_rate_hz = 0.1;
  c.seed = 11;
  WalkingPersonTrajectory p(c);
  const double dt = WalkingPersonTrajectory::kStep_s;
  double prev_speed = 0.0, max_decel = 0.0, max_speed = 0.0, still_s = 0.0, longest_still = 0.0;
  int pauses = 0;
  for (int i = 1; i < 60000; ++i) {  // 600 s
    const TrajectorySample s = p.sample((i + 0.5) * dt);  // mid-step: no floor() ambiguity
    const double speed = s.velocity_W.head<2>().norm();
    max_speed = std::max(max_speed, speed);
    max_decel = std::max(max_decel, (prev_speed - speed) / dt);
    EXPECT_LE(std::abs(s.yaw_rate_radps), c.turn_rate_max_radps + 1e-9);
    EXPECT_GE(s.position_W.x(), c.area_min_W.x() - 1e-9);
    EXPECT_LE(s.position_W.y(), c.area_max_W.y() + 1e-9);
    EXPECT_EQ(s.position_W.z(), c.start_W.z());
    if (speed < 1e-9) {
      if (still_s == 0.0) ++pauses;
      still_s += dt;
      longest_still = std::max(longest_still, still_s);
    } else {
      still_s = 0.0;
    }
    prev_speed = speed;
  }
  EXPECT_LE(max_speed, c.speed_max_mps + 0.02);
  EXPECT_GT(max_speed, 0.8 * c.speed_max_mps);
  EXPECT_GT(max_decel, 2.0 * c.accel_max_mps2) << "no sudden stop seen";
  EXPECT_LE(max_decel, c.stop_decel_mps2 + 0.5);
  EXPECT_GT(pauses, 20);
  EXPECT_GE(longest_still, c.pause_min_s);
  EXPECT_LE(longest_still, c.pause_max_s + 0.05);
}

TEST(WalkingPerson, SeededAndReplayable) {
  WalkingPersonConfig c;
  c.seed = 5;
  WalkingPersonTrajectory a(c), b(c);
  std::vector<Eigen::Vector3d> first;
  for (int i = 0; i < 3000; ++i) first.push_back(a.sample(i * 0.1).position_W);
  for (int i = 0; i < 3000; ++i) EXPECT_EQ(b.sample(i * 0.1).position_W, first[i]);
  // Asking for the past (a reset of target_sim) replays the same path.
  EXPECT_EQ(a.sample(1.0).position_W, first[10]);
  c.seed = 6;
  WalkingPersonTrajectory d(c);
  EXPECT_GT((d.sample(60.0).position_W - first[600]).norm(), 1e-3);
  EXPECT_EQ(velocityMismatches(a, 0.0, 20.0, 0.013, 1e-6), 0);
}

TEST(WalkingPerson, RejectsBadConfig) {
  WalkingPersonConfig c;
  c.speed_min_mps = 2.0;
  c.speed_max_mps = 1.0;
  EXPECT_THROW(WalkingPersonTrajectory{c}, std::invalid_argument);
  c = WalkingPersonConfig();
  c.start_W = Eigen::Vector3d(10, 0, 1);
  EXPECT_THROW(WalkingPersonTrajectory{c}, std::invalid_argument);
}

TEST(TrajectoryYaml, BuildsEveryTypeAndNamesErrors) {
  for (const char* y : {"{type: static, position: [1, 2, 3]}", "{type: waypoints, points: [[0,0,1],[1,0,1]]}",
                        "{type: rectangle}", "{type: circle, radius: 2, speed: 1}", "{type: figure_eight}",
                        "{type: walking_person, seed: 4}"}) {
    EXPECT_NO_THROW(makeTrajectory(YAML::Load(y))) << y;
  }
  const auto c = makeTrajectory(YAML::Load("{type: circle, center: [0, 0, 1], radius: 2, speed: 1}"));
  EXPECT_NEAR(c->sample(0).position_W.x(), 2.0, 1e-12);
  auto expectError = [](const char* yaml, const char* needle) {
    try {
      makeTrajectory(YAML::Load(yaml));
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectError("{type: spiral}", "unknown type 'spiral'");
  expectError("{type: circle, radus: 1}", "circle.radus: unknown key");
  expectError("{type: circle, radius: -1}", "circle.radius");
  expectError("{type: static}", "static.position: missing");
  expectError("{type: waypoints, points: [[0, 0]]}", "[x, y, z]");
  expectError("{type: rectangle, size: [1, 2, 3]}", "rectangle.size");
  expectError("{position: [1, 2, 3]}", "'type'");
}
