// ControllerCore's formation-slot reference (setSlot): in TRACK the field attracts to the slot and
// matches its velocity, the drone faces the target, a stale slot holds with avoidance, clearSlot goes
// back to the standoff point; closed loop on the emulated dynamics: the drone tracks a slot that
// circles a walking target.
#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>

using namespace pf_tracker;

namespace {
ControllerConfig config() {
  ControllerConfig c;
  c.mapping.kind = MappingKind::Model;
  c.field = recommendedFieldConfig(MappingKind::Model);
  c.geofence.min_W = Eigen::Vector3d(-6.0, -6.0, 0.0);
  c.geofence.max_W = Eigen::Vector3d(6.0, 6.0, 3.0);
  c.require_obstacles = false;
  return c;
}

void toTrack(ControllerCore& core, const DroneState& d, const TargetState& tg, double t) {
  core.setOwnState(d, t);
  core.setTarget(tg, t);
  core.setNavdata(90.0, FlightState::Landed, t);
  ASSERT_TRUE(core.request(ModeRequest::Takeoff, t).accepted);
  core.setNavdata(90.0, FlightState::Hovering, t);
  core.step(t);
  ASSERT_EQ(core.mode(), MissionMode::Hover);
  ASSERT_TRUE(core.request(ModeRequest::Track, t).accepted);
}
}  // namespace

TEST(ControllerSlot, AttractsToTheSlotMatchesItsVelocityAndFacesTheTarget) {
  ControllerCore core(config());
  DroneState d;
  d.position_W = Eigen::Vector3d(0.0, -2.0, 1.2);
  d.yaw_rad = 0.0;  // not facing the target (which is at +y)
  TargetState tg;
  tg.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  tg.velocity_W = Eigen::Vector3d(0.3, 0.0, 0.0);
  toTrack(core, d, tg, 0.0);
  SlotReference slot;
  slot.position_W = Eigen::Vector3d(1.5, 0.0, 1.5);  // the slot east of the target, not the standoff point
  slot.velocity_W = Eigen::Vector3d(0.3, 0.4, 0.0);
  core.setSlot(slot, 0.0);
  const ControlStep st = core.step(0.01);
  ASSERT_TRUE(st.computed) << st.hold_reason;
  EXPECT_TRUE(st.following_slot);
  // The field acts where the slot will be when the command does (the mocap sample's 0.01 s age plus
  // the predictor's latency ahead, MappingConfig::predict_position).
  const double horizon_s = 0.01 + st.mapping.model.latency_s;
  EXPECT_TRUE(st.field.goal_W.isApprox(slot.position_W + horizon_s * slot.velocity_W, 1e-12))
      << st.field.goal_W.transpose();
  EXPECT_TRUE(st.field.v_feedforward_W.isApprox(slot.velocity_W, 1e-12)) << st.field.v_feedforward_W.transpose();
  // Faces the target, not the slot (from the predicted position: at rest it moved by micrometres).
  EXPECT_NEAR(st.field.yaw_reference_rad, std::atan2(2.0, 0.0), 1e-4);
  EXPECT_GT(st.mapping.command.angular_z, 0.0);  // turning CCW toward the target
  EXPECT_GT(st.field.v_command_W.x(), 0.0);  // toward the slot
}

TEST(ControllerSlot, StaleSlotHoldsWithAvoidanceAndClearGoesBackToStandoff) {
  ControllerCore core(config());
  DroneState d;
  d.position_W = Eigen::Vector3d(-2.0, 0.0, 1.2);
  TargetState tg;
  tg.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  toTrack(core, d, tg, 0.0);
  SlotReference slot;
  slot.position_W = Eigen::Vector3d(0.0, 1.5, 1.2);
  core.setSlot(slot, 0.0);
  core.setOwnState(d, 0.5);
  core.setTarget(tg, 0.5);
  core.setNavdata(90.0, FlightState::Hovering, 0.5);
  ControlStep st = core.step(0.5);  // slot 0.5 s old > 0.3 s
  ASSERT_TRUE(st.computed);
  EXPECT_NE(st.degraded_reason.find("formation slot stale"), std::string::npos) << st.degraded_reason;
  EXPECT_FALSE(st.following_slot);
  core.clearSlot();
  st = core.step(0.5);
  ASSERT_TRUE(st.computed);
  EXPECT_TRUE(st.degraded_reason.empty()) << st.degraded_reason;
  EXPECT_FALSE(st.following_slot);
  EXPECT_NEAR((st.field.goal_W - tg.position_W).head<2>().norm(), core.config().field.standoff_radius_m, 1e-9);
}

TEST(ControllerSlot, NonFiniteSlotIsRejectedNamed) {
  ControllerCore core(config());
  DroneState d;
  d.position_W = Eigen::Vector3d(-2.0, 0.0, 1.2);
  TargetState tg;
  toTrack(core, d, tg, 0.0);
  SlotReference slot;
  slot.velocity_W.y() = std::nan("");
  core.setSlot(slot, 0.0);
  const ControlStep st = core.step(0.01);
  EXPECT_FALSE(st.computed);
  EXPECT_NE(st.hold_reason.find("slot velocity_W"), std::string::npos) << st.hold_reason;
  EXPECT_TRUE(st.mapping.command.isHover());
}

TEST(ControllerSlot, ClosedLoopTracksASlotCirclingAMovingTarget) {
  // The slot circles the target (which walks +x at 0.2 m/s, staying inside the geofence) at 1.5 m, 0.3 rad/s: the drone must hold
  // the slot (position and velocity) within a few cm, facing the target, through a 0.1 s command latency.
  const ControllerConfig c = config();
  ControllerCore core(c);
  DroneDynamics dyn(DynamicsParams(), c.mapping.limits);
  DynamicsState s0;
  s0.position_W = Eigen::Vector3d(-3.0, -1.0, 1.2);
  dyn.reset(s0);
  dyn.setHover();
  auto targetAt = [](double t) {
    TargetState tg;
    tg.position_W = Eigen::Vector3d(-2.0 + 0.2 * t, 0.0, 1.0);
    tg.velocity_W = Eigen::Vector3d(0.2, 0.0, 0.0);
    return tg;
  };
  const double r = 1.5, w = 0.3;
  auto slotAt = [&](double t) {
    const TargetState tg = targetAt(t);
    SlotReference sr;
    const double a = w * t;
    sr.position_W = tg.position_W + r * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    sr.position_W.z() = 1.2;
    sr.velocity_W = tg.velocity_W + r * w * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
    return sr;
  };
  auto own = [&]() {
    DroneState d;
    d.position_W = dyn.state().position_W;
    d.velocity_W = dyn.state().velocity_W;
    d.yaw_rad = dyn.state().yaw_rad;
    return d;
  };
  toTrack(core, own(), targetAt(0.0), 0.0);
  std::deque<std::pair<double, CommandFractions>> in_flight;
  double worst_late = 0.0, worst_yaw = 0.0;
  for (int k = 0; k < 1000; ++k) {  // 20 s at 50 Hz
    const double t = 0.02 * k;
    core.setOwnState(own(), t);
    core.setTarget(targetAt(t), t);
    core.setSlot(slotAt(t), t);
    core.setNavdata(90.0, FlightState::Hovering, t);
    const ControlStep st = core.step(t);
    ASSERT_TRUE(st.computed) << st.hold_reason;
    ASSERT_TRUE(st.degraded_reason.empty()) << st.degraded_reason;
    in_flight.emplace_back(t + 0.1, st.mapping.command);
    if (t >= 10.0) {
      worst_late = std::max(worst_late, (dyn.state().position_W - slotAt(t).position_W).norm());
      const Eigen::Vector3d to = targetAt(t).position_W - dyn.state().position_W;
      worst_yaw = std::max(worst_yaw, std::abs(wrapAngle(std::atan2(to.y(), to.x()) - dyn.state().yaw_rad)));
    }
    for (int j = 0; j < 10; ++j) {
      const double tj = t + 0.002 * j;
      while (!in_flight.empty() && in_flight.front().first <= tj + 1e-12) {
        if (in_flight.front().second.isHover()) dyn.setHover(); else dyn.setCommand(in_flight.front().second);
        in_flight.pop_front();
      }
      dyn.step(0.002);
    }
  }
  EXPECT_LT(worst_late, 0.15) << "slot error after 10 s";
  // The yaw loop is proportional (no feed-forward of the bearing rate): circling at 0.3 rad/s it lags
  // by about rate / yaw_gain plus rate * latency, ~0.2 rad; a drone that does not face the target is > 1 rad off.
  EXPECT_LT(worst_yaw, 0.3) << "heading error toward the target after 10 s [rad]";
  std::printf("closed loop on a circling slot: worst slot error %.3f m, worst heading error %.3f rad\n", worst_late,
              worst_yaw);
}
