// The safety filter as the controller's last stage, closed around the emulated dynamics with the
// command latency and a measurement age (SAFETY.md trap 1: "approach a wall at v_max with the largest
// latency and mocap age, assert min clearance >= m on ground truth").
#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>

using namespace pf_tracker;

namespace {

constexpr double kDt = 0.01;  // 100 Hz control

struct WallLoop {
  double latency_s = 0.1, age_s = 0.05;
  double wall_x = 0.0;  // a plane x = wall_x, the drone on -x
  double hull_m = 0.3;
  DynamicsParams plant;          // the airframe flown
  double last_decel_mps2 = 0.0;  // the horizontal braking the filter planned with, last step
  ControllerConfig config;
  WallLoop() {
    config.mapping.kind = MappingKind::Model;
    config.field = recommendedFieldConfig(MappingKind::Model);
    config.field.speed_limit_mps = 2.5;
    config.field.eta1_m4ps = 0.0;  // no repulsion at all: only the filter stands between drone and wall
    config.field.eta2 = 0.0;
    config.field.escape_gain = 0.0;
    config.geofence.min_W = Eigen::Vector3d(-20, -5, 0);
    config.geofence.max_W = Eigen::Vector3d(20, 5, 3);
  }
  ObstacleSample sample(const Eigen::Vector3d& p) const {
    ObstacleSample o;
    o.id = "wall";
    o.clearance_m = wall_x - p.x() - hull_m;
    o.normal_W = -Eigen::Vector3d::UnitX();
    o.nearest_point_W = Eigen::Vector3d(wall_x, p.y(), p.z());
    return o;
  }
  /// Flies from start_x toward a target behind the wall; returns the min true hull clearance.
  double fly(double start_x, double seconds, double* max_speed) {
    ControllerCore core(config);
    DroneDynamics dyn(plant, config.mapping.limits);
    DynamicsState st;
    st.position_W = Eigen::Vector3d(start_x, 0, 1);
    dyn.reset(st);
    double t = 10.0;
    std::deque<std::pair<double, DynamicsState>> seen;
    std::deque<std::pair<double, CommandFractions>> in_flight;
    auto feed = [&]() {
      seen.emplace_back(t, dyn.state());
      while (seen.size() > 1 && seen[1].first <= t - age_s + 1e-9) seen.pop_front();
      const DynamicsState& m = seen.front().second;
      DroneState d;
      d.position_W = m.position_W;
      d.velocity_W = m.velocity_W;
      d.yaw_rad = m.yaw_rad;
      core.setOwnState(d, seen.front().first);
      TargetState target;
      target.position_W = Eigen::Vector3d(wall_x + 3.0, 0, 1);  // behind the wall: the goal is inside it
      core.setTarget(target, seen.front().first);
      core.setObstacles({sample(m.position_W)}, seen.front().first);
      core.setNavdata(90.0, FlightState::Hovering, t);
    };
    feed();
    EXPECT_TRUE(core.request(ModeRequest::Takeoff, t).accepted);
    core.step(t);
    EXPECT_TRUE(core.request(ModeRequest::Track, t).accepted);
    double min_clearance = 1e9;
    *max_speed = 0.0;
    for (int k = 0; k < seconds / kDt; ++k) {
      feed();
      const ControlStep s = core.step(t);
      EXPECT_TRUE(s.computed) << s.hold_reason;
      last_decel_mps2 = s.safety.horizontal_decel_mps2;
      in_flight.emplace_back(t + latency_s, s.mapping.command);
      for (int i = 0; i < 5; ++i) {
        while (!in_flight.empty() && in_flight.front().first <= t + 1e-9) {
          dyn.setCommand(in_flight.front().second);
          in_flight.pop_front();
        }
        dyn.step(kDt / 5);
        t += kDt / 5;
        min_clearance = std::min(min_clearance, wall_x - dyn.state().position_W.x() - hull_m);
        *max_speed = std::max(*max_speed, dyn.state().velocity_W.norm());
      }
    }
    return min_clearance;
  }
};

TEST(ControllerSafety, WallApproachAtFullSpeedKeepsTheMarginOnTruth) {
  WallLoop w;
  double vmax = 0.0;
  const double clearance = w.fly(-12.0, 12.0, &vmax);
  std::printf("wall approach: peak speed %.2f m/s, min hull clearance %.3f m (margin %.2f)\n", vmax, clearance,
              w.config.safety.static_margin_m);
  EXPECT_GT(vmax, 2.0);  // it really came at speed
  EXPECT_GE(clearance, w.config.safety.static_margin_m);
}

TEST(ControllerSafety, WithoutTheFilterTheSameApproachHitsTheWall) {
  // The check above can fail: the same flight with the filter off goes through the margin.
  WallLoop w;
  w.config.safety.enabled = false;
  double vmax = 0.0;
  const double clearance = w.fly(-12.0, 12.0, &vmax);
  EXPECT_LT(clearance, w.config.safety.static_margin_m);
}

TEST(ControllerSafety, AWeakAirframeBrakesAsItCanAndKeepsTheMargin) {
  // Drag and gain -30 %: full tilt gives 1.05 m/s^2, less than the configured 1.5 the barrier would
  // plan with. The controller plans with 0.7 of the airframe the mapping flies (here configured; in
  // flight the identified one once confident: CommandMapper::modelInUse). Against a wall drag helps
  // the braking (the scenario suite shows where the planned braking decides: people coming at it).
  WallLoop w;
  w.plant.drag_per_s *= 0.7;
  w.plant.thrust_speed_mps *= 0.7;
  w.config.mapping.drag_per_s = w.plant.drag_per_s;
  w.config.mapping.thrust_speed_mps = w.plant.thrust_speed_mps;
  w.config.mapping.identify = false;
  double vmax = 0.0;
  const double clearance = w.fly(-12.0, 14.0, &vmax);
  const double full_tilt = w.plant.drag_per_s * w.plant.thrust_speed_mps * std::sin(0.21);
  std::printf("weak airframe: planned braking %.2f m/s^2 (full tilt %.2f), peak speed %.2f m/s, min clearance %.3f m\n",
              w.last_decel_mps2, full_tilt, vmax, clearance);
  EXPECT_NEAR(w.last_decel_mps2, 0.7 * full_tilt, 1e-9);
  EXPECT_GT(vmax, 2.0);
  EXPECT_GE(clearance, w.config.safety.static_margin_m);
  // The nominal airframe plans with the configured cap.
  WallLoop nominal;
  nominal.fly(-12.0, 2.0, &vmax);
  EXPECT_DOUBLE_EQ(nominal.last_decel_mps2, 1.5);
}

TEST(ControllerSafety, DecisionIsReportedWithTheWorstRow) {
  WallLoop w;
  ControllerCore core(w.config);
  DroneState d;
  d.position_W = Eigen::Vector3d(-1.0, 0, 1);
  core.setOwnState(d, 1.0);
  TargetState target;
  target.position_W = Eigen::Vector3d(3.0, 0, 1);
  core.setTarget(target, 1.0);
  core.setObstacles({w.sample(d.position_W)}, 1.0);
  core.setNavdata(90.0, FlightState::Hovering, 1.0);
  ASSERT_TRUE(core.request(ModeRequest::Takeoff, 1.0).accepted);
  core.step(1.0);
  ASSERT_TRUE(core.request(ModeRequest::Track, 1.0).accepted);
  const ControlStep s = core.step(1.0);
  ASSERT_TRUE(s.computed) << s.hold_reason;
  EXPECT_EQ(s.safety.status, SafetyStatus::Active);
  EXPECT_EQ(s.safety.worst_id, "wall");
  EXPECT_NEAR(s.safety.worst_distance_m, 0.7 - 0.5 - SafetyConfig().tracking_buffer_m, 1e-9);  // margin + buffer
  EXPECT_LT(s.safety.v_safe_W.x(), s.v_desired_W.x());
}

TEST(ControllerSafety, StaleObstaclesGiveAnAvoidingHoldThenOwnHover) {
  WallLoop w;
  ControllerCore core(w.config);
  DroneState d;
  d.position_W = Eigen::Vector3d(-1.0, 0, 1);
  core.setOwnState(d, 1.0);
  core.setObstacles({w.sample(d.position_W)}, 1.0);
  core.setNavdata(90.0, FlightState::Hovering, 1.0);
  ASSERT_TRUE(core.request(ModeRequest::Takeoff, 1.0).accepted);
  core.step(1.0);
  core.setOwnState(d, 1.5);
  core.setNavdata(90.0, FlightState::Hovering, 1.5);
  ControlStep s = core.step(1.5);  // obstacles 0.5 s old: > 0.3 s stale, < 0.8 s hover
  EXPECT_TRUE(s.computed) << s.hold_reason;
  EXPECT_NE(s.degraded_reason.find("obstacles stale"), std::string::npos) << s.degraded_reason;
  core.setOwnState(d, 2.0);
  core.setNavdata(90.0, FlightState::Hovering, 2.0);
  s = core.step(2.0);  // 1.0 s old
  EXPECT_FALSE(s.computed);
  EXPECT_NE(s.hold_reason.find("obstacles stale"), std::string::npos) << s.hold_reason;
  EXPECT_TRUE(s.mapping.command.isHover());
}

TEST(ControllerSafety, EscapeTermNeverExceedsTheAttraction) {
  FieldConfig paper_profile = recommendedFieldConfig(MappingKind::Model);
  paper_profile.repulsion_stiffness_max_per_s = 0.0;  // the paper's eta1 / d^3 up to the clamp
  const PotentialField field(paper_profile);
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-0.9, 0.0, 1.0);
  TargetState target;
  target.position_W = Eigen::Vector3d(3.0, 0.0, 1.0);
  ObstacleSample o;
  o.id = "pole";
  o.clearance_m = 0.52;  // just outside the margin: the clamped repulsion is huge
  o.normal_W = -Eigen::Vector3d::UnitX();
  o.nearest_point_W = Eigen::Vector3d(-0.1, 0.0, 1.0);
  const FieldOutput f = field.track(drone, target, {o});
  ASSERT_GT(f.repulsive[0].v_position_W.norm(), 100.0);
  EXPECT_LE(f.v_escape_W.norm(), f.v_attractive_position_W.norm() + 1e-12);
  EXPECT_GT(f.v_escape_W.norm(), 0.1);
}

TEST(ControllerSafety, EscapeSideIsLatchedPerObstacle) {
  const PotentialField field(recommendedFieldConfig(MappingKind::Model));
  TargetState target;
  target.position_W = Eigen::Vector3d(3.0, 0.0, 1.0);
  auto wall_seen_from = [](const Eigen::Vector3d& p) {
    ObstacleSample o;  // a broad wall x = 0: the normal is -x wherever the drone is
    o.id = "wall";
    o.clearance_m = -p.x() - 0.3;
    o.normal_W = -Eigen::Vector3d::UnitX();
    o.nearest_point_W = Eigen::Vector3d(0.0, p.y(), p.z());
    return o;
  };
  EscapeLatch latch;
  DroneState drone;
  // Left of the line (+y) the tangent toward the goal is -y: the drone slides back across the line...
  drone.position_W = Eigen::Vector3d(-1.2, 0.5, 1.0);
  const FieldOutput first = field.track(drone, target, {wall_seen_from(drone.position_W)}, &latch);
  ASSERT_LT(first.v_escape_W.y(), 0.0);
  // ... and on the other side, without the latch, it would slide back again (the oscillation).
  drone.position_W.y() = -0.5;
  const FieldOutput unlatched = field.track(drone, target, {wall_seen_from(drone.position_W)});
  const FieldOutput latched = field.track(drone, target, {wall_seen_from(drone.position_W)}, &latch);
  EXPECT_GT(unlatched.v_escape_W.y(), 0.0);
  EXPECT_LT(latched.v_escape_W.y(), 0.0);
  // Once the wall no longer blocks (the drone beyond its end on the goal side), the latch forgets it.
  drone.position_W = Eigen::Vector3d(4.5, 0.0, 1.0);
  field.track(drone, target, {wall_seen_from(Eigen::Vector3d(-1.0, 0.0, 1.0))}, &latch);
  EXPECT_EQ(latch.find("wall"), 0);
}

}  // namespace
