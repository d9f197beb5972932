// PlantIdentifier on the emulated airframe (DroneDynamics, tilt lag, command latency, noisy mocap
// velocity): a mismatched plant is identified within 10 %, hovering teaches nothing, a trim shows as
// a bias, an absurd plant is rejected (the nominal model stays), bad input is named.
#include "pf_tracker/core/ident/plant_identifier.hpp"
#include "pf_tracker/core/mocap/body_filter.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <random>

using namespace pf_tracker;

namespace {

struct Flight {
  DynamicsParams params;
  double latency_s = 0.1;
  double noise_mps = 0.02;
  double yaw_rad = 0.0;
  bool excite = true;
  unsigned seed = 7;
  double yaw_fraction = 0.0;  // angular_z held through the flight (the drone turns)
  /// The velocity is the mocap filter's (BodyFilter on 120 Hz positions with 1 mm noise), as the
  /// controller gets it, instead of the truth plus white noise.
  bool mocap_filter = false;
};

// Flies `seconds` of random tilt steps (every 0.4-1.2 s, fractions in [-0.6, 0.6]) through the latency,
// feeding the identifier what a controller has: the commands when sent, the mocap velocity at 120 Hz.
PlantIdentifier fly(const Flight& f, double seconds, PlantIdentifierConfig cfg = PlantIdentifierConfig()) {
  DroneLimits limits;
  DroneDynamics dyn(f.params, limits);
  DynamicsState s;
  s.position_W = Eigen::Vector3d(0, 0, 1);
  s.yaw_rad = f.yaw_rad;
  dyn.reset(s);
  PlantIdentifier id(cfg);
  std::mt19937 rng(f.seed);
  std::uniform_real_distribution<double> frac(-0.6, 0.6), hold(0.4, 1.2);
  std::normal_distribution<double> noise(0.0, f.noise_mps);
  std::normal_distribution<double> position_noise(0.0, 1.0);
  BodyFilter mocap;
  std::deque<std::pair<double, CommandFractions>> in_flight;
  const double dt = 1.0 / 120.0;
  double next_change = 0.0;
  CommandFractions cmd;
  cmd.linear_z = 1e-9;  // progressive, not the own hover
  cmd.angular_z = f.yaw_fraction;
  for (double t = 0.0; t < seconds; t += dt) {
    if (f.excite && t >= next_change) {
      cmd.linear_x = frac(rng);
      cmd.linear_y = frac(rng);
      next_change = t + hold(rng);
    }
    id.addCommand(t, commandedThrustTilt_B(cmd.linear_x, cmd.linear_y, limits.euler_angle_max_rad));
    in_flight.emplace_back(t + f.latency_s, cmd);
    while (!in_flight.empty() && in_flight.front().first <= t) {
      dyn.setCommand(in_flight.front().second);
      in_flight.pop_front();
    }
    dyn.step(dt);
    const Eigen::Vector3d v = dyn.state().velocity_W;
    if (f.mocap_filter) {
      const Eigen::Vector3d p = dyn.state().position_W + 1e-3 * Eigen::Vector3d(position_noise(rng), position_noise(rng), 0.0);
      mocap.update(t + dt, p, Eigen::Quaterniond(Eigen::AngleAxisd(dyn.state().yaw_rad, Eigen::Vector3d::UnitZ())));
      id.addVelocity(t + dt, mocap.estimate().velocity_W.head<2>(), mocap.estimate().yaw_rad);
      continue;
    }
    id.addVelocity(t + dt, Eigen::Vector2d(v.x() + noise(rng), v.y() + noise(rng)), dyn.state().yaw_rad);
  }
  return id;
}

}  // namespace

TEST(PlantIdentifier, MismatchedPlantIsIdentifiedWithinTenPercent) {
  for (const auto& [drag, gain] : {std::pair<double, double>{0.7, 1.0}, {1.3, 1.0}, {1.0, 0.7}, {1.0, 1.3}, {0.7, 1.3}}) {
    Flight f;
    f.params.drag_per_s = 0.58 * drag;
    f.params.thrust_speed_mps = 17.8 * gain;
    const PlantIdentifier id = fly(f, 40.0);
    const PlantEstimate& e = id.estimate();
    ASSERT_TRUE(e.valid) << "drag x" << drag << " gain x" << gain;
    std::printf("plant drag x%.1f gain x%.1f: c1 %.3f (true %.3f), c2 %.2f (true %.2f), delay %.2f s, %zu windows\n",
                drag, gain, e.drag_per_s, f.params.drag_per_s, e.thrust_speed_mps, f.params.thrust_speed_mps,
                e.delay_s, e.updates);
    EXPECT_NEAR(e.drag_per_s, f.params.drag_per_s, 0.1 * f.params.drag_per_s) << "drag x" << drag << " gain x" << gain;
    EXPECT_NEAR(e.thrust_speed_mps, f.params.thrust_speed_mps, 0.1 * f.params.thrust_speed_mps)
        << "drag x" << drag << " gain x" << gain;
    EXPECT_NEAR(e.delay_s, f.latency_s, 0.026) << "the command latency (the tilt lag is modelled apart)";
    EXPECT_GT(e.updates, 100u);
  }
}

TEST(PlantIdentifier, TheCommandLatencyIsIdentifiedFromTheBank) {
  for (double latency : {0.05, 0.2, 0.25}) {
    Flight f;
    f.latency_s = latency;
    const PlantEstimate e = fly(f, 40.0).estimate();
    ASSERT_TRUE(e.valid);
    EXPECT_NEAR(e.delay_s, latency, 0.026) << "latency " << latency;
    EXPECT_NEAR(e.drag_per_s, 0.58, 0.058) << "latency " << latency;
  }
}

TEST(PlantIdentifier, TheEstimateIsTheBanksLikelihoodWeightedAverage) {
  Flight f;
  f.latency_s = 0.15;
  PlantIdentifierConfig cfg;
  cfg.tilt_candidates_s = {0.1, 0.2};
  const PlantIdentifier id = fly(f, 40.0, cfg);
  const auto bank = id.candidates();
  ASSERT_EQ(bank.size(), cfg.delays_s.size() * 2);
  double best = 1e9, best_delay = -1.0, best_lag = -1.0, best_weight = -1.0, max_weight = 0.0;
  double weight_sum = 0.0, delay = 0.0, lag = 0.0, theta1 = 0.0, theta2 = 0.0;
  for (const auto& c : bank) {
    if (c.residual_rms_mps2 < best) {
      best = c.residual_rms_mps2;
      best_delay = c.delay_s;
      best_lag = c.tilt_time_constant_s;
      best_weight = c.weight;
    }
    max_weight = std::max(max_weight, c.weight);
    weight_sum += c.weight;
    delay += c.weight * c.delay_s;
    lag += c.weight * c.tilt_time_constant_s;
    theta1 += c.weight * c.drag_per_s * c.thrust_speed_mps;
    theta2 += c.weight * c.drag_per_s;
  }
  EXPECT_NEAR(weight_sum, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(best_weight, max_weight) << "the best fit weighs most";
  const PlantEstimate& e = id.estimate();
  EXPECT_NEAR(e.delay_s, delay, 1e-9);
  EXPECT_NEAR(e.tilt_time_constant_s, lag, 1e-9);
  EXPECT_NEAR(e.drag_per_s, theta2, 1e-9);
  EXPECT_NEAR(e.thrust_speed_mps, theta1 / theta2, 1e-6);
  EXPECT_NEAR(best_delay, 0.15, 0.026);
  EXPECT_NEAR(e.delay_s, 0.15, 0.02);
  EXPECT_DOUBLE_EQ(best_lag, 0.1) << "the airframe's tilt lag";
  EXPECT_NEAR(e.tilt_time_constant_s, 0.1, 0.02);
}

TEST(PlantIdentifier, TheHeadingDoesNotMatter) {
  Flight f;
  f.params.drag_per_s = 0.58 * 0.7;
  f.yaw_rad = 1.2;
  const PlantEstimate e = fly(f, 40.0).estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.drag_per_s, f.params.drag_per_s, 0.1 * f.params.drag_per_s);
  EXPECT_NEAR(e.thrust_speed_mps, 17.8, 0.1 * 17.8);
}

TEST(PlantIdentifier, HoveringTeachesNothingAndKeepsTheNominalModel) {
  Flight f;
  f.excite = false;
  f.params.drag_per_s = 0.58 * 0.5;  // very different, but the data cannot show it
  const PlantEstimate e = fly(f, 20.0).estimate();
  EXPECT_EQ(e.updates, 0u);
  EXPECT_FALSE(e.valid);
  EXPECT_DOUBLE_EQ(e.drag_per_s, 0.58);
  EXPECT_DOUBLE_EQ(e.thrust_speed_mps, 17.8);
}

TEST(PlantIdentifier, AFlatTrimShowsAsAConstantBias) {
  Flight f;
  f.params.trim_pitch_rad = 1.0 * M_PI / 180.0;  // nose down 1 deg: drifts forward (+x at yaw 0)
  const PlantEstimate e = fly(f, 40.0).estimate();
  ASSERT_TRUE(e.valid);
  const double expected = 0.58 * 17.8 * std::sin(f.params.trim_pitch_rad);  // c1 c2 sin(trim) = 0.18 m/s^2
  EXPECT_NEAR(e.bias_mps2_W.x(), expected, 0.3 * expected) << e.bias_mps2_W.transpose();
  EXPECT_NEAR(e.bias_mps2_W.y(), 0.0, 0.3 * expected);
}

TEST(PlantIdentifier, AFlatTrimIsABodyFrameBiasThatTurnsWithTheDrone) {
  // Turning at 0.35 rad/s (a full turn in 18 s) with a 2 deg trim on pitch: in the world frame the
  // trim's acceleration turns with the drone; modelled in the world frame it was taken for drag.
  Flight f;
  f.params.drag_per_s = 0.58 * 0.7;
  f.params.trim_pitch_rad = 2.0 * M_PI / 180.0;
  f.yaw_fraction = 0.2;
  const PlantEstimate e = fly(f, 40.0).estimate();
  ASSERT_TRUE(e.valid);
  const double expected = f.params.drag_per_s * 17.8 * std::sin(f.params.trim_pitch_rad);  // 0.25 m/s^2, body x
  std::printf("turning with a 2 deg trim: c1 %.3f (true %.3f), c2 %.2f (true 17.80), bias_B (%.3f, %.3f) (expected %.3f, 0)\n",
              e.drag_per_s, f.params.drag_per_s, e.thrust_speed_mps, e.bias_mps2_B.x(), e.bias_mps2_B.y(), expected);
  EXPECT_NEAR(e.drag_per_s, f.params.drag_per_s, 0.05 * f.params.drag_per_s);
  EXPECT_NEAR(e.thrust_speed_mps, 17.8, 0.05 * 17.8);
  EXPECT_NEAR(e.bias_mps2_B.x(), expected, 0.2 * expected);
  EXPECT_NEAR(e.bias_mps2_B.y(), 0.0, 0.2 * expected);
}

TEST(PlantIdentifier, AnEstimateOutsideTheBoundsIsNotUsed) {
  Flight f;
  f.params.drag_per_s = 0.58 * 3.0;  // beyond the 2x bound
  const PlantEstimate e = fly(f, 30.0).estimate();
  EXPECT_GT(e.updates, 0u);
  EXPECT_FALSE(e.valid) << "an estimate 3x nominal must be rejected";
  EXPECT_DOUBLE_EQ(e.drag_per_s, 0.58) << "the mapping keeps the nominal model";
}

TEST(PlantIdentifier, BadInputAndConfigurationAreNamed) {
  PlantIdentifier id;
  EXPECT_THROW(id.addCommand(0.0, Eigen::Vector2d(std::nan(""), 0.0)), std::invalid_argument);
  id.addCommand(1.0, Eigen::Vector2d::Zero());
  EXPECT_THROW(id.addCommand(0.5, Eigen::Vector2d::Zero()), std::invalid_argument);
  EXPECT_THROW(id.addVelocity(0.0, Eigen::Vector2d(0.0, INFINITY)), std::invalid_argument);
  PlantIdentifierConfig bad;
  bad.forgetting = 1.5;
  try {
    PlantIdentifier p(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("forgetting"), std::string::npos) << e.what();
  }
  bad = PlantIdentifierConfig();
  bad.delays_s.clear();
  EXPECT_THROW(PlantIdentifier{bad}, std::invalid_argument);
}

// Open loop through the mocap filter (a constant-acceleration Kalman filter that amplifies a tilt
// change's response by up to 1.4x around 2 Hz): with velocity_filter_jerk_psd the command regressor
// goes through the same filter and the constants come out within 5 %. (Open loop the naive estimate is
// close too, printed; the closed loop of the identification flight is where it was biased:
// test_identification_maneuver.)
// Turning while the commands go through the mocap filter's replica: a command acts a latency after it
// was sent, with the heading the drone has then. Turned with the heading at the velocity sample that
// integrates it, a drone turning at 0.9 rad/s (half its yaw-rate limit) with 0.2 s latency had its thrust misdirected by 10 deg.
TEST(PlantIdentifier, ATurningDronesCommandsActWithTheHeadingAtTheirLatency) {
  Flight f;
  f.mocap_filter = true;
  f.latency_s = 0.2;
  f.yaw_fraction = 0.5;
  PlantIdentifierConfig cfg;
  cfg.window_s = 0.4;
  cfg.velocity_filter_jerk_psd = BodyFilterConfig().jerk_psd;
  cfg.delays_s = {0.1, 0.15, 0.2, 0.25, 0.3};
  const PlantEstimate e = fly(f, 40.0, cfg).estimate();
  std::printf("turning at 0.5 of the yaw rate limit, 0.2 s latency, through the mocap filter: c1 %+.1f %%, c2 %+.1f %%, "
              "delay %.3f s\n", 100 * (e.drag_per_s / 0.58 - 1), 100 * (e.thrust_speed_mps / 17.8 - 1), e.delay_s);
  ASSERT_TRUE(e.valid);
  // Measured +0.1 % / +0.3 %; with the heading at integration -4.1 % / +2.0 %.
  EXPECT_NEAR(e.drag_per_s / 0.58, 1.0, 0.02);
  EXPECT_NEAR(e.thrust_speed_mps / 17.8, 1.0, 0.02);
  EXPECT_NEAR(e.delay_s, 0.2, 0.026);
}

TEST(PlantIdentifier, TheMocapFiltersVelocityIsMatchedByFilteringTheCommands) {
  for (const auto& [drag, gain] : {std::pair<double, double>{1.0, 1.0}, {0.7, 1.3}}) {
    Flight f;
    f.params.drag_per_s = 0.58 * drag;
    f.params.thrust_speed_mps = 17.8 * gain;
    f.mocap_filter = true;
    PlantIdentifierConfig cfg;
    cfg.window_s = 0.4;  // the controller's
    cfg.velocity_filter_jerk_psd = BodyFilterConfig().jerk_psd;
    const PlantEstimate matched = fly(f, 40.0, cfg).estimate();
    cfg.velocity_filter_jerk_psd = 0.0;
    const PlantEstimate naive = fly(f, 40.0, cfg).estimate();
    const double c1 = f.params.drag_per_s, c2 = f.params.thrust_speed_mps;
    std::printf("drag x%.1f gain x%.1f through the mocap filter: c1 %+.1f %% / c2 %+.1f %% with the filter "
                "modelled, %+.1f %% / %+.1f %% without\n", drag, gain, 100 * (matched.drag_per_s / c1 - 1),
                100 * (matched.thrust_speed_mps / c2 - 1), 100 * (naive.drag_per_s / c1 - 1),
                100 * (naive.thrust_speed_mps / c2 - 1));
    ASSERT_TRUE(matched.valid);
    EXPECT_NEAR(matched.drag_per_s / c1, 1.0, 0.05);
    EXPECT_NEAR(matched.thrust_speed_mps / c2, 1.0, 0.05);
    EXPECT_NEAR(matched.delay_s, f.latency_s, 0.026);
  }
}
