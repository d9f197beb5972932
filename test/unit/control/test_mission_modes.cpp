#include "pf_tracker/core/control/mission_modes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace pf_tracker;

namespace {

MissionInputs healthy(double now_s = 0.0) {
  MissionInputs in;
  in.now_s = now_s;
  in.own.ok = true;
  in.target.ok = true;
  in.battery_percent = 90.0;
  in.flight = FlightState::Landed;
  in.navdata_ok = true;
  return in;
}

/// Brings a machine to HOVER through a real takeoff.
void toHover(MissionMachine& m, double now_s = 0.0) {
  MissionInputs in = healthy(now_s);
  ASSERT_TRUE(m.request(ModeRequest::Takeoff, in).accepted);
  in.flight = FlightState::Hovering;
  in.now_s += 3.0;
  const Transition t = m.update(in);
  ASSERT_EQ(t.to, MissionMode::Hover);
}

}  // namespace

TEST(MissionModes, StartsLandedAndTakesOff) {
  MissionMachine m;
  EXPECT_EQ(m.mode(), MissionMode::Landed);
  const Transition t = m.request(ModeRequest::Takeoff, healthy());
  EXPECT_TRUE(t.accepted);
  EXPECT_TRUE(t.changed);
  EXPECT_EQ(t.action, DriverAction::Takeoff);
  EXPECT_EQ(m.mode(), MissionMode::TakingOff);
  // still taking off: no change until the drone reports flying
  MissionInputs in = healthy(1.0);
  in.flight = FlightState::TakingOff;
  EXPECT_FALSE(m.update(in).changed);
  in.flight = FlightState::Flying;
  const Transition up = m.update(in);
  EXPECT_TRUE(up.changed);
  EXPECT_EQ(m.mode(), MissionMode::Hover);
}

TEST(MissionModes, TrackWhileLandedIsRefusedWithReason) {
  MissionMachine m;
  const Transition t = m.request(ModeRequest::Track, healthy());
  EXPECT_FALSE(t.accepted);
  EXPECT_EQ(m.mode(), MissionMode::Landed);
  EXPECT_NE(t.reason.find("TRACK refused"), std::string::npos) << t.reason;
  EXPECT_NE(t.reason.find("LANDED"), std::string::npos) << t.reason;
  EXPECT_EQ(m.lastRefusal(), t.reason);
}

TEST(MissionModes, TrackWithoutFreshTargetIsRefused) {
  MissionMachine m;
  toHover(m);
  MissionInputs in = healthy(5.0);
  in.flight = FlightState::Hovering;
  in.target = checkState("target odom", true, 1.0, 5.0, Eigen::Vector3d::Zero(),
                         Eigen::Vector3d::Zero(), 0.2);
  ASSERT_FALSE(in.target.ok);
  const Transition t = m.request(ModeRequest::Track, in);
  EXPECT_FALSE(t.accepted);
  EXPECT_EQ(m.mode(), MissionMode::Hover);
  EXPECT_NE(t.reason.find("target odom stale"), std::string::npos) << t.reason;
  // with a fresh target it is accepted
  in.target.ok = true;
  in.target.reason.clear();
  EXPECT_TRUE(m.request(ModeRequest::Track, in).accepted);
  EXPECT_EQ(m.mode(), MissionMode::Track);
}

TEST(MissionModes, TakeoffRefusedOnLowBatteryStaleStateNoNavdata) {
  MissionMachine m;
  MissionInputs in = healthy();
  in.battery_percent = 22.0;  // below the 25 % takeoff threshold
  Transition t = m.request(ModeRequest::Takeoff, in);
  EXPECT_FALSE(t.accepted);
  EXPECT_NE(t.reason.find("battery"), std::string::npos) << t.reason;

  in = healthy();
  in.own = checkState("own odom", false, 0.0, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.2);
  t = m.request(ModeRequest::Takeoff, in);
  EXPECT_FALSE(t.accepted);
  EXPECT_NE(t.reason.find("own odom never received"), std::string::npos) << t.reason;

  in = healthy();
  in.navdata_ok = false;
  t = m.request(ModeRequest::Takeoff, in);
  EXPECT_FALSE(t.accepted);
  EXPECT_NE(t.reason.find("navdata"), std::string::npos) << t.reason;
  EXPECT_EQ(m.mode(), MissionMode::Landed);
}

TEST(MissionModes, LowBatteryLandsFromEveryAirborneMode) {
  for (MissionMode start : {MissionMode::TakingOff, MissionMode::Hover, MissionMode::Track}) {
    MissionMachine m;
    MissionInputs in = healthy();
    ASSERT_TRUE(m.request(ModeRequest::Takeoff, in).accepted);
    if (start != MissionMode::TakingOff) {
      in.flight = FlightState::Hovering;
      m.update(in);
      if (start == MissionMode::Track) {
        ASSERT_TRUE(m.request(ModeRequest::Track, in).accepted);
      }
    }
    ASSERT_EQ(m.mode(), start);
    in.battery_percent = 19.0;
    const Transition t = m.update(in);
    EXPECT_EQ(m.mode(), MissionMode::Landing) << toString(start);
    EXPECT_EQ(t.action, DriverAction::Land);
    EXPECT_NE(t.reason.find("battery"), std::string::npos);
    in.flight = FlightState::Landed;
    m.update(in);
    EXPECT_EQ(m.mode(), MissionMode::Landed);
  }
}

TEST(MissionModes, UnknownBatteryDoesNotLand) {
  MissionMachine m;
  toHover(m);
  MissionInputs in = healthy(4.0);
  in.flight = FlightState::Hovering;
  in.battery_percent = -1.0;
  m.update(in);
  EXPECT_EQ(m.mode(), MissionMode::Hover);
}

TEST(MissionModes, TakeoffTimeoutLands) {
  MissionConfig cfg;
  cfg.takeoff_timeout_s = 2.0;
  MissionMachine m(cfg);
  MissionInputs in = healthy(10.0);
  ASSERT_TRUE(m.request(ModeRequest::Takeoff, in).accepted);
  in.now_s = 11.0;
  in.flight = FlightState::TakingOff;
  EXPECT_EQ(m.update(in).to, MissionMode::TakingOff);
  in.now_s = 12.5;
  const Transition t = m.update(in);
  EXPECT_EQ(t.to, MissionMode::Landing);
  EXPECT_EQ(t.action, DriverAction::Land);
}

TEST(MissionModes, EmergencyFromAnyModeAndResetOnlyFromEmergency) {
  MissionMachine m;
  MissionInputs in = healthy();
  Transition t = m.request(ModeRequest::Reset, in);
  EXPECT_FALSE(t.accepted);
  toHover(m);
  t = m.request(ModeRequest::Emergency, in);
  EXPECT_TRUE(t.accepted);
  EXPECT_EQ(t.action, DriverAction::Reset);
  EXPECT_EQ(m.mode(), MissionMode::Emergency);
  // nothing but RESET leaves EMERGENCY
  EXPECT_FALSE(m.request(ModeRequest::Takeoff, in).accepted);
  EXPECT_FALSE(m.request(ModeRequest::Track, in).accepted);
  EXPECT_FALSE(m.request(ModeRequest::Land, in).accepted);
  t = m.request(ModeRequest::Reset, in);
  EXPECT_TRUE(t.accepted);
  EXPECT_EQ(t.action, DriverAction::Reset);
  EXPECT_EQ(m.mode(), MissionMode::Landed);
}

TEST(MissionModes, NavdataEmergencyForcesEmergency) {
  MissionMachine m;
  toHover(m);
  MissionInputs in = healthy(5.0);
  in.flight = FlightState::Emergency;
  const Transition t = m.update(in);
  EXPECT_EQ(t.to, MissionMode::Emergency);
  EXPECT_EQ(t.action, DriverAction::None);  // motors are already cut: do not toggle back
}

TEST(MissionModes, HoldReasonZeroCommandRules) {
  MissionMachine m;
  MissionInputs in = healthy();
  EXPECT_FALSE(m.holdReason(in).empty());  // LANDED never sends a computed command
  toHover(m);
  in.flight = FlightState::Hovering;
  EXPECT_EQ(m.holdReason(in), "");
  in.target.ok = false;
  in.target.reason = "target odom stale (1.00 s > 0.20 s)";
  EXPECT_EQ(m.holdReason(in), "");  // HOVER does not need the target
  ASSERT_TRUE(m.request(ModeRequest::Track, healthy()).accepted);
  EXPECT_EQ(m.holdReason(in), in.target.reason);  // TRACK does, at once
  in.target.ok = true;
  in.own.ok = false;
  in.own.reason = "own odom not finite";
  EXPECT_EQ(m.holdReason(in), "own odom not finite");
  in.own.ok = true;
  in.navdata_ok = false;
  EXPECT_NE(m.holdReason(in).find("navdata"), std::string::npos);
}

TEST(MissionModes, LandFromTrackThenLandedOnNavdata) {
  MissionMachine m;
  toHover(m);
  MissionInputs in = healthy(6.0);
  in.flight = FlightState::Hovering;
  ASSERT_TRUE(m.request(ModeRequest::Track, in).accepted);
  Transition t = m.request(ModeRequest::Land, in);
  EXPECT_EQ(t.action, DriverAction::Land);
  EXPECT_EQ(m.mode(), MissionMode::Landing);
  EXPECT_FALSE(m.request(ModeRequest::Track, in).accepted);
  in.flight = FlightState::Landing;
  EXPECT_EQ(m.update(in).to, MissionMode::Landing);
  in.flight = FlightState::Landed;
  EXPECT_EQ(m.update(in).to, MissionMode::Landed);
}

TEST(MissionModes, ParseRequestStrings) {
  EXPECT_EQ(parseModeRequest(" track "), ModeRequest::Track);
  EXPECT_EQ(parseModeRequest("TAKEOFF"), ModeRequest::Takeoff);
  EXPECT_EQ(parseModeRequest("land"), ModeRequest::Land);
  EXPECT_FALSE(parseModeRequest("fly_away").has_value());
  EXPECT_FALSE(parseModeRequest("").has_value());
  for (ModeRequest r : {ModeRequest::Takeoff, ModeRequest::Hover, ModeRequest::Track, ModeRequest::Land,
                        ModeRequest::Emergency, ModeRequest::Reset}) {
    EXPECT_EQ(parseModeRequest(toString(r)), r);
  }
}

TEST(MissionModes, FlightStateMapping) {
  EXPECT_EQ(flightStateFromNavdata(2, false), FlightState::Landed);
  EXPECT_EQ(flightStateFromNavdata(3, false), FlightState::Flying);
  EXPECT_EQ(flightStateFromNavdata(4, false), FlightState::Hovering);
  EXPECT_EQ(flightStateFromNavdata(6, false), FlightState::TakingOff);
  EXPECT_EQ(flightStateFromNavdata(8, false), FlightState::Landing);
  EXPECT_EQ(flightStateFromNavdata(4, true), FlightState::Emergency);
  EXPECT_EQ(flightStateFromNavdata(0, false), FlightState::Unknown);
}

TEST(MissionModes, CheckStateRejectsNaNAndStale) {
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  Eigen::Vector3d nan = z;
  nan.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(checkState("own odom", true, 1.0, 1.1, z, z, 0.2).ok);
  StateCheck c = checkState("own odom", true, 1.0, 1.1, nan, z, 0.2);
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.reason, "own odom not finite");
  c = checkState("own odom", true, 1.0, 1.1, z, nan, 0.2);
  EXPECT_FALSE(c.ok);
  c = checkState("own odom", true, 1.0, 1.5, z, z, 0.2);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.reason.find("stale"), std::string::npos);
  EXPECT_THROW(checkState("own odom", true, 1.0, 1.5, z, z, 0.0), std::invalid_argument);
}

TEST(MissionModes, ConfigValidation) {
  MissionConfig c;
  EXPECT_NO_THROW(c.validate());
  c.battery_land_percent = 120.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = MissionConfig();
  c.battery_takeoff_percent = 10.0;  // below the landing threshold
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = MissionConfig();
  c.takeoff_timeout_s = std::nan("");
  EXPECT_THROW(MissionMachine{c}, std::invalid_argument);
}

TEST(MissionModes, ResetWaitsForTheDronesEmergencyFlagToClear) {
  MissionMachine m;
  toHover(m);
  MissionInputs in = healthy(5.0);
  in.flight = FlightState::Emergency;
  m.update(in);
  ASSERT_EQ(m.mode(), MissionMode::Emergency);
  ASSERT_TRUE(m.request(ModeRequest::Reset, in).accepted);
  // the flag is still set for a moment: LANDED holds
  in.now_s = 5.5;
  EXPECT_EQ(m.update(in).to, MissionMode::Landed);
  in.now_s = 6.0;
  in.flight = FlightState::Landed;  // cleared
  EXPECT_EQ(m.update(in).to, MissionMode::Landed);
  // a new emergency afterwards counts at once
  in.now_s = 6.1;
  in.flight = FlightState::Emergency;
  EXPECT_EQ(m.update(in).to, MissionMode::Emergency);
}

TEST(MissionModes, ResetThatDoesNotClearFallsBackToEmergency) {
  MissionMachine m;
  MissionInputs in = healthy(1.0);
  ASSERT_TRUE(m.request(ModeRequest::Emergency, in).accepted);
  ASSERT_TRUE(m.request(ModeRequest::Reset, in).accepted);
  in.flight = FlightState::Emergency;
  in.now_s = 2.0;
  EXPECT_EQ(m.update(in).to, MissionMode::Landed);
  in.now_s = 4.5;  // past reset_clear_timeout_s (3 s)
  const Transition t = m.update(in);
  EXPECT_EQ(t.to, MissionMode::Emergency);
  EXPECT_NE(t.reason.find("RESET did not clear"), std::string::npos) << t.reason;
}

TEST(MissionModes, OwnStateLostHoversThenLandsAfterTheConfiguredTime) {
  for (MissionMode start : {MissionMode::Hover, MissionMode::Track}) {
    MissionConfig cfg;
    cfg.own_lost_land_after_s = 3.0;
    MissionMachine m(cfg);
    toHover(m, 0.0);
    MissionInputs in = healthy(3.0);
    in.flight = FlightState::Hovering;
    if (start == MissionMode::Track) {
      ASSERT_TRUE(m.request(ModeRequest::Track, in).accepted);
    }
    // mocap stops at t = 10 s: the own hover at once (hold), no landing before 3 s have passed
    in.now_s = 10.0;
    in.own.ok = false;
    in.own.reason = "own odom stale (0.21 s > 0.20 s)";
    EXPECT_FALSE(m.update(in).changed);
    EXPECT_NE(m.holdReason(in), "") << "stale own state must hold the drone in its own hover";
    in.now_s = 12.99;
    EXPECT_FALSE(m.update(in).changed) << toString(start);
    in.now_s = 13.0;
    const Transition t = m.update(in);
    EXPECT_EQ(m.mode(), MissionMode::Landing) << toString(start);
    EXPECT_EQ(t.action, DriverAction::Land);
    EXPECT_NE(t.reason.find("failsafe"), std::string::npos) << t.reason;
    EXPECT_NE(t.reason.find("own odom stale"), std::string::npos) << t.reason;
  }
}

TEST(MissionModes, OwnStateThatComesBackInTimeRestartsTheFailsafeClock) {
  MissionMachine m;  // default 3 s
  toHover(m, 0.0);
  MissionInputs in = healthy(5.0);
  in.flight = FlightState::Hovering;
  in.own.ok = false;
  in.own.reason = "own odom stale";
  m.update(in);  // lost at 5 s
  in.now_s = 7.5;
  in.own.ok = true;
  m.update(in);  // back at 7.5 s
  in.now_s = 8.0;
  in.own.ok = false;
  m.update(in);  // lost again at 8 s
  in.now_s = 10.9;
  EXPECT_FALSE(m.update(in).changed) << "the clock restarts when the state comes back";
  EXPECT_EQ(m.mode(), MissionMode::Hover);
  in.now_s = 11.0;
  m.update(in);
  EXPECT_EQ(m.mode(), MissionMode::Landing);
  MissionConfig bad;
  bad.own_lost_land_after_s = 0.0;
  EXPECT_THROW(MissionMachine{bad}, std::invalid_argument);
}

// A controller restarted under a flying drone (a crashed and respawned manager or nodelet) must not
// resume anything: it lands, and says why.
TEST(MissionModes, StartedUnderAnAirborneDroneLands) {
  for (FlightState airborne : {FlightState::Flying, FlightState::Hovering, FlightState::TakingOff}) {
    MissionMachine m;
    MissionInputs in = healthy(5.0);
    in.flight = FlightState::Unknown;  // no navdata yet: nothing to decide
    EXPECT_FALSE(m.update(in).changed);
    in.flight = airborne;
    const Transition t = m.update(in);
    EXPECT_TRUE(t.changed);
    EXPECT_EQ(m.mode(), MissionMode::Landing);
    EXPECT_EQ(t.action, DriverAction::Land);
    EXPECT_NE(t.reason.find("airborne"), std::string::npos) << t.reason;
    const Transition track = m.request(ModeRequest::Track, in);
    EXPECT_FALSE(track.accepted) << "TRACK must not follow a restart";
  }
}

TEST(MissionModes, OnlyTheFirstFlightStateCountsAsARestart) {
  MissionMachine m;
  MissionInputs in = healthy(0.0);  // starts on the ground, as in a normal start
  EXPECT_FALSE(m.update(in).changed);
  in.flight = FlightState::Flying;  // later airborne while LANDED (another client flew it): no action here
  in.now_s = 1.0;
  const Transition t = m.update(in);
  EXPECT_FALSE(t.changed);
  EXPECT_EQ(m.mode(), MissionMode::Landed);
  MissionMachine fresh;  // a normal takeoff is unaffected
  toHover(fresh);
  EXPECT_EQ(fresh.mode(), MissionMode::Hover);
}
