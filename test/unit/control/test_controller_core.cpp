// ControllerCore: modes + field + geofence + mapping, closed around the emulated dynamics
// (DroneDynamics) with a command latency, without ROS.
#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/sim/closed_loop_sim.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"
#include "pf_tracker/core/control/frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <random>

using namespace pf_tracker;

namespace {

constexpr double kDt = 0.02;  // 50 Hz control, like a mocap-driven loop

ControllerConfig baseConfig(MappingKind kind = MappingKind::Model) {
  ControllerConfig c;
  c.mapping.kind = kind;
  c.field = recommendedFieldConfig(kind);
  c.geofence.min_W = Eigen::Vector3d(-6.0, -4.0, 0.0);
  c.geofence.max_W = Eigen::Vector3d(6.0, 4.0, 3.0);
  return c;
}

/// A drone, its controller and a static or moving target, stepped together.
struct Loop {
  explicit Loop(const ControllerConfig& c, const Eigen::Vector3d& start_W, double start_yaw_rad = 0.0)
      : core(c), dyn(DynamicsParams(), c.mapping.limits) {
    DynamicsState s;
    s.position_W = start_W;
    s.yaw_rad = start_yaw_rad;
    dyn.reset(s);
    core.setNavdata(90.0, FlightState::Landed, t);
    feed();
  }
  void feed() {
    DroneState d;
    d.position_W = dyn.state().position_W;
    d.velocity_W = dyn.state().velocity_W;
    d.yaw_rad = dyn.state().yaw_rad;
    if (!freeze_own) frozen_own = d;
    if (own_fresh) core.setOwnState(freeze_own ? frozen_own : d, t);
    // The navdata's body-frame velocity, for the odometry cross-check (always the truth).
    const double c = std::cos(d.yaw_rad), sn = std::sin(d.yaw_rad);
    core.setNavdataVelocity(Eigen::Vector2d(c * d.velocity_W.x() + sn * d.velocity_W.y(),
                                            -sn * d.velocity_W.x() + c * d.velocity_W.y()), t);
    if (target_fresh) core.setTarget(target, t);
    core.setObstacles(obstacles(), t);
    core.setNavdata(90.0, flight, t);
  }
  std::vector<ObstacleSample> obstacles() const {
    std::vector<ObstacleSample> out;
    out = extra_obstacles;
    if (!has_obstacle) return out;
    Eigen::Vector3d d = dyn.state().position_W - obstacle_W;
    d.z() = 0.0;
    ObstacleSample o;
    o.id = "pillar";
    o.normal_W = d.normalized();
    o.clearance_m = d.norm() - obstacle_radius_m - 0.3;
    o.nearest_point_W = obstacle_W + obstacle_radius_m * o.normal_W;
    out.push_back(o);
    return out;
  }
  ControlStep tick() {
    feed();
    ControlStep s = core.step(t);
    latency.push_back(s.mapping.command);
    if (latency.size() > 5) latency.pop_front();  // 100 ms at 50 Hz
    const CommandFractions& c = latency.front();
    if (c.isHover()) dyn.setHover(); else dyn.setCommand(c);
    for (int i = 0; i < 4; ++i) dyn.step(kDt / 4);
    t += kDt;
    target.position_W += kDt * target.velocity_W;
    return s;
  }
  void takeoffToHover() {
    ASSERT_TRUE(core.request(ModeRequest::Takeoff, t).accepted);
    flight = FlightState::Hovering;
    tick();
    ASSERT_EQ(core.mode(), MissionMode::Hover);
  }
  ControllerCore core;
  DroneDynamics dyn;
  std::deque<CommandFractions> latency;
  TargetState target;
  FlightState flight = FlightState::Landed;
  bool own_fresh = true, target_fresh = true, has_obstacle = false;
  bool freeze_own = false;  // the mocap pose stuck (stamps still fresh)
  std::vector<ObstacleSample> extra_obstacles;  // given as they are, every tick
  DroneState frozen_own;
  Eigen::Vector3d obstacle_W = Eigen::Vector3d::Zero();
  double obstacle_radius_m = 0.25;
  double t = 100.0;
};

double horizontalDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::hypot(a.x() - b.x(), a.y() - b.y());
}

}  // namespace

TEST(ControllerCore, LandedSendsZeroAndTrackIsRefused) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  const ControlStep s = l.tick();
  EXPECT_EQ(s.mode, MissionMode::Landed);
  EXPECT_TRUE(s.mapping.command.isHover());
  EXPECT_FALSE(s.hold_reason.empty());
  const Transition t = l.core.request(ModeRequest::Track, l.t);
  EXPECT_FALSE(t.accepted);
  EXPECT_EQ(l.core.lastRefusal(), t.reason);
}

TEST(ControllerCore, TracksStaticTargetToStandoffForBothMappings) {
  for (MappingKind kind : {MappingKind::Model, MappingKind::Paper}) {
    Loop l(baseConfig(kind), Eigen::Vector3d(-4.2, 0.0, 1.0));
    l.takeoffToHover();
    ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
    double closest = 1e9;
    for (int k = 0; k < 20.0 / kDt; ++k) {
      const ControlStep s = l.tick();
      ASSERT_TRUE(s.computed) << s.hold_reason;
      closest = std::min(closest, horizontalDistance(l.dyn.state().position_W, l.target.position_W));
    }
    const double final_distance = horizontalDistance(l.dyn.state().position_W, l.target.position_W);
    EXPECT_NEAR(final_distance, 1.0, 0.1) << toString(kind);
    EXPECT_GT(closest, 0.5) << toString(kind);
  }
}

// The step reports the field's gains in use: lambda1 3 and the approach 1.4 m/s^2 on the nominal
// model (0.1 s latency + 0.1 s lag), lambda1 2.5 when the model in use says the loop is slow (0.3 s
// latency + 0.1 s lag = 0.4 s); 0 before anything is computed.
TEST(ControllerCore, StepReportsTheFieldGainsOfTheModelInUse) {
  for (double horizon_s : {0.1, 0.3}) {
    ControllerConfig c = baseConfig();
    c.mapping.identify = false;
    c.identify_after_takeoff = false;
    c.mapping.prediction_horizon_s = horizon_s;
    Loop l(c, Eigen::Vector3d(-4.2, 0.0, 1.0));
    EXPECT_EQ(l.tick().field_lambda1_per_s, 0.0);  // landed: not computed
    l.takeoffToHover();
    ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
    const ControlStep s = l.tick();
    ASSERT_TRUE(s.computed) << s.hold_reason;
    EXPECT_NEAR(s.field_lambda1_per_s, horizon_s < 0.2 ? 3.0 : 2.5, 1e-9) << horizon_s;
    EXPECT_NEAR(s.field_approach_accel_mps2, 1.4, 1e-9) << horizon_s;
  }
}

// The approach brakes on what the trim leaves (MappingConfig::approach_counts_trim): after a hover
// under 2 deg of trim on roll and pitch, TRACK toward a target along the trim's push plans with
// 1.4 x (1 - |b| / full-tilt deceleration) m/s^2, toward one against it with the whole 1.4 m/s^2.
TEST(ControllerCore, TheApproachBrakesOnWhatTheTrimLeaves) {
  for (double side : {1.0, -1.0}) {
    ControllerConfig c = baseConfig();
    c.mapping.identify = false;
    c.identify_after_takeoff = false;
    Loop l(c, Eigen::Vector3d(0.0, 0.0, 1.0));
    DynamicsParams trimmed;
    trimmed.trim_roll_rad = trimmed.trim_pitch_rad = 2.0 * M_PI / 180.0;
    l.dyn = DroneDynamics(trimmed, c.mapping.limits);
    l.target.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);  // (not tracked yet)
    l.takeoffToHover();
    ControlStep s;
    for (int k = 0; k < 15.0 / kDt; ++k) s = l.tick();
    const Eigen::Vector2d b = s.mapping.model.bias_mps2_W.head<2>();
    ASSERT_GT(b.norm(), 0.4) << "the trim was not estimated in the hover";
    const Eigen::Vector2d way = side * b.normalized();
    l.target.position_W = l.dyn.state().position_W + Eigen::Vector3d(4.2 * way.x(), 4.2 * way.y(), 0.0);
    ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
    l.tick();
    s = l.tick();  // the way to the goal of the first TRACK step
    ASSERT_TRUE(s.computed) << s.hold_reason;
    const double full_tilt = c.mapping.drag_per_s * c.mapping.thrust_speed_mps * std::sin(c.mapping.limits.euler_angle_max_rad);
    const double expected = side > 0.0 ? 1.4 * (1.0 - s.mapping.model.bias_mps2_W.norm() / full_tilt) : 1.4;
    std::printf("trim |b| %.3f m/s^2, way %s it: approach %.3f m/s^2 (expected %.3f)\n", b.norm(),
                side > 0.0 ? "along" : "against", s.field_approach_accel_mps2, expected);
    EXPECT_NEAR(s.field_approach_accel_mps2, expected, 0.02) << side;
  }
}

// "Always facing the target" (the paper's experiment 3), judged on the true heading of the emulated
// dynamics, from starts that do not face it: turned away, and sideways on either side.
TEST(ControllerCore, TurnsToFaceTheTargetFromAStartThatDoesNotFaceIt) {
  for (MappingKind kind : {MappingKind::Model, MappingKind::Paper}) {
    for (double start_yaw : {M_PI, M_PI / 2, -M_PI / 2}) {
      Loop l(baseConfig(kind), Eigen::Vector3d(-4.2, 0.0, 1.0), start_yaw);
      l.takeoffToHover();
      ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
      auto trueYawError = [&l] {
        const Eigen::Vector3d to_target = l.target.position_W - l.dyn.state().position_W;
        return std::abs(wrapAngle(std::atan2(to_target.y(), to_target.x()) - l.dyn.state().yaw_rad));
      };
      const double start_error = trueYawError();
      ASSERT_GT(start_error, M_PI / 2 - 0.01) << "the start must not face the target";
      double worst_late_error = 0.0;
      for (int k = 0; k < 10.0 / kDt; ++k) {
        ASSERT_TRUE(l.tick().computed);
        if (k * kDt >= 6.0) worst_late_error = std::max(worst_late_error, trueYawError());
      }
      EXPECT_LT(worst_late_error, 3.0 * M_PI / 180.0) << toString(kind) << " from yaw " << start_yaw;
      EXPECT_NEAR(horizontalDistance(l.dyn.state().position_W, l.target.position_W), 1.0, 0.1) << toString(kind);
    }
  }
}

TEST(ControllerCore, StaleOwnStateGivesZeroAtOnceWithReason) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  for (int k = 0; k < 25; ++k) l.tick();
  l.own_fresh = false;
  // From the first step after the stale limit (0.2 s) the field no longer steers: the navdata brake,
  // then the all-zero command (the firmware's hover) once the speed is down.
  bool hold_seen = false, zero_seen = false;
  for (int k = 0; k < 60; ++k) {
    const ControlStep s = l.tick();
    if (!s.hold_reason.empty()) {
      hold_seen = true;
      EXPECT_NE(s.hold_reason.find("own odom stale"), std::string::npos) << s.hold_reason;
      EXPECT_FALSE(s.computed);
      EXPECT_TRUE(s.mapping.command.isHover() || s.navdata_brake) << "a command that is neither zero nor the brake";
      if (s.mapping.command.isHover()) zero_seen = true;
      if (zero_seen) {
        EXPECT_TRUE(s.mapping.command.isHover()) << "the brake came back after the hand-over";
      }
    }
  }
  EXPECT_TRUE(hold_seen);
  EXPECT_TRUE(zero_seen);
  EXPECT_EQ(l.core.mode(), MissionMode::Track);
}

namespace {
/// Flies TRACK toward a far target until cruising at >= speed, then the own state stops; returns the
/// true path flown from that moment until the drone stands (< 0.05 m/s).
double stopPathAfterOwnLoss(bool navdata_brake, double speed_mps, double* peak_tilt_fraction) {
  ControllerConfig c = baseConfig();
  c.navdata_brake = navdata_brake;
  c.own_stale_after_s = 0.04;  // a known mocap rate: 3 missed 120 Hz frames + 10 ms
  Loop l(c, Eigen::Vector3d(-5.0, 0.0, 1.0));
  l.target.position_W = Eigen::Vector3d(5.5, 0.0, 1.0);
  l.takeoffToHover();
  EXPECT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  for (int k = 0; k < 300 && l.dyn.state().velocity_W.norm() < speed_mps; ++k) l.tick();
  EXPECT_GE(l.dyn.state().velocity_W.norm(), speed_mps);
  l.own_fresh = false;
  double path = 0.0;
  *peak_tilt_fraction = 0.0;
  Eigen::Vector3d last = l.dyn.state().position_W;
  for (int k = 0; k < 250 && (k < 5 || l.dyn.state().velocity_W.norm() > 0.05); ++k) {
    const ControlStep s = l.tick();
    if (!s.hold_reason.empty()) {
      *peak_tilt_fraction = std::max(*peak_tilt_fraction, std::abs(s.mapping.command.linear_x));
    }
    if (s.navdata_brake) {
      // the brake opposes the drone's velocity, in its body frame
      EXPECT_LT(s.mapping.command.linear_x * l.dyn.state().velocity_W.x(), 0.0);
    }
    path += (l.dyn.state().position_W - last).norm();
    last = l.dyn.state().position_W;
  }
  return path;
}
}  // namespace

TEST(ControllerCore, NavdataBrakeShortensTheStopAfterAnOwnStateLoss) {
  double tilt_brake = 0.0, tilt_none = 0.0;
  const double with_brake = stopPathAfterOwnLoss(true, 1.0, &tilt_brake);
  const double firmware_only = stopPathAfterOwnLoss(false, 1.0, &tilt_none);
  std::printf("stop path from 1 m/s after an own-state loss: %.2f m with the navdata brake, %.2f m firmware hover only\n",
              with_brake, firmware_only);
  EXPECT_GT(tilt_brake, 0.9) << "the brake tilts fully at 1 m/s";
  EXPECT_EQ(tilt_none, 0.0) << "without it the command is all zero";
  EXPECT_LT(with_brake, firmware_only - 0.15);
  EXPECT_LT(with_brake, 0.6);
}

TEST(ControllerCore, StuckMocapPoseIsCaughtByTheOdometryCrosscheckHoversAndLands) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.target.position_W = Eigen::Vector3d(3.0, 0.0, 1.0);
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  // Fly toward the far target until cruising, then the pose freezes with fresh stamps.
  for (int k = 0; k < 200 && l.dyn.state().velocity_W.norm() < 0.8; ++k) l.tick();
  ASSERT_GT(l.dyn.state().velocity_W.norm(), 0.8);
  l.freeze_own = true;
  const double t_fault = l.t;
  double hover_at = -1.0, landing_at = -1.0;
  for (int k = 0; k < 300 && landing_at < 0.0; ++k) {
    const ControlStep s = l.tick();
    if (hover_at < 0.0 && !s.hold_reason.empty()) {
      hover_at = s.stamp_s - t_fault;
      EXPECT_NE(s.hold_reason.find("mocap disagrees"), std::string::npos) << s.hold_reason;
      EXPECT_TRUE(s.mapping.command.isHover() || s.navdata_brake);
      EXPECT_FALSE(s.own_state_ok);
      EXPECT_EQ(l.core.failsafe(s).rfind("hover: mocap disagrees", 0), 0u) << l.core.failsafe(s);
    }
    if (s.mode == MissionMode::Landing && landing_at < 0.0) {
      landing_at = s.stamp_s - t_fault;
      EXPECT_EQ(l.core.failsafe(s).rfind("land: failsafe: mocap disagrees", 0), 0u) << l.core.failsafe(s);
    }
  }
  ASSERT_GT(hover_at, 0.0) << "a stuck pose at cruise speed was never caught";
  EXPECT_LT(hover_at, 0.5);
  ASSERT_GT(landing_at, 0.0) << "never landed";
  EXPECT_NEAR(landing_at - hover_at, l.core.config().mission.own_lost_land_after_s, 0.05);
  std::printf("stuck pose at %.2f m/s: own hover after %.2f s, LANDING %.2f s later\n", 0.8, hover_at,
              landing_at - hover_at);
  // The failsafe stays visible on the ground until the operator takes off again.
  l.flight = FlightState::Landed;
  ControlStep down;
  for (int k = 0; k < 20; ++k) down = l.tick();
  ASSERT_EQ(down.mode, MissionMode::Landed);
  EXPECT_EQ(l.core.failsafe(down).rfind("land: ", 0), 0u) << l.core.failsafe(down);
  l.freeze_own = false;
  l.takeoffToHover();
  EXPECT_EQ(l.core.failsafe(l.tick()), "") << "cleared by the accepted TAKEOFF";
}

TEST(ControllerCore, SustainedInfeasibilitySuspendsTrackingIntoAHoldThatStillAvoids) {
  Loop l(baseConfig(), Eigen::Vector3d(0.0, 0.0, 1.0));
  l.target.position_W = Eigen::Vector3d(3.0, 0.0, 1.0);
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  for (int k = 0; k < 10; ++k) l.tick();
  // Two walls closing in from both sides, each already inside the margin: no velocity can move away
  // from both, the filter is infeasible on every step.
  for (int side : {-1, 1}) {
    ObstacleSample o;
    o.id = side < 0 ? "wall:left" : "wall:right";
    o.normal_W = Eigen::Vector3d(0.0, -side, 0.0);
    o.clearance_m = 0.05;
    o.nearest_point_W = Eigen::Vector3d(0.0, 0.3 * side, 1.0);
    l.extra_obstacles.push_back(o);
  }
  double infeasible_from = -1.0, hold_at = -1.0;
  for (int k = 0; k < 100 && hold_at < 0.0; ++k) {
    const ControlStep s = l.tick();
    if (infeasible_from < 0.0 && s.safety.status == SafetyStatus::Infeasible) infeasible_from = s.stamp_s;
    if (s.degraded_reason.find("safety filter infeasible") != std::string::npos) {
      hold_at = s.stamp_s;
      EXPECT_EQ(l.core.failsafe(s).rfind("hold: safety filter infeasible", 0), 0u) << l.core.failsafe(s);
      EXPECT_TRUE(s.computed) << "the hold still computes and filters (not the firmware hover)";
      EXPECT_EQ(s.mode, MissionMode::Track) << "the mode stays TRACK: tracking resumes by itself";
    }
  }
  ASSERT_GT(infeasible_from, 0.0) << "the squeeze never made the filter infeasible";
  ASSERT_GT(hold_at, 0.0) << "tracking was never suspended";
  EXPECT_NEAR(hold_at - infeasible_from, l.core.config().infeasible_hold_after_s, 0.05);
  // The walls go: after infeasible_release_after_s of feasible steps it tracks again.
  l.extra_obstacles.clear();
  double resumed_at = -1.0;
  for (int k = 0; k < 150 && resumed_at < 0.0; ++k) {
    const ControlStep s = l.tick();
    if (s.degraded_reason.empty()) {
      resumed_at = s.stamp_s;
      EXPECT_EQ(l.core.failsafe(s), "");
    }
  }
  ASSERT_GT(resumed_at, 0.0) << "tracking never resumed";
  EXPECT_NEAR(resumed_at - hold_at, l.core.config().infeasible_release_after_s, 0.1);
}

TEST(ControllerCore, StaleTargetInTrackHoldsTheLastGoalAndStillAvoids) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  for (int k = 0; k < 6.0 / kDt; ++k) l.tick();  // settled at the standoff
  const Eigen::Vector3d settled = l.dyn.state().position_W;
  l.target_fresh = false;
  ControlStep s;
  for (int k = 0; k < 20; ++k) s = l.tick();  // 0.4 s > 0.3 s
  EXPECT_TRUE(s.hold_reason.empty()) << s.hold_reason;
  EXPECT_TRUE(s.computed);
  EXPECT_NE(s.degraded_reason.find("target odom stale"), std::string::npos) << s.degraded_reason;
  EXPECT_EQ(l.core.mode(), MissionMode::Track);
  // An obstacle drifts onto the hold point: the drone gets out of its way (the filter is still on).
  l.has_obstacle = true;
  l.obstacle_W = settled + Eigen::Vector3d(1.2, 0.0, 0.0);
  double min_clearance = 1e9;
  for (int k = 0; k < 4.0 / kDt; ++k) {
    l.obstacle_W.x() -= 0.5 * kDt;  // 0.5 m/s toward the drone (the test's sample has no velocity: static row)
    s = l.tick();
    min_clearance = std::min(min_clearance, horizontalDistance(l.dyn.state().position_W, l.obstacle_W) - 0.55);
  }
  EXPECT_TRUE(s.computed);
  EXPECT_GT(min_clearance, 0.3);  // moved away: never touched
}

TEST(ControllerCore, NaNObstacleIsRejectedNotFlown) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.takeoffToHover();
  std::vector<ObstacleSample> bad(1);
  bad[0].clearance_m = std::numeric_limits<double>::quiet_NaN();
  l.core.setObstacles(bad, l.t);
  const ControlStep s = l.core.step(l.t);
  EXPECT_FALSE(s.computed);
  EXPECT_TRUE(s.mapping.command.isHover());
  EXPECT_NE(s.hold_reason.find("rejected input"), std::string::npos) << s.hold_reason;
}

TEST(ControllerCore, NaNOwnStateIsRejected) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.takeoffToHover();
  DroneState d;
  d.position_W.x() = std::numeric_limits<double>::quiet_NaN();
  l.core.setOwnState(d, l.t);
  const ControlStep s = l.core.step(l.t);
  EXPECT_TRUE(s.mapping.command.isHover());
  EXPECT_EQ(s.hold_reason, "own odom not finite");
}

TEST(ControllerCore, HoverHoldsThePointWhereItWasAsked) {
  Loop l(baseConfig(), Eigen::Vector3d(-4.2, 0.0, 1.0));
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  for (int k = 0; k < 40; ++k) l.tick();  // moving toward the target now
  ASSERT_GT(l.dyn.state().velocity_W.norm(), 0.3);
  const Eigen::Vector3d asked_at = l.dyn.state().position_W;
  ASSERT_TRUE(l.core.request(ModeRequest::Hover, l.t).accepted);
  for (int k = 0; k < 10.0 / kDt; ++k) l.tick();
  Eigen::Vector3d hold;
  ASSERT_TRUE(l.core.holdPoint(&hold, nullptr));
  EXPECT_LT((hold - asked_at).norm(), 0.05);  // the last mocap sample before the request
  EXPECT_LT((l.dyn.state().position_W - asked_at).norm(), 0.6);  // braked and came back
  EXPECT_LT(l.dyn.state().velocity_W.norm(), 0.1);
}

TEST(ControllerCore, TargetOutsideTheGeofenceIsNotFollowedOut) {
  ControllerConfig c = baseConfig();
  Loop l(c, Eigen::Vector3d(0.0, 0.0, 1.0));
  l.target.position_W = Eigen::Vector3d(2.0, 0.0, 1.0);
  l.target.velocity_W = Eigen::Vector3d(1.0, 0.0, 0.0);  // walks out through the +x wall at 6 m
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  double max_x = -1e9;
  bool limited = false;
  for (int k = 0; k < 20.0 / kDt; ++k) {
    const ControlStep s = l.tick();
    limited = limited || s.geofence_limited;
    max_x = std::max(max_x, l.dyn.state().position_W.x());
  }
  EXPECT_TRUE(limited);
  EXPECT_LT(max_x, c.geofence.max_W.x());
  EXPECT_GT(max_x, c.geofence.max_W.x() - 1.0);  // it did follow up to the fence
}

TEST(ControllerCore, ObstacleOnTheLineIsPassedWithClearance) {
  Loop l(baseConfig(), Eigen::Vector3d(-5.2, 0.0, 1.0));
  l.has_obstacle = true;
  l.obstacle_W = Eigen::Vector3d(-2.6, 0.0, 1.0);  // exactly on the line drone -> target
  l.takeoffToHover();
  ASSERT_TRUE(l.core.request(ModeRequest::Track, l.t).accepted);
  double min_center = 1e9;
  for (int k = 0; k < 25.0 / kDt; ++k) {
    l.tick();
    min_center = std::min(min_center, horizontalDistance(l.dyn.state().position_W, l.obstacle_W));
  }
  EXPECT_GT(min_center, l.obstacle_radius_m + 0.3);  // never touched
  EXPECT_NEAR(horizontalDistance(l.dyn.state().position_W, l.target.position_W), 1.0, 0.15);
}

TEST(ControllerCore, LowBatteryLandsAndSendsLand) {
  Loop l(baseConfig(), Eigen::Vector3d(0.0, 0.0, 1.0));
  l.takeoffToHover();
  l.core.setNavdata(15.0, FlightState::Hovering, l.t);
  const ControlStep s = l.core.step(l.t);
  EXPECT_EQ(s.mode, MissionMode::Landing);
  EXPECT_EQ(s.transition.action, DriverAction::Land);
  EXPECT_TRUE(s.mapping.command.isHover());
}

TEST(ControllerCore, ReconfigureRejectsBadGainsAndKeepsOld) {
  Loop l(baseConfig(), Eigen::Vector3d(0.0, 0.0, 1.0));
  FieldConfig f = l.core.config().field;
  const double before = f.lambda1_per_s;
  f.lambda1_per_s = -1.0;
  EXPECT_THROW(l.core.reconfigure(f, l.core.config().mapping), std::invalid_argument);
  EXPECT_EQ(l.core.config().field.lambda1_per_s, before);
  f.lambda1_per_s = 1.0;
  MappingConfig m = l.core.config().mapping;
  m.kind = MappingKind::Paper;
  l.core.reconfigure(f, m);
  EXPECT_EQ(l.core.config().mapping.kind, MappingKind::Paper);
}

TEST(ControllerCore, MissingObstaclesHoldWhenRequired) {
  ControllerConfig c = baseConfig();
  ControllerCore core(c);
  DroneState d;
  d.position_W = Eigen::Vector3d(0, 0, 1);
  core.setOwnState(d, 1.0);
  core.setNavdata(90.0, FlightState::Landed, 1.0);
  ASSERT_TRUE(core.request(ModeRequest::Takeoff, 1.0).accepted);
  core.setNavdata(90.0, FlightState::Hovering, 1.0);
  const ControlStep s = core.step(1.0);
  EXPECT_EQ(s.mode, MissionMode::Hover);
  EXPECT_EQ(s.hold_reason, "obstacles never received");
}

TEST(ControllerCore, KeepOutBarrierLimitsClosingSpeed) {
  const Eigen::Vector3d target(0, 0, 1), tv(0, 0, 0);
  bool limited = true;
  // far away: untouched
  Eigen::Vector3d v = limitTargetApproach(Eigen::Vector3d(-3, 0, 1), Eigen::Vector3d(2, 0, 0), target, tv, 0.6, 2.0,
                                          &limited);
  EXPECT_FALSE(limited);
  EXPECT_DOUBLE_EQ(v.x(), 2.0);
  // 1 m away, closing at 2 m/s: limited to 2 * 0.4 = 0.8 m/s, the tangential part kept
  v = limitTargetApproach(Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d(2, 0.5, 0), target, tv, 0.6, 2.0, &limited);
  EXPECT_TRUE(limited);
  EXPECT_NEAR(v.x(), 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(v.y(), 0.5);
  // the target walks at the hovering drone at 1 m/s: the drone is sent backwards
  v = limitTargetApproach(Eigen::Vector3d(-0.8, 0, 1), Eigen::Vector3d::Zero(), target, Eigen::Vector3d(-1, 0, 0), 0.6,
                          2.0, &limited);
  EXPECT_TRUE(limited);
  EXPECT_LT(v.x(), -0.5);
}

// Property: a point moving with the barrier-limited velocity never enters the keep-out, whatever is asked.
TEST(ControllerCore, KeepOutBarrierIsNeverEntered) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Vector3d p(-2.0, 0.5, 1.0), t(0, 0, 1);
  double closest = 1e9;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d tv(u(rng), u(rng), 0.0);
    const Eigen::Vector3d want = 3.0 * Eigen::Vector3d(u(rng), u(rng), 0.0);
    p += 0.005 * limitTargetApproach(p, want, t, tv, 0.6, 2.0);
    t += 0.005 * tv;
    closest = std::min(closest, std::hypot(p.x() - t.x(), p.y() - t.y()));
  }
  EXPECT_GT(closest, 0.55);
}

TEST(ControllerCore, HoveringDroneKeepsItsOwnTargetOut) {
  // A hovering drone's own target (a person) walks straight at it: the map leaves the target out of
  // this drone's obstacles (it is the one tracking it), so the keep-out must hold in HOVER too, also
  // while the drone flies its identification manoeuvre (first along +x, toward the person: closing at
  // 2 m/s) and when the person walks faster than the linear limit alone could brake for.
  for (bool flight : {true, false}) {
    for (double walk : {1.0, 1.5}) {
      ControllerConfig c = baseConfig();
      c.identify_after_takeoff = flight;
      Loop l(c, Eigen::Vector3d(0.0, 0.0, 1.0));
      l.target.position_W = Eigen::Vector3d(3.5, 0.0, 1.0);
      l.target.velocity_W = Eigen::Vector3d(-walk, 0.0, 0.0);
      l.takeoffToHover();
      double closest = 1e9;
      for (int k = 0; k < 300; ++k) {
        l.tick();
        if (l.target.position_W.x() < -3.0) l.target.velocity_W.setZero();
        closest = std::min(closest, horizontalDistance(l.dyn.state().position_W, l.target.position_W));
      }
      std::printf("flight %d, person at %.1f m/s: closest %.2f m (keep-out %.2f m)\n", flight, walk, closest,
                  l.core.config().target_keepout_m);
      EXPECT_EQ(l.core.mode(), MissionMode::Hover);
      EXPECT_GT(closest, l.core.config().target_keepout_m - 0.1)
          << "the person walked into the hovering drone: flight " << flight << ", " << walk << " m/s";
    }
  }
}

// The fleet's two-phase mode change asks check() first: it answers exactly what request() would, and
// changes nothing.
TEST(ControllerCore, CheckAnswersLikeRequestWithoutChangingTheMode) {
  Loop loop(baseConfig(), Eigen::Vector3d(-2.0, 0.0, 0.0));
  const Transition track = loop.core.check(ModeRequest::Track, loop.t);
  EXPECT_FALSE(track.accepted);
  EXPECT_NE(track.reason.find("LANDED"), std::string::npos) << track.reason;
  const Transition takeoff = loop.core.check(ModeRequest::Takeoff, loop.t);
  EXPECT_TRUE(takeoff.accepted) << takeoff.reason;
  EXPECT_EQ(takeoff.to, MissionMode::TakingOff);
  EXPECT_EQ(loop.core.mode(), MissionMode::Landed) << "check() must not change the mode";
  EXPECT_EQ(loop.core.lastRefusal(), "") << "check() must not record a refusal";
  const Transition real = loop.core.request(ModeRequest::Takeoff, loop.t);
  EXPECT_EQ(real.accepted, takeoff.accepted);
  EXPECT_EQ(real.to, takeoff.to);
  EXPECT_EQ(loop.core.mode(), MissionMode::TakingOff);
}

// Issue 12: after takeoff a `model` controller flies the identification manoeuvre around the hover
// point until the identifier is confident, then holds the point again; the identified constants are
// then in use. An operator's HOVER ends it where the drone is; `paper` and identify_after_takeoff off
// never fly it.
TEST(ControllerCore, IdentificationFlightAfterTakeoff) {
  // The loop feeds the true velocity, not the mocap filter's: the identifier is told so (with the
  // filter's replica on the commands, the unfiltered truth read as c1 -12 % after the flight).
  ControllerConfig truth_fed = baseConfig();
  truth_fed.mapping.identifier.velocity_filter_jerk_psd = 0.0;
  Loop l(truth_fed, Eigen::Vector3d(-2.0, 0.0, 1.0));
  l.takeoffToHover();
  Eigen::Vector3d hover_W;
  ASSERT_TRUE(l.core.holdPoint(&hover_W, nullptr));
  double farthest = 0.0, flown_s = 0.0;
  ControlStep s;
  for (int k = 0; k < 14.0 / kDt; ++k) {
    s = l.tick();
    ASSERT_TRUE(s.computed) << s.hold_reason;
    if (!s.identifying) break;
    flown_s += kDt;
    farthest = std::max(farthest, (l.dyn.state().position_W - hover_W).head<2>().norm());
    EXPECT_LE(std::abs(l.dyn.state().position_W.z() - hover_W.z()), 0.1);
  }
  std::printf("identification flight: %.1f s, farthest %.2f m from the hover point\n", flown_s, farthest);
  EXPECT_FALSE(s.identifying);
  EXPECT_TRUE(s.identification_done);
  EXPECT_GT(flown_s, 2.0);
  EXPECT_LE(flown_s, l.core.config().maneuver.max_duration_s);
  EXPECT_GT(farthest, 0.2);  // it did fly
  // The reference's reversals at 1 m/s carry the drone ~0.3 m past the amplitude (1.29 m at 1 m).
  EXPECT_LT(farthest, l.core.config().maneuver.amplitude_m + 0.35);
  // The flight ends confident, and the identified model stays in use from there on (the confidence
  // may dip below identify_min_confidence in the hover: identify_release_confidence keeps it).
  int nominal_steps = 0;
  for (int k = 0; k < 3.0 / kDt; ++k) {
    s = l.tick();
    if (!s.mapping.model.identified) ++nominal_steps;
  }
  EXPECT_EQ(nominal_steps, 0);
  EXPECT_NEAR(s.mapping.model.drag_per_s / DynamicsParams().drag_per_s, 1.0, 0.1);
  EXPECT_LT((l.dyn.state().position_W - hover_W).norm(), 0.1);  // back at the hover point

  // HOVER during the flight: it ends, and the drone holds where it was asked.
  Loop h(baseConfig(), Eigen::Vector3d(-2.0, 0.0, 1.0));
  h.takeoffToHover();
  for (int k = 0; k < 1.0 / kDt; ++k) ASSERT_TRUE(h.tick().identifying);
  ASSERT_TRUE(h.core.request(ModeRequest::Hover, h.t).accepted);
  const Eigen::Vector3d asked_at = h.dyn.state().position_W;
  for (int k = 0; k < 4.0 / kDt; ++k) EXPECT_FALSE(h.tick().identifying);
  Eigen::Vector3d held;
  ASSERT_TRUE(h.core.holdPoint(&held, nullptr));
  EXPECT_LT((held - asked_at).norm(), 0.05);
  EXPECT_FALSE(h.tick().identification_done);

  for (bool paper : {true, false}) {
    ControllerConfig c = baseConfig(paper ? MappingKind::Paper : MappingKind::Model);
    c.identify_after_takeoff = paper;  // paper: asked for, but there is nothing to identify for
    Loop n(c, Eigen::Vector3d(-2.0, 0.0, 1.0));
    n.takeoffToHover();
    for (int k = 0; k < 2.0 / kDt; ++k) EXPECT_FALSE(n.tick().identifying);
  }
}
