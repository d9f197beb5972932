// IdentificationManeuver: the reference's shape (a triangle wave along x, then along y, through the
// hover point), its end (confident estimate, time up, abort), bad configuration named; and on the core
// closed loop: the flight identifies a mismatched airframe before TRACK, so experiment 1 is flown on it.
#include "pf_tracker/core/ident/identification_maneuver.hpp"
#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

using namespace pf_tracker;

namespace {

PlantEstimate confident() {
  PlantEstimate e;
  e.valid = true;
  e.confidence = 0.9;
  return e;
}

std::string errorOf(const IdentificationManeuverConfig& c) {
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(IdentificationManeuver, TriangleAlongXThenY) {
  IdentificationManeuverConfig c;
  c.amplitude_m = 0.5;
  c.period_s = 2.0;
  c.periods_per_axis = 2;
  IdentificationManeuver m(c);
  EXPECT_FALSE(m.running());
  EXPECT_TRUE(m.reference(0.0).offset_W.isZero());  // not started
  m.start(10.0);
  ASSERT_TRUE(m.running());
  const double speed = 4.0 * 0.5 / 2.0;
  // First period along x: 0 -> +A at P/4 -> -A at 3P/4 -> 0.
  EXPECT_NEAR(m.reference(10.0).offset_W.x(), 0.0, 1e-12);
  EXPECT_NEAR(m.reference(10.25).offset_W.x(), 0.25, 1e-12);
  EXPECT_NEAR(m.reference(10.25).velocity_W.x(), speed, 1e-12);
  EXPECT_NEAR(m.reference(10.5).offset_W.x(), 0.5, 1e-9);
  EXPECT_NEAR(m.reference(11.0).velocity_W.x(), -speed, 1e-12);
  EXPECT_NEAR(m.reference(11.5).offset_W.x(), -0.5, 1e-9);
  EXPECT_NEAR(m.reference(11.9).velocity_W.x(), speed, 1e-12);
  EXPECT_DOUBLE_EQ(m.reference(11.0).offset_W.y(), 0.0);
  // The position is the velocity's integral (a reference the field can follow without jumps).
  double x = 0.0;
  const double dt = 1e-3;
  for (double t = 10.0; t < 13.999; t += dt) x += dt * m.reference(t).velocity_W.x();
  EXPECT_NEAR(x, m.reference(14.0 - 1e-9).offset_W.x(), 1e-2);
  // After periods_per_axis periods: along y, x stays zero.
  EXPECT_NEAR(m.reference(14.5).offset_W.y(), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(m.reference(14.5).offset_W.x(), 0.0);
  EXPECT_NEAR(m.reference(14.25).velocity_W.y(), speed, 1e-12);
  // Then x again (the pattern repeats).
  EXPECT_NEAR(m.reference(18.5).offset_W.x(), 0.5, 1e-9);
  for (double t = 10.0; t < 22.0; t += 0.01) {
    EXPECT_LE(m.reference(t).offset_W.norm(), 0.5 + 1e-9);
  }
}

TEST(IdentificationManeuver, EndsWhenConfidentOrTimeIsUp) {
  IdentificationManeuverConfig c;
  c.max_duration_s = 6.0;
  c.min_confidence = 0.5;
  IdentificationManeuver m(c);
  m.start(0.0);
  PlantEstimate unsure = confident();
  unsure.confidence = 0.4;
  EXPECT_FALSE(m.update(1.0, unsure));
  PlantEstimate invalid = confident();
  invalid.valid = false;
  EXPECT_FALSE(m.update(2.0, invalid));
  EXPECT_TRUE(m.running());
  EXPECT_TRUE(m.update(3.0, confident()));
  EXPECT_TRUE(m.done());
  EXPECT_TRUE(m.identified());
  EXPECT_TRUE(m.reference(3.1).offset_W.isZero());  // back to the hover point
  EXPECT_TRUE(m.update(3.2, unsure));               // stays finished

  m.start(10.0);  // a new flight
  EXPECT_FALSE(m.done());
  EXPECT_FALSE(m.identified());
  EXPECT_FALSE(m.update(15.9, unsure));
  EXPECT_TRUE(m.update(16.0, unsure));  // gave up
  EXPECT_FALSE(m.identified());

  m.start(20.0);
  m.abort();
  EXPECT_TRUE(m.done());
  EXPECT_FALSE(m.identified());
  EXPECT_TRUE(m.reference(20.5).offset_W.isZero());
}

TEST(IdentificationManeuver, BadConfigurationIsNamed) {
  IdentificationManeuverConfig c;
  c.amplitude_m = 0.0;
  EXPECT_NE(errorOf(c).find("amplitude_m"), std::string::npos);
  c = IdentificationManeuverConfig();
  c.period_s = -1.0;
  EXPECT_NE(errorOf(c).find("period_s"), std::string::npos);
  c = IdentificationManeuverConfig();
  c.periods_per_axis = 0;
  EXPECT_NE(errorOf(c).find("periods_per_axis"), std::string::npos);
  c = IdentificationManeuverConfig();
  c.max_duration_s = 1.0;  // shorter than one period
  EXPECT_NE(errorOf(c).find("max_duration_s"), std::string::npos);
  c = IdentificationManeuverConfig();
  c.min_confidence = std::nan("");
  EXPECT_NE(errorOf(c).find("min_confidence"), std::string::npos);
  EXPECT_THROW(IdentificationManeuver{c}, std::invalid_argument);
}

// Experiment 1 on an airframe with 30 % less drag and 0.2 s of tilt lag (the core closed loop): flown
// straight on the nominal constants it overshoots; after the identification flight it meets the
// issue-12 goal (settle <= 3.2 s, overshoot <= 0.05 m) and the flight identified c1, c2 within 10 %.
// The plant is near the goal's edge (its time-optimal bound is 2.97 s, scripts/sweep.py): over 12 link
// seeds it settles in 3.04-3.18 s (3.17-3.35 s before the inner loop's gain was capped by the tilt lag).
TEST(IdentificationManeuver, IdentifiesBeforeExperimentOne) {
  auto run = [](bool maneuver) {
    ClosedLoopConfig c = experiment1(MappingKind::Model);
    c.dynamics.drag_per_s *= 0.7;
    c.dynamics.tilt_time_constant_s = 0.2;
    c.command_latency_s = 0.1;
    c.link.latency_jitter_s = 0.025;
    c.identification_maneuver = maneuver;
    c.hover_before_track_s = maneuver ? c.maneuver.max_duration_s + 1.0 : 1.0;
    return runClosedLoop(c);
  };
  const ClosedLoopResult without = run(false);
  const ClosedLoopResult with = run(true);
  std::printf("exp1, drag -30 %%, tilt lag 0.2 s: without the flight %.2f s / %.3f m, with %.2f s / %.3f m "
              "(flight over %.1f s before TRACK)\n", without.settling_time_s, without.overshoot_m,
              with.settling_time_s, with.overshoot_m, -with.maneuver_done_s);
  EXPECT_GT(without.overshoot_m, 0.05);
  ASSERT_TRUE(with.maneuver_identified);
  EXPECT_LT(with.maneuver_done_s, -1.0);  // over before TRACK, with time to settle
  EXPECT_GE(with.settling_time_s, 0.0);
  EXPECT_LE(with.settling_time_s, 3.2);
  EXPECT_LE(with.overshoot_m, 0.05);
  const DynamicsParams nominal;
  EXPECT_NEAR(with.final_model.drag_per_s / (0.7 * nominal.drag_per_s), 1.0, 0.1);
  EXPECT_NEAR(with.final_model.thrust_speed_mps / nominal.thrust_speed_mps, 1.0, 0.1);
}

// The identification flight through the mocap filter (the core loop's controller sees BodyFilter's
// estimate of noisy 120 Hz poses, as in the full stack): with the filter modelled in the identifier
// (velocity_filter_jerk_psd, the default) c1 c2 comes out within 3 %; taken as the truth, the filter's
// gain peak shows in c1 c2 (and, on shorter windows, as +20-30 % of drag).
TEST(IdentificationManeuver, IdentifiesThroughTheMocapFilter) {
  for (const auto& [drag, gain] : {std::pair<double, double>{1.0, 1.0}, {0.7, 1.3}}) {
    auto flight = [&](bool model_the_filter) {
      ClosedLoopConfig c = experiment1(MappingKind::Model);
      c.dynamics.drag_per_s *= drag;
      c.dynamics.thrust_speed_mps *= gain;
      c.mocap_filter = true;
      c.measurement_latency_s = 0.005;
      c.identification_maneuver = true;
      c.hover_before_track_s = c.maneuver.max_duration_s + 1.0;
      c.duration_s = 0.5;  // the estimate the flight leaves for TRACK
      if (!model_the_filter) c.mapping.identifier.velocity_filter_jerk_psd = 0.0;
      return runClosedLoop(c);
    };
    const ClosedLoopResult modelled = flight(true), naive = flight(false);
    const DynamicsParams nominal;
    const double c1 = nominal.drag_per_s * drag, c2 = nominal.thrust_speed_mps * gain;
    auto err = [&](const ClosedLoopResult& r) {
      return Eigen::Vector3d(r.final_model.drag_per_s / c1 - 1.0, r.final_model.thrust_speed_mps / c2 - 1.0,
                             r.final_model.drag_per_s * r.final_model.thrust_speed_mps / (c1 * c2) - 1.0);
    };
    const Eigen::Vector3d m = err(modelled), n = err(naive);
    std::printf("flight through the mocap filter, drag x%.1f gain x%.1f: c1 / c2 / c1 c2 %+.1f / %+.1f / %+.1f %% "
                "with the filter modelled, %+.1f / %+.1f / %+.1f %% without\n", drag, gain, 100 * m.x(), 100 * m.y(),
                100 * m.z(), 100 * n.x(), 100 * n.y(), 100 * n.z());
    ASSERT_TRUE(modelled.maneuver_identified);
    ASSERT_TRUE(modelled.final_model.identified);
    EXPECT_LE(std::abs(m.x()), 0.1);
    EXPECT_LE(std::abs(m.y()), 0.1);
    EXPECT_LE(std::abs(m.z()), 0.03);
    EXPECT_LT(std::abs(m.z()), std::abs(n.z()));
  }
}

// The flight pins c1 and c2 separately, not only their product. The drag shows in the legs flown at
// constant speed; with the 2 s period of sessions 5-8 (0.5 m at 1 m/s) latency and tilt lag left
// hardly any, and over 10 mocap noise seeds c1 ended between -27 % and +11 % (c2 the other way, the
// product within 2 %), following the delay estimate. With 4 s (1 m at 1 m/s), measured over the
// same seeds on two airframes: c1 -9.4 .. +5.4 %, c2 -5.3 .. +9.9 %, c1 c2 within 1 %.
TEST(IdentificationManeuver, TheFlightPinsDragAndThrustGainSeparately) {
  double worst_c1 = 0.0, worst_c2 = 0.0, worst_product = 0.0;
  for (const auto& [drag, gain] : {std::pair<double, double>{1.0, 1.0}, {0.7, 1.3}}) {
    for (unsigned seed = 1; seed <= 10; ++seed) {
      ClosedLoopConfig c = experiment1(MappingKind::Model);
      c.dynamics.drag_per_s *= drag;
      c.dynamics.thrust_speed_mps *= gain;
      c.mocap_filter = true;
      c.measurement_latency_s = 0.005;
      c.mocap_seed = seed;
      c.identification_maneuver = true;
      c.hover_before_track_s = c.maneuver.max_duration_s + 1.0;
      c.duration_s = 0.5;  // the estimate the flight leaves for TRACK
      const ClosedLoopResult r = runClosedLoop(c);
      ASSERT_TRUE(r.maneuver_identified) << "seed " << seed;
      const DynamicsParams nominal;
      const double e1 = r.final_model.drag_per_s / (nominal.drag_per_s * drag) - 1.0;
      const double e2 = r.final_model.thrust_speed_mps / (nominal.thrust_speed_mps * gain) - 1.0;
      worst_c1 = std::max(worst_c1, std::abs(e1));
      worst_c2 = std::max(worst_c2, std::abs(e2));
      worst_product = std::max(worst_product, std::abs((1.0 + e1) * (1.0 + e2) - 1.0));
    }
  }
  std::printf("identification flight, 2 airframes x 10 mocap seeds: worst c1 %.1f %%, c2 %.1f %%, c1 c2 %.1f %%\n",
              100 * worst_c1, 100 * worst_c2, 100 * worst_product);
  EXPECT_LE(worst_c1, 0.12);
  EXPECT_LE(worst_c2, 0.12);
  EXPECT_LE(worst_product, 0.02);
}
