// A plant that is not the controller's model: the imperfections of DynamicsParams (flat-trim bias,
// optical-flow hover drift), the Wi-Fi link (LinkImpairments: latency jitter, loss, noise) and the
// core closed loop flown on such plants (scenario scenes, the sweep's corners). Simulated time only.
#include "pf_tracker/core/sim/closed_loop_sim.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"
#include "pf_tracker/core/sim/link_impairments.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

using namespace pf_tracker;

namespace {

constexpr double kDeg = M_PI / 180.0;
const std::string kScenarios = std::string(PF_SOURCE_DIR) + "/config/scenarios/";

DynamicsState hoverAt(double yaw_rad) {
  DynamicsState s;
  s.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.yaw_rad = yaw_rad;
  return s;
}

void expectThrowNaming(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(PlantDynamics, FlatTrimBiasMakesTheOwnHoverDriftAtThePredictedSpeed) {
  // Own hover with a pitch trim b: steady state of dv/dt = c1 (c2 sin(asin(f) + b) - v) with the
  // hover loop's f = (c1 - k) v / (c1 c2) gives v ~= c1 c2 b / k (forward, along the body x axis).
  DynamicsParams p;
  p.trim_pitch_rad = 1.0 * kDeg;
  DroneDynamics d(p, DroneLimits());
  const double yaw = 0.7;
  d.reset(hoverAt(yaw));
  d.setHover();
  for (int i = 0; i < 1000; ++i) d.step(0.01);  // 10 s
  const double expected = p.drag_per_s * p.thrust_speed_mps * std::sin(p.trim_pitch_rad) / p.hover_brake_per_s;
  const Eigen::Vector3d v = d.state().velocity_W;
  EXPECT_NEAR(v.head<2>().norm(), expected, 0.05 * expected);
  EXPECT_NEAR(std::atan2(v.y(), v.x()), yaw, 0.02) << "drifts nose first";
  // Without the trim the same hover holds still.
  DroneDynamics still{DynamicsParams(), DroneLimits()};
  still.reset(hoverAt(yaw));
  still.setHover();
  for (int i = 0; i < 1000; ++i) still.step(0.01);
  EXPECT_LT(still.state().velocity_W.norm(), 1e-9);
}

TEST(PlantDynamics, FlatTrimBiasOffsetsACommandedTilt) {
  DynamicsParams p;
  p.trim_roll_rad = 2.0 * kDeg;
  DroneDynamics d(p, DroneLimits());
  d.reset(hoverAt(0.0));
  CommandFractions c;
  c.linear_x = 0.5;
  d.setCommand(c);
  for (int i = 0; i < 200; ++i) d.step(0.01);
  EXPECT_NEAR(d.state().roll_rad, 2.0 * kDeg, 1e-4);
  EXPECT_NEAR(d.state().pitch_rad, 0.5 * DroneLimits().euler_angle_max_rad, 1e-4);
}

TEST(PlantDynamics, OwnHoverDriftsAtTheConfiguredVelocity) {
  DynamicsParams p;
  p.hover_drift_mps = 0.1;
  p.hover_drift_heading_rad = 2.0;
  DroneDynamics d(p, DroneLimits());
  d.reset(hoverAt(-1.0));
  d.setHover();
  for (int i = 0; i < 1000; ++i) d.step(0.01);
  const Eigen::Vector3d v = d.state().velocity_W;
  EXPECT_NEAR(v.x(), 0.1 * std::cos(2.0), 2e-3);
  EXPECT_NEAR(v.y(), 0.1 * std::sin(2.0), 2e-3);
}

TEST(PlantDynamics, BadImperfectionsAreRejectedNamingTheField) {
  DynamicsParams p;
  p.trim_roll_rad = 0.5;
  expectThrowNaming([&] { p.validate(); }, "trim_roll_rad");
  p = DynamicsParams();
  p.hover_drift_mps = -0.1;
  expectThrowNaming([&] { p.validate(); }, "hover_drift_mps");
  p = DynamicsParams();
  p.trim_pitch_rad = std::nan("");
  expectThrowNaming([&] { p.validate(); }, "trim_pitch_rad");
}

TEST(LinkImpairments, JitterDistributionsHaveTheirShape) {
  const double latency = 0.15, j = 0.04;
  for (JitterDistribution dist : {JitterDistribution::kUniform, JitterDistribution::kNormal, JitterDistribution::kExponential}) {
    LinkImpairmentConfig c;
    c.latency_jitter_s = j;
    c.jitter_distribution = dist;
    LinkImpairments link(c);
    double sum = 0.0, sq = 0.0, lo = 1e9, hi = -1e9;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double d = link.commandDelay(latency);
      sum += d;
      sq += d * d;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
    EXPECT_GE(lo, 0.0) << toString(dist);
    if (dist == JitterDistribution::kUniform) {
      EXPECT_NEAR(mean, latency, 0.002);
      EXPECT_NEAR(sd, j / std::sqrt(3.0), 0.002);
      EXPECT_GE(lo, latency - j);
      EXPECT_LE(hi, latency + j);
    } else if (dist == JitterDistribution::kNormal) {
      EXPECT_NEAR(mean, latency, 0.002);
      EXPECT_NEAR(sd, j, 0.002);
    } else {
      EXPECT_NEAR(mean, latency + j, 0.002);
      EXPECT_GE(lo, latency);  // one-sided: retries only add delay
    }
  }
  EXPECT_EQ(parseJitterDistribution("normal", "f"), JitterDistribution::kNormal);
  expectThrowNaming([] { parseJitterDistribution("gamma", "plant.jitter_distribution"); }, "plant.jitter_distribution");
}

TEST(LinkImpairments, LossRatesAndNoiseAreAsConfiguredAndSeeded) {
  LinkImpairmentConfig c;
  c.at_loss_rate = 0.3;
  c.navdata_loss_rate = 0.1;
  c.navdata_velocity_noise_mps = 0.05;
  c.seed = 42;
  LinkImpairments a(c), b(c);
  int at_lost = 0, nav_lost = 0;
  double sq = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const bool lost = a.dropAt();
    EXPECT_EQ(lost, b.dropAt()) << "same seed, same draws";
    at_lost += lost;
    nav_lost += a.dropNavdata();
    b.dropNavdata();
    const double v = a.velocityNoise();
    b.velocityNoise();
    sq += v * v;
  }
  EXPECT_NEAR(at_lost / double(n), 0.3, 0.015);
  EXPECT_NEAR(nav_lost / double(n), 0.1, 0.01);
  EXPECT_NEAR(std::sqrt(sq / n), 0.05, 0.002);
  LinkImpairments perfect{LinkImpairmentConfig()};
  for (int i = 0; i < 1000; ++i) ASSERT_FALSE(perfect.dropAt());
  EXPECT_EQ(perfect.commandDelay(0.1), 0.1);
  EXPECT_EQ(perfect.velocityNoise(), 0.0);
}

TEST(LinkImpairments, BadConfigurationsAreRejectedNamingTheField) {
  LinkImpairmentConfig c;
  c.at_loss_rate = 1.0;
  expectThrowNaming([&] { LinkImpairments l(c); }, "at_loss_rate");
  c = LinkImpairmentConfig();
  c.latency_jitter_s = -0.01;
  expectThrowNaming([&] { c.validate(); }, "latency_jitter_s");
  c = LinkImpairmentConfig();
  c.navdata_attitude_noise_rad = std::nan("");
  expectThrowNaming([&] { c.validate(); }, "navdata_attitude_noise_rad");
}

TEST(ClosedLoopScenario, ScenarioScenesMatchTheFullStackOnTheIdentifiedPlant) {
  // The model copy of each scenario, as the rostests fly it (their ground-truth figures: exp3 RMS
  // 0.052 m / yaw 3.3 deg, exp4 RMS 0.084 m): the core loop is the same controller on the same plant.
  const ClosedLoopResult e3 = runClosedLoop(experimentFromScenario(kScenarios + "exp3_person.yaml", "drone_m", MappingKind::Model));
  EXPECT_LT(e3.tracking_rms_m, 0.15);
  EXPECT_LT(e3.yaw_rms_rad, 10.0 * kDeg);
  EXPECT_NEAR(e3.target_path_m, 23.2, 0.3) << "the person walks its seeded path";
  const ClosedLoopResult e4 = runClosedLoop(experimentFromScenario(kScenarios + "exp4_rectangle.yaml", "drone_m", MappingKind::Model));
  EXPECT_LT(e4.tracking_rms_m, 0.15);
  EXPECT_NEAR(e4.target_path_m, 15.0, 0.05);
  const ClosedLoopConfig c2 = experimentFromScenario(kScenarios + "exp2_obstacle.yaml", "drone_m", MappingKind::Model);
  ASSERT_EQ(c2.obstacles.size(), 1u);
  EXPECT_NEAR(c2.obstacles[0].radius_m, 0.2, 1e-12);
  const ClosedLoopResult e2 = runClosedLoop(c2);
  EXPECT_TRUE(e2.reached);
  EXPECT_GE(e2.min_center_distance_m, 1.0);
  expectThrowNaming([] { experimentFromScenario(kScenarios + "exp3_person.yaml", "nobody", MappingKind::Model); }, "nobody");
}

TEST(ClosedLoopScenario, JitterAndLossChangeTheRunButKeepItDeterministic) {
  ClosedLoopConfig c = experimentFromScenario(kScenarios + "exp1_static.yaml", "drone_m", MappingKind::Model);
  c.link.latency_jitter_s = 0.05;
  c.link.at_loss_rate = 0.2;
  c.link.seed = 3;
  const ClosedLoopResult a = runClosedLoop(c), b = runClosedLoop(c);
  EXPECT_EQ(a.settling_time_s, b.settling_time_s);
  EXPECT_EQ(a.overshoot_m, b.overshoot_m);
  const ClosedLoopResult nominal = runClosedLoop(experimentFromScenario(kScenarios + "exp1_static.yaml", "drone_m", MappingKind::Model));
  EXPECT_NE(a.settling_time_s, nominal.settling_time_s);
  EXPECT_TRUE(a.reached);
}

namespace {

// One run of the sweep's grid (scripts/sweep.py, pf_sweep_core): the model copy of a scenario on a
// plant scaled from the identified one, latency with uniform +-25 % jitter, seed 7.
struct Corner {
  double drag_scale = 1.0, gain_scale = 1.0, tilt_lag_s = 0.1, latency_s = 0.1, trim_deg = 0.0, gust_mps2 = 0.0;
};

// adapt=false: the mapping as before issue 12 (fixed constants, no trim estimate, no ring term, measured
// heading): pf_sweep_core's model_fixed / paper. ring_drift: experiment 1's scene for 36 s, judged over the last 30 s.
ClosedLoopResult flyCorner(const std::string& scenario, MappingKind kind, const Corner& k, bool adapt = true,
                           bool ring_drift = false) {
  ClosedLoopConfig c = experimentFromScenario(kScenarios + scenario, "drone_m", kind);
  if (!adapt) {
    c.mapping.identify = c.mapping.trim_compensation = c.mapping.paper_trim = c.mapping.heading_prediction = false;
    c.field.ring_restoring_gain = 0.0;
  }
  if (ring_drift) {
    c.duration_s = 36.0;
    c.tracking_from_s = 6.0;
  }
  const DynamicsParams identified;
  c.dynamics.drag_per_s = identified.drag_per_s * k.drag_scale;
  c.dynamics.thrust_speed_mps = identified.thrust_speed_mps * k.gain_scale;
  c.dynamics.tilt_time_constant_s = k.tilt_lag_s;
  c.dynamics.trim_roll_rad = c.dynamics.trim_pitch_rad = k.trim_deg * kDeg;
  c.command_latency_s = k.latency_s;
  c.link.latency_jitter_s = 0.25 * k.latency_s;
  c.link.seed = 7;
  c.wind_gust_mps2 = k.gust_mps2;
  c.wind_seed = 7;
  return runClosedLoop(c);
}

}  // namespace

// Sweep corners with their measured values (report/sweep.json) asserted with a margin, so that a loss
// of robustness fails here. The figures in the comments are the measured ones.
TEST(SweepCorners, DragMinus30PercentModelMapping) {
  Corner k;
  k.drag_scale = 0.7;
  const ClosedLoopResult e1 = flyCorner("exp1_static.yaml", MappingKind::Model, k);  // 3.84 s / 0.189 m
  EXPECT_TRUE(e1.reached);
  EXPECT_LE(e1.settling_time_s, 4.3);
  EXPECT_LE(e1.overshoot_m, 0.22);
  const ClosedLoopResult e3 = flyCorner("exp3_person.yaml", MappingKind::Model, k);  // 0.074 m / 4.6 deg
  EXPECT_LE(e3.tracking_rms_m, 0.09);
  EXPECT_LE(e3.yaw_rms_rad, 5.5 * kDeg);
  const ClosedLoopResult e2 = flyCorner("exp2_obstacle.yaml", MappingKind::Model, k);  // 1.30 m
  EXPECT_TRUE(e2.reached);
  EXPECT_GE(e2.min_center_distance_m, 1.2);
}

TEST(SweepCorners, DragMinus30PercentPaperMapping) {
  Corner k;
  k.drag_scale = 0.7;
  const ClosedLoopResult e1 = flyCorner("exp1_static.yaml", MappingKind::Paper, k);  // 8.00 s / 0.136 m
  EXPECT_TRUE(e1.reached);
  EXPECT_LE(e1.settling_time_s, 9.0);
  EXPECT_LE(e1.overshoot_m, 0.16);
  const ClosedLoopResult e4 = flyCorner("exp4_rectangle.yaml", MappingKind::Paper, k);  // 0.181 m
  EXPECT_LE(e4.tracking_rms_m, 0.21);
}

TEST(SweepCorners, TwoDegreeTrimBiasModelMapping) {
  Corner k;
  k.trim_deg = 2.0;
  const ClosedLoopResult e2 = flyCorner("exp2_obstacle.yaml", MappingKind::Model, k);  // 1.18 m, reached
  EXPECT_TRUE(e2.reached);
  EXPECT_GE(e2.min_center_distance_m, 1.1);
  const ClosedLoopResult e3 = flyCorner("exp3_person.yaml", MappingKind::Model, k);  // 0.059 m / 4.8 deg
  EXPECT_LE(e3.tracking_rms_m, 0.075);
  EXPECT_LE(e3.yaw_rms_rad, 6.0 * kDeg);
}

TEST(SweepCorners, LatencyWithJitterModelMapping) {
  Corner k;
  k.latency_s = 0.15;  // +-37.5 ms uniform jitter
  const ClosedLoopResult e1 = flyCorner("exp1_static.yaml", MappingKind::Model, k);  // 2.68 s / 0.009 m
  EXPECT_LE(e1.settling_time_s, 3.0);
  EXPECT_LE(e1.overshoot_m, 0.03);
  const ClosedLoopResult e4 = flyCorner("exp4_rectangle.yaml", MappingKind::Model, k);  // 0.064 m
  EXPECT_LE(e4.tracking_rms_m, 0.08);
}

// Session 8: at 0.2 s tilt lag with 0.2 s latency (jittered) lambda1 3 limit-cycled around the goal
// (+-5 cm at full tilt, ~1 Hz); with lambda1 lowered on a slow loop (FieldConfig::lambda1_lagged_per_s)
// the same run settles. As make sweep flies it: the identification flight through the mocap filter,
// the tilt limit raised after it, the controller on each 120 Hz mocap frame, the sweep's seed for this
// grid point. Session 11 (the core loop at 120 Hz instead of 40): the drag -30 % corner of session 8
// settles either way; gain -30 % is the one grid point of experiment 1 that still misses at 3 (4.33 s).
TEST(SweepCorners, TheLargestLagAndLatencySettleWithTheSlowLoopGain) {
  auto fly = [](bool slow_loop_gain) {
    ClosedLoopConfig c = experimentFromScenario(kScenarios + "exp1_static.yaml", "drone_m", MappingKind::Model);
    if (!slow_loop_gain) c.field.lambda1_lagged_per_s = c.field.lambda1_per_s;
    c.identification_maneuver = true;
    c.auto_tilt_limit = true;
    c.mocap_filter = true;
    c.control_rate_hz = c.mocap_rate_hz;  // the controller steps on each mocap frame
    c.measurement_latency_s = 0.005;
    c.mocap_seed = c.link.seed = c.wind_seed = 325;
    c.hover_before_track_s = 1.0 + c.maneuver.max_duration_s;
    const DynamicsParams identified;
    c.dynamics.thrust_speed_mps = identified.thrust_speed_mps * 0.7;
    c.dynamics.tilt_time_constant_s = 0.2;
    c.command_latency_s = 0.2;
    c.link.latency_jitter_s = 0.05;
    return runClosedLoop(c);
  };
  const ClosedLoopResult scheduled = fly(true), fixed = fly(false);
  std::printf("gain -30 %%, tilt lag 0.2 s, latency 0.2 s: %.2f s / %.3f m with lambda1 lowered, %.2f s / %.3f m at 3\n",
              scheduled.settling_time_s, scheduled.overshoot_m, fixed.settling_time_s, fixed.overshoot_m);
  ASSERT_TRUE(scheduled.reached);
  EXPECT_LE(scheduled.settling_time_s, 3.2);  // the goal
  EXPECT_LE(scheduled.overshoot_m, 0.05);
  EXPECT_GT(fixed.settling_time_s, 4.0);  // the slow settling this guards against (4.33 s measured)
}

// Session 11: the core loop steps on each 120 Hz mocap frame, as the full stack's controller does (it
// runs on every own-state message, and the driver sends each new command at once). At the 40 Hz the
// core loop had before, 6 of make sweep's 1080 goal-domain runs ended with c1 or c2 more than 10 % off;
// this is the worst of them (experiment 4, drag -30 %, 1 deg trim, 0.15 s latency, its sweep seed).
TEST(SweepCorners, TheCoreLoopAtTheMocapRateIdentifiesWithinTenPercent) {
  auto fly = [](double control_rate_hz) {
    ClosedLoopConfig c = experimentFromScenario(kScenarios + "exp4_rectangle.yaml", "drone_m", MappingKind::Model);
    c.identification_maneuver = true;
    c.auto_tilt_limit = true;
    c.mocap_filter = true;
    c.control_rate_hz = control_rate_hz;
    c.measurement_latency_s = 0.005;
    c.mocap_seed = c.link.seed = c.wind_seed = 111;
    c.hover_before_track_s = 1.0 + c.maneuver.max_duration_s;
    const DynamicsParams identified;
    c.dynamics.drag_per_s = identified.drag_per_s * 0.7;
    c.dynamics.trim_roll_rad = c.dynamics.trim_pitch_rad = 1.0 * kDeg;
    c.command_latency_s = 0.15;
    c.link.latency_jitter_s = 0.25 * 0.15;
    const ClosedLoopResult r = runClosedLoop(c);
    return std::make_pair(r.final_model.drag_per_s / c.dynamics.drag_per_s - 1.0,
                          r.final_model.thrust_speed_mps / c.dynamics.thrust_speed_mps - 1.0);
  };
  const auto at_mocap_rate = fly(120.0), at_40_hz = fly(40.0);
  std::printf("experiment 4, drag -30 %%, 1 deg trim, 0.15 s latency: c1 %+.1f %% c2 %+.1f %% at 120 Hz, "
              "c1 %+.1f %% c2 %+.1f %% at 40 Hz\n", 100 * at_mocap_rate.first, 100 * at_mocap_rate.second,
              100 * at_40_hz.first, 100 * at_40_hz.second);
  EXPECT_LE(std::abs(at_mocap_rate.first), 0.1);
  EXPECT_LE(std::abs(at_mocap_rate.second), 0.1);
  EXPECT_GT(std::max(std::abs(at_40_hz.first), std::abs(at_40_hz.second)), 0.1);  // what the 40 Hz loop read
}

// Issue 12: the trim estimate and the ring term hold the drone at its bearing (the ring is a curve of
// equilibria: without them a 2 deg trim walks it 2.3 m around the person in 30 s).
TEST(SweepCorners, TwoDegreeTrimRingDrift) {
  Corner k;
  k.trim_deg = 2.0;
  const ClosedLoopResult adaptive = flyCorner("exp1_static.yaml", MappingKind::Model, k, true, true);  // 0.025 m
  const ClosedLoopResult fixed = flyCorner("exp1_static.yaml", MappingKind::Model, k, false, true);    // 2.255 m
  EXPECT_LE(adaptive.ring_drift_m, 0.06);
  EXPECT_GE(fixed.ring_drift_m, 1.5);
  const ClosedLoopResult paper = flyCorner("exp1_static.yaml", MappingKind::Paper, k, false, true);  // 2.585 m
  EXPECT_GE(paper.ring_drift_m, 1.5);
}

// Issue 12: on a drag -30 % plant the identified constants take over and stay within 10 % (exp3, the
// walking person, excites the model). Before the position prediction the tracking RMS improved on the
// fixed constants' (0.052 vs 0.074 m); with it both track well and identification must not cost.
TEST(SweepCorners, DragMinus30PercentIsIdentified) {
  Corner k;
  k.drag_scale = 0.7;
  const ClosedLoopResult adaptive = flyCorner("exp3_person.yaml", MappingKind::Model, k);
  const ClosedLoopResult fixed = flyCorner("exp3_person.yaml", MappingKind::Model, k, false);
  ASSERT_TRUE(adaptive.final_model.identified);
  EXPECT_NEAR(adaptive.final_model.drag_per_s, 0.58 * 0.7, 0.1 * 0.58 * 0.7);
  EXPECT_NEAR(adaptive.final_model.thrust_speed_mps, 17.8, 0.1 * 17.8);
  EXPECT_GE(adaptive.within_10pct_from_s, 0.0);
  std::printf("exp3 drag -30 %%: RMS identified %.3f m, fixed constants %.3f m\n", adaptive.tracking_rms_m,
              fixed.tracking_rms_m);
  EXPECT_LE(adaptive.tracking_rms_m, 0.06);
  EXPECT_LE(adaptive.tracking_rms_m, fixed.tracking_rms_m + 0.005);
  EXPECT_FALSE(fixed.final_model.identified);
}
