// PlantIdentifier in the core closed loop (field + mapping + emulated airframe, runClosedLoop), on the
// goal-domain corners of make sweep where it used to miss the 10 % bound (issue 12), judged against
// the airframe's true constants:
// - a 2 deg flat trim while the drone yaws (exp 2): a world-frame bias could not fit a trim that turns
//   with the drone, the drag absorbed it (c1 -18 %, c2 +23 % before);
// - a yawing drone on a slow tilt (exp 2, tilt lag 0.2 s): the tilt lag is in the body frame (c1 +12 %);
// - a fast plant with little excitation (exp 4, drag and gain x1.3): the prior pulled the estimate back
//   toward nominal (c1 -15 %);
// - one approach only (exp 1): the latency is chosen by the fit of all the data, not by the candidate
//   that converged fastest (0.05 s chosen for 0.1 s, c1 +30 % in use before);
// - an airframe with 3 x the nominal drag is rejected and the mapping keeps the nominal constants.
#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

using namespace pf_tracker;

namespace {

const std::string kScenarios = std::string(PF_SOURCE_DIR) + "/config/scenarios/";

struct Corner {
  std::string scenario;
  double drag_scale = 1.0, gain_scale = 1.0, tilt_lag_s = 0.1, latency_s = 0.1, trim_deg = 0.0;
};

// As make sweep's `model` variant flies it (pf_sweep_core): jitter +-25 % of the latency.
ClosedLoopResult fly(const Corner& k, ClosedLoopConfig* out_config = nullptr) {
  ClosedLoopConfig c = experimentFromScenario(kScenarios + k.scenario, "drone_m", MappingKind::Model);
  c.mapping.heading_prediction = true;
  const DynamicsParams nominal;
  c.dynamics.drag_per_s = nominal.drag_per_s * k.drag_scale;
  c.dynamics.thrust_speed_mps = nominal.thrust_speed_mps * k.gain_scale;
  c.dynamics.tilt_time_constant_s = k.tilt_lag_s;
  c.dynamics.trim_roll_rad = c.dynamics.trim_pitch_rad = k.trim_deg * M_PI / 180.0;
  c.command_latency_s = k.latency_s;
  c.link.latency_jitter_s = 0.25 * k.latency_s;
  c.link.seed = 7;
  if (out_config) *out_config = c;
  return runClosedLoop(c);
}

void expectConverged(const Corner& k) {
  ClosedLoopConfig c;
  const ClosedLoopResult r = fly(k, &c);
  const double e1 = r.final_model.drag_per_s / c.dynamics.drag_per_s - 1.0;
  const double e2 = r.final_model.thrust_speed_mps / c.dynamics.thrust_speed_mps - 1.0;
  std::printf("%s drag x%.1f gain x%.1f tilt %.1f s latency %.2f s trim %.0f deg: c1 %+.1f %%, c2 %+.1f %%, latency %.3f s, "
              "confidence %.2f, in use from %.1f s\n",
              k.scenario.c_str(), k.drag_scale, k.gain_scale, k.tilt_lag_s, k.latency_s, k.trim_deg, 100 * e1, 100 * e2,
              r.final_estimate.delay_s, r.final_estimate.confidence, r.identified_from_s);
  EXPECT_TRUE(r.final_model.identified) << k.scenario;
  EXPECT_LE(std::abs(e1), 0.1) << k.scenario << ": c1 " << r.final_model.drag_per_s << " true " << c.dynamics.drag_per_s;
  EXPECT_LE(std::abs(e2), 0.1) << k.scenario << ": c2 " << r.final_model.thrust_speed_mps << " true "
                               << c.dynamics.thrust_speed_mps;
}

}  // namespace

TEST(IdentClosedLoop, AFlatTrimTurningWithTheDroneIsNotTakenForDrag) {
  expectConverged({"exp2_obstacle.yaml", 0.7, 1.3, 0.2, 0.15, 2.0});
  expectConverged({"exp2_obstacle.yaml", 0.7, 0.7, 0.1, 0.05, 2.0});
}

TEST(IdentClosedLoop, TheTiltLagActsInTheBodyFrameWhileTheDroneYaws) {
  expectConverged({"exp2_obstacle.yaml", 0.7, 1.3, 0.2, 0.15, 0.0});
}

TEST(IdentClosedLoop, TheNominalPriorDoesNotPullAFastPlantBack) {
  expectConverged({"exp4_rectangle.yaml", 1.3, 1.3, 0.1, 0.05, 0.0});
}

TEST(IdentClosedLoop, TheLatencyIsChosenByTheFitOfAllTheData) {
  ClosedLoopConfig c;
  const ClosedLoopResult r = fly({"exp1_static.yaml", 0.7, 0.7, 0.1, 0.1, 0.0}, &c);
  std::printf("exp1 drag x0.7 gain x0.7: latency %.3f s, c1 %.3f (true %.3f), c2 %.2f (true %.2f), confidence %.2f\n",
              r.final_estimate.delay_s, r.final_estimate.drag_per_s, c.dynamics.drag_per_s,
              r.final_estimate.thrust_speed_mps, c.dynamics.thrust_speed_mps, r.final_estimate.confidence);
  ASSERT_TRUE(r.final_estimate.valid);
  EXPECT_NEAR(r.final_estimate.delay_s, 0.1, 0.026);
  EXPECT_NEAR(r.final_estimate.drag_per_s, c.dynamics.drag_per_s, 0.1 * c.dynamics.drag_per_s);
  EXPECT_NEAR(r.final_estimate.thrust_speed_mps, c.dynamics.thrust_speed_mps, 0.1 * c.dynamics.thrust_speed_mps);
  // Whatever the confidence, what the mapping flew with is the estimate or the nominal constants.
  if (r.final_model.identified) {
    EXPECT_DOUBLE_EQ(r.final_model.drag_per_s, r.final_estimate.drag_per_s);
  } else {
    EXPECT_DOUBLE_EQ(r.final_model.drag_per_s, 0.58);
  }
}

TEST(IdentClosedLoop, AnAirframeWithThreeTimesTheDragIsRejected) {
  ClosedLoopConfig c;
  const ClosedLoopResult r = fly({"exp4_rectangle.yaml", 3.0, 1.0, 0.1, 0.1, 0.0}, &c);
  EXPECT_GT(r.final_estimate.updates, 20u) << "it learnt";
  EXPECT_FALSE(r.final_estimate.valid) << "3 x nominal is outside the [0.5, 2] bounds";
  EXPECT_FALSE(r.final_model.identified);
  EXPECT_LT(r.identified_from_s, 0.0) << "never in use";
  EXPECT_DOUBLE_EQ(r.final_model.drag_per_s, 0.58);
  EXPECT_DOUBLE_EQ(r.final_model.thrust_speed_mps, 17.8);
}
