// Core-only closed loop (identified dynamics + field + mapping, 100 ms command latency, 40 Hz control):
// the paper's experiments 1 and 2. Times here are simulated seconds (deterministic), not wall clock.
#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace pf_tracker;

namespace {

// The obstacle goal "never closer than 1 m to the obstacle" is measured from the drone's
// centre (its mocap point, as the paper's plots) to the obstacle's surface: clearance + hull radius.
constexpr double kObstacleDistanceGoal_m = 1.0;

}  // namespace

TEST(ClosedLoop, Experiment1ModelSettlesOneMetreFromTheTargetFastAndWithoutOvershoot) {
  const ClosedLoopResult r = runClosedLoop(experiment1(MappingKind::Model));
  ASSERT_TRUE(r.reached) << "final error " << r.final_error_m;
  EXPECT_LE(r.final_error_m, 0.05);
  EXPECT_GE(r.settling_time_s, 0.5);   // it does have to fly 3.2 m
  EXPECT_LE(r.settling_time_s, 3.0);   // issue 6 goal for the model mapping
  EXPECT_LE(r.overshoot_m, 0.05);
  const ClosedLoopSample& last = r.samples.back();
  EXPECT_NEAR(last.position_W.z(), 1.0, 0.05);
  EXPECT_NEAR(last.yaw_rad, 0.0, 0.05);  // still facing the target
}

TEST(ClosedLoop, FacesTheTargetFromAStartThatDoesNotFaceIt) {
  for (MappingKind kind : {MappingKind::Model, MappingKind::Paper}) {
    for (double start_yaw : {M_PI, M_PI / 2, -M_PI / 2}) {
      ClosedLoopConfig c = experiment1(kind);
      c.initial.yaw_rad = start_yaw;
      c.tracking_from_s = 6.0;  // yaw_rms_rad over [6 s, 12 s]
      const ClosedLoopResult r = runClosedLoop(c);
      EXPECT_LT(r.yaw_rms_rad, 2.0 * M_PI / 180.0) << toString(kind) << " from yaw " << start_yaw;
      // The turn moves the drone off the x axis (the standoff point follows it): judge the heading
      // toward the target at the end, not yaw 0.
      const ClosedLoopSample& last = r.samples.back();
      const double bearing = std::atan2(-last.position_W.y(), -last.position_W.x());
      EXPECT_LT(std::abs(std::remainder(bearing - last.yaw_rad, 2.0 * M_PI)), 2.0 * M_PI / 180.0) << toString(kind);
      EXPECT_TRUE(r.reached) << toString(kind) << " from yaw " << start_yaw;
    }
  }
}

TEST(ClosedLoop, Experiment1PaperMappingAlsoSettles) {
  const ClosedLoopResult r = runClosedLoop(experiment1(MappingKind::Paper));
  ASSERT_TRUE(r.reached) << "final error " << r.final_error_m;
  EXPECT_GT(r.closest_approach_m, 0.5) << "never near the target";
}

TEST(ClosedLoop, Experiment2ObstacleExactlyOnTheLineIsAvoidedAndTheGoalReached) {
  for (MappingKind kind : {MappingKind::Model, MappingKind::Paper}) {
    const ClosedLoopConfig config = experiment2(kind);
    ASSERT_EQ(config.obstacles.size(), 1u);
    ASSERT_EQ(config.obstacles[0].center_W.y(), config.initial.position_W.y());  // exactly on the line
    ASSERT_EQ(config.obstacles[0].center_W.y(), config.target.position_W.y());
    const ClosedLoopResult r = runClosedLoop(config);
    EXPECT_TRUE(r.reached) << toString(kind) << " final error " << r.final_error_m;
    EXPECT_FALSE(r.entered_safety_margin) << toString(kind) << " min clearance " << r.min_clearance_m;
    EXPECT_GE(r.min_center_distance_m, kObstacleDistanceGoal_m) << toString(kind);
    EXPECT_GT(r.closest_approach_m, 0.9) << toString(kind);
    // The drone went around on the left of its way (+x), i.e. through y > 0, and deterministically.
    double max_y = 0.0;
    for (const ClosedLoopSample& s : r.samples) max_y = std::max(max_y, s.position_W.y());
    EXPECT_GT(max_y, 0.5) << toString(kind);
  }
}

TEST(ClosedLoop, WithoutTheEscapeTheCollinearCaseIsStuckInTheLocalMinimum) {
  ClosedLoopConfig config = experiment2(MappingKind::Model);
  config.field.escape_gain = 0.0;
  const ClosedLoopResult r = runClosedLoop(config);
  EXPECT_FALSE(r.reached);
  EXPECT_GT(r.closest_approach_m, 2.0) << "it stalls in front of the obstacle";
}

TEST(ClosedLoop, RobustToControlRateAndMeasurementDelay) {
  for (double rate : {30.0, 50.0}) {
    for (double delay : {0.0, 0.03}) {
      ClosedLoopConfig c1 = experiment1(MappingKind::Model);
      c1.control_rate_hz = rate;
      c1.measurement_latency_s = delay;
      const ClosedLoopResult r1 = runClosedLoop(c1);
      EXPECT_TRUE(r1.reached) << rate << " Hz, " << delay << " s";
      EXPECT_LE(r1.overshoot_m, 0.05) << rate << " Hz, " << delay << " s";
      ClosedLoopConfig c2 = experiment2(MappingKind::Model);
      c2.control_rate_hz = rate;
      c2.measurement_latency_s = delay;
      const ClosedLoopResult r2 = runClosedLoop(c2);
      EXPECT_TRUE(r2.reached) << rate << " Hz, " << delay << " s";
      EXPECT_FALSE(r2.entered_safety_margin) << rate << " Hz, " << delay << " s";
    }
  }
}

TEST(ClosedLoop, MirroredExperimentPassesOnTheLeftOfItsOwnWay) {
  // Same scene flown toward -x: left of the way is now -y.
  ClosedLoopConfig c = experiment2(MappingKind::Model);
  c.initial.position_W.x() = -c.initial.position_W.x();
  c.initial.yaw_rad = M_PI;
  c.obstacles[0].center_W.x() = -c.obstacles[0].center_W.x();
  const ClosedLoopResult r = runClosedLoop(c);
  EXPECT_TRUE(r.reached);
  EXPECT_FALSE(r.entered_safety_margin);
  double min_y = 0.0;
  for (const ClosedLoopSample& s : r.samples) min_y = std::min(min_y, s.position_W.y());
  EXPECT_LT(min_y, -0.5);
}

TEST(ClosedLoop, ModelFollowsAMovingTargetWithoutSteadyError) {
  // The target's velocity feed-forward (eq. 3) and the drag feed-forward of the model mapping leave
  // no steady tracking error for a target walking at 1 m/s, whatever its direction.
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 1.0, 0.0),
                                   Eigen::Vector3d(-0.6, 0.8, 0.0)}) {
    ClosedLoopConfig c = experiment1(MappingKind::Model);
    c.target.velocity_W = v;
    const ClosedLoopResult r = runClosedLoop(c);
    EXPECT_LT(r.tracking_rms_m, 0.02) << v.transpose();
    EXPECT_LT(r.tracking_max_m, 0.05) << v.transpose();
    EXPECT_GT(r.closest_approach_m, 0.9) << v.transpose();
  }
}

TEST(ClosedLoop, SampleCylinderAndConfigChecks) {
  CylinderObstacle pole;
  pole.center_W = Eigen::Vector3d(1.0, 1.0, 0.0);
  pole.radius_m = 0.2;
  const ObstacleSample s = sampleCylinder(pole, Eigen::Vector3d(1.0, 3.0, 1.5), 0.3);
  EXPECT_NEAR(s.clearance_m, 1.5, 1e-12);
  EXPECT_NEAR((s.normal_W - Eigen::Vector3d(0.0, 1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.nearest_point_W - Eigen::Vector3d(1.0, 1.2, 1.5)).norm(), 0.0, 1e-12);
  ClosedLoopConfig bad = experiment1(MappingKind::Model);
  bad.control_rate_hz = 0.0;
  try {
    runClosedLoop(bad);
    FAIL() << "zero control rate accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("control_rate_hz"), std::string::npos);
  }
}

TEST(ClosedLoop, HoverBeforeTrackIsNotJudgedAndLetsTheTrimEstimateSettle) {
  // A 2 deg flat trim on roll and pitch: with the mapping running in HOVER first (as the full stack
  // hovers after takeoff), its trim observer has the bias before the approach and overshoots less.
  ClosedLoopConfig c = experiment1(MappingKind::Model);
  c.dynamics.trim_roll_rad = c.dynamics.trim_pitch_rad = 2.0 * M_PI / 180.0;
  const ClosedLoopResult cold = runClosedLoop(c);
  c.hover_before_track_s = 3.0;
  const ClosedLoopResult warm = runClosedLoop(c);
  ASSERT_TRUE(cold.reached);
  ASSERT_TRUE(warm.reached);
  ASSERT_FALSE(warm.samples.empty());
  EXPECT_GE(warm.samples.front().t_s, 0.0);  // the hover is not part of the record
  EXPECT_NEAR(warm.samples.back().t_s, cold.samples.back().t_s, 0.05);
  // the hover held the start (4.2 m out): it did not drift toward the target meanwhile
  EXPECT_NEAR((warm.samples.front().position_W - c.initial.position_W).head<2>().norm(), 0.0, 0.05);
  EXPECT_LT(warm.overshoot_m, cold.overshoot_m - 0.01) << "cold " << cold.overshoot_m << " warm " << warm.overshoot_m;
  EXPECT_LE(warm.overshoot_m, 0.05);
  c.hover_before_track_s = -1.0;
  EXPECT_THROW(runClosedLoop(c), std::invalid_argument);
}
