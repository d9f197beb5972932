// ControllerCore's auto_tilt_limit (issue 12): after a confident identification flight on a weak
// airframe the controller asks for the firmware tilt limit that restores the nominal full-tilt
// acceleration, holds in the firmware hover until the driver confirms it, then scales its fractions
// to it. Flown around the emulated dynamics with the command latency (the plant's limit changes when
// the test, playing the driver, "confirms" it).
#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <string>

using namespace pf_tracker;

namespace {

constexpr double kDt = 0.01;  // 100 Hz control

struct HoverLoop {
  DynamicsParams plant;
  ControllerConfig config;
  double latency_s = 0.1;
  HoverLoop() {
    config.mapping.kind = MappingKind::Model;
    config.field = recommendedFieldConfig(MappingKind::Model);
    config.mapping.identifier.velocity_filter_jerk_psd = 0.0;  // the loop feeds the true velocity
    config.geofence.min_W = Eigen::Vector3d(-5, -5, 0);
    config.geofence.max_W = Eigen::Vector3d(5, 5, 3);
  }
  // One flight from takeoff; confirm(t, request) plays the driver: the value it reads back (NaN: none).
  struct Result {
    double requested_rad = std::nan("");
    double requested_at_s = -1.0;
    double final_limit_rad = 0.0;
    bool identification_done = false;
    int hold_steps_while_pending = 0, computed_steps_while_pending = 0;
    std::string last_hold_reason;
    double max_speed_after_mps = 0.0;  // after the change, in TRACK toward a marker 2 m away
  };
  template <class Confirm>
  Result fly(double seconds, Confirm confirm, double track_at_s = 1e9) {
    ControllerCore core(config);
    DroneLimits limits = config.mapping.limits;
    DroneDynamics dyn(plant, limits);
    DynamicsState st;
    st.position_W = Eigen::Vector3d(0, 0, 1);
    dyn.reset(st);
    dyn.setHover();
    std::deque<std::pair<double, CommandFractions>> in_flight;
    Result r;
    double t = 0.0;
    auto feed = [&]() {
      DroneState d;
      d.position_W = dyn.state().position_W;
      d.velocity_W = dyn.state().velocity_W;
      d.yaw_rad = dyn.state().yaw_rad;
      core.setOwnState(d, t);
      TargetState target;
      target.position_W = Eigen::Vector3d(3.0, 0, 1);  // standoff 1 m: the goal is 2 m away
      core.setTarget(target, t);
      core.setObstacles({}, t);
      core.setNavdata(90.0, FlightState::Hovering, t);
    };
    feed();
    EXPECT_TRUE(core.request(ModeRequest::Takeoff, t).accepted);
    bool tracking = false;
    for (int k = 0; k * kDt < seconds; ++k) {
      feed();
      if (!tracking && t >= track_at_s) tracking = core.request(ModeRequest::Track, t).accepted;
      const double read_back = confirm(t, r.requested_rad);
      if (std::isfinite(read_back)) {
        // the drone now flies with the limit read back: the plant's scale changes with it
        if (read_back != limits.euler_angle_max_rad) {
          limits.euler_angle_max_rad = read_back;
          const DynamicsState now = dyn.state();
          dyn = DroneDynamics(plant, limits);
          dyn.reset(now);
          dyn.setHover();
          in_flight.clear();
        }
        core.tiltLimitConfirmed(read_back);
      }
      const ControlStep s = core.step(t);
      if (std::isfinite(s.tilt_limit_request_rad)) {
        EXPECT_TRUE(std::isnan(r.requested_rad)) << "asked twice";
        r.requested_rad = s.tilt_limit_request_rad;
        r.requested_at_s = t;
      }
      const bool pending = std::isfinite(r.requested_rad) && s.tilt_limit_rad != r.requested_rad;
      if (pending && t > r.requested_at_s) {
        if (s.computed) ++r.computed_steps_while_pending;
        else ++r.hold_steps_while_pending;
      }
      if (!s.computed) {
        dyn.setHover();  // the hold: the firmware's own hover (all-zero PCMD)
        in_flight.clear();
      } else {
        in_flight.emplace_back(t + latency_s, s.mapping.command);
      }
      r.last_hold_reason = s.hold_reason;
      r.identification_done = s.identification_done;
      r.final_limit_rad = s.tilt_limit_rad;
      for (int i = 0; i < 5; ++i) {
        while (!in_flight.empty() && in_flight.front().first <= t + 1e-9) {
          dyn.setCommand(in_flight.front().second);
          in_flight.pop_front();
        }
        dyn.step(kDt / 5);
        t += kDt / 5;
        if (tracking) r.max_speed_after_mps = std::max(r.max_speed_after_mps, dyn.state().velocity_W.norm());
      }
    }
    return r;
  }
};

const auto kNoDriver = [](double, double) { return std::nan(""); };

HoverLoop weak() {
  HoverLoop h;
  h.plant.drag_per_s *= 0.7;
  h.plant.thrust_speed_mps *= 0.7;
  return h;
}

}  // namespace

TEST(AutoTiltLimit, AWeakAirframeGetsTheRecommendedLimitOnceTheDriverConfirmsIt) {
  HoverLoop h = weak();
  // the driver reads the requested value back 0.3 s after the request
  const auto driver = [asked_at = -1.0](double t, double requested) mutable {
    if (std::isnan(requested)) return std::nan("");
    if (asked_at < 0.0) asked_at = t;
    return t >= asked_at + 0.3 ? requested : std::nan("");
  };
  const HoverLoop::Result r = h.fly(22.0, driver, 16.0);
  std::printf("requested %.3f rad at %.1f s, final %.3f, held %d steps while pending, computed %d, max speed %.2f m/s\n",
              r.requested_rad, r.requested_at_s, r.final_limit_rad, r.hold_steps_while_pending,
              r.computed_steps_while_pending, r.max_speed_after_mps);
  ASSERT_TRUE(std::isfinite(r.requested_rad)) << "no request: " << r.last_hold_reason;
  // authority 0.49: asin(sin(0.21) / 0.49) = 0.44 rad (identified within a few %)
  EXPECT_NEAR(r.requested_rad, tiltLimitForNominalAuthority(0.21, 0.49), 0.03);
  EXPECT_DOUBLE_EQ(r.final_limit_rad, r.requested_rad);
  EXPECT_GT(r.hold_steps_while_pending, 10);           // it held in the firmware hover meanwhile
  EXPECT_EQ(r.computed_steps_while_pending, 0);        // and sent no tilt at a doubtful scale
  EXPECT_TRUE(r.identification_done);
  EXPECT_TRUE(r.last_hold_reason.empty()) << r.last_hold_reason;
  EXPECT_GT(r.max_speed_after_mps, 0.5);  // and flies again afterwards (TRACK toward the marker)
}

TEST(AutoTiltLimit, WithoutAConfirmationTheDroneKeepsHoldingAndSaysSo) {
  HoverLoop h = weak();
  const HoverLoop::Result r = h.fly(24.0, kNoDriver, 16.0);
  ASSERT_TRUE(std::isfinite(r.requested_rad));
  EXPECT_DOUBLE_EQ(r.final_limit_rad, 0.21);  // never scaled to an unconfirmed limit
  EXPECT_EQ(r.computed_steps_while_pending, 0);
  EXPECT_NE(r.last_hold_reason.find("did not confirm the firmware tilt limit"), std::string::npos) << r.last_hold_reason;
  EXPECT_FALSE(r.identification_done);
  EXPECT_LT(r.max_speed_after_mps, 0.01) << "TRACK did not fly";
  // A read-back of another value (not the old one) changes nothing; the old one ends the hold.
  const auto wrong = [](double, double requested) { return std::isnan(requested) ? std::nan("") : 0.3; };
  const HoverLoop::Result w = h.fly(24.0, wrong, 16.0);
  ASSERT_GT(std::abs(w.requested_rad - 0.3), 0.01);
  EXPECT_DOUBLE_EQ(w.final_limit_rad, 0.21);
  EXPECT_NE(w.last_hold_reason.find("did not confirm"), std::string::npos) << w.last_hold_reason;
  const auto kept_old = [](double t, double requested) {
    return std::isnan(requested) || t < 19.0 ? std::nan("") : 0.21;  // after the timeout: "still 0.21"
  };
  const HoverLoop::Result k = h.fly(24.0, kept_old, 16.0);
  EXPECT_DOUBLE_EQ(k.final_limit_rad, 0.21);
  EXPECT_TRUE(k.last_hold_reason.empty()) << k.last_hold_reason;
  EXPECT_GT(k.max_speed_after_mps, 0.5);
}

// An operator's limit close to the one the airframe needs is kept: the recommendation from the
// estimate at the flight's end is a few % off, and a raise within that is noise (a loaded machine's
// full stack asked 0.44 -> 0.459 rad with the old absolute 0.015 rad step). Here the airframe needs
// 0.46 rad (authority 0.47), 4 % more acceleration than 0.44 rad gives: kept. From 0.30 rad: raised.
TEST(AutoTiltLimit, AnOperatorLimitCloseToTheRecommendationIsKeptALowOneRaised) {
  HoverLoop h;
  h.plant.drag_per_s *= 0.7;
  h.plant.thrust_speed_mps *= 0.671;
  const double needed = tiltLimitForNominalAuthority(0.21, 0.7 * 0.671);
  ASSERT_NEAR(needed, 0.46, 0.002);
  const auto driver = [](double, double requested) { return requested; };
  h.config.mapping.limits.euler_angle_max_rad = 0.44;
  const HoverLoop::Result kept = h.fly(16.0, driver);
  EXPECT_TRUE(kept.identification_done);
  EXPECT_TRUE(std::isnan(kept.requested_rad)) << "asked " << kept.requested_rad << " rad from 0.44";
  EXPECT_DOUBLE_EQ(kept.final_limit_rad, 0.44);
  h.config.mapping.limits.euler_angle_max_rad = 0.30;
  const HoverLoop::Result raised = h.fly(16.0, driver);
  ASSERT_TRUE(std::isfinite(raised.requested_rad)) << raised.last_hold_reason;
  EXPECT_NEAR(raised.requested_rad, needed, 0.03);
  EXPECT_DOUBLE_EQ(raised.final_limit_rad, raised.requested_rad);
  ControllerConfig bad;
  bad.tilt_limit_min_gain = -0.01;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(AutoTiltLimit, TheNominalAirframeAndAutoOffAskForNothing) {
  HoverLoop nominal;
  const HoverLoop::Result n = nominal.fly(16.0, kNoDriver);
  EXPECT_TRUE(std::isnan(n.requested_rad)) << n.requested_rad;
  EXPECT_TRUE(n.identification_done);
  EXPECT_DOUBLE_EQ(n.final_limit_rad, 0.21);
  HoverLoop off = weak();
  off.config.auto_tilt_limit = false;
  const HoverLoop::Result o = off.fly(16.0, kNoDriver);
  EXPECT_TRUE(std::isnan(o.requested_rad));
  EXPECT_TRUE(o.identification_done);
  ControllerConfig bad;
  bad.tilt_limit_timeout_s = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}
