// Formations in the core fleet simulation (ControllerCore with its safety filter + Formation slot
// assignment + the emulated dynamics, as the nodelets run them): three drones around a walking person
// with a leave and a join, and 10- and 50-drone fleets that swap across a room into formations and
// follow walking targets. Judged on ground truth at every step: no separation violation ever.
#include "pf_tracker/core/sim/scenario_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace pf_tracker;

namespace {
double pathLength(const std::vector<Eigen::Vector3d>& p) {
  double s = 0.0;
  for (std::size_t k = 1; k < p.size(); ++k) s += (p[k] - p[k - 1]).head<2>().norm();
  return s;
}

void expectNoViolation(const Scenario& s, const ScenarioResult& r) {
  const SafetyConfig safety = effectiveSafetyConfig(s.controller);
  EXPECT_FALSE(r.contact) << s.name;
  EXPECT_GE(r.min_peer_ellipsoid_m, safety.peer_margin_m) << s.name << ": drones closer than the peer margin";
  EXPECT_GE(r.min_body_clearance_m, safety.body_margin_m) << s.name << ": a drone inside a person's margin";
  ASSERT_FALSE(r.min_peer_center_per_step_m.empty());
  const double worst = *std::min_element(r.min_peer_center_per_step_m.begin(), r.min_peer_center_per_step_m.end());
  EXPECT_GE(worst, safety.peer_horizontal_m + safety.peer_margin_m) << s.name << ": closest centres on some step";
}
}  // namespace

TEST(FormationSim, ThreeDronesFollowTheWalkingPersonAt120Degrees) {
  const Scenario s = formationPersonScenario(false);
  const ScenarioResult r = runScenario(s);
  expectNoViolation(s, r);
  ASSERT_EQ(r.target_paths.size(), 1u);
  EXPECT_GT(pathLength(r.target_paths[0]), 12.0) << "the person must walk for the test to mean anything";
  EXPECT_EQ(r.slot_assignments, 1);
  // measured 0.148 / 0.50 m and 9.9 deg (the person walks <= 0.8 m/s)
  EXPECT_LT(r.slot_error_rms_m, 0.25);
  EXPECT_LT(r.slot_error_max_m, 0.80);
  EXPECT_LT(r.spacing_error_max_deg, 20.0);
  EXPECT_EQ(r.infeasible_steps, 0);
  EXPECT_EQ(r.own_hover_steps, 0);
}

TEST(FormationSim, LeaveAndJoinReassignWhileTheOthersFly) {
  const Scenario s = formationPersonScenario(true);
  const ScenarioResult r = runScenario(s);
  expectNoViolation(s, r);
  EXPECT_EQ(r.slot_assignments, 3) << "start, leave, join";
  // between the leave (25 s) and the join (40 s) two drones hold the ring, 180 deg apart; after, three
  const auto& slots = r.slot_paths[0];
  const std::size_t k_between = static_cast<std::size_t>(35.0 * s.control_rate_hz);
  const std::size_t k_after = slots.size() - 1;
  ASSERT_EQ(slots[k_between].size(), 2u);
  EXPECT_EQ(slots[k_after].size(), 3u);
  for (const auto& m : slots[k_between]) EXPECT_NE(m.first, "drone3");
  const Eigen::Vector3d target = r.target_paths[0][k_between];
  const Eigen::Vector3d a = slots[k_between][0].second - target, b = slots[k_between][1].second - target;
  EXPECT_NEAR(std::acos(a.head<2>().normalized().dot(b.head<2>().normalized())) * 180.0 / M_PI, 180.0, 1.0);
  EXPECT_LT(r.slot_error_rms_m, 0.25) << "judged from 8 s after every event";  // measured 0.120 m
  EXPECT_LT(r.spacing_error_max_deg, 20.0);                                  // measured 11.5 deg
}

TEST(FormationSim, RingTurningWithTheHeadingStaysSafe) {
  // The ring turns with the walker (<= 0.3 rad/s): every slot also orbits, and the cooperative peer
  // rows of the safety filter (each drone's OWN velocity toward a peer is bounded) slow the drones
  // that chase a slot past a neighbour. Measured: slot RMS 0.49 m, spacing error up to 43 deg.
  Scenario s = formationPersonScenario(false);
  s.formations[0].config.frame = FormationFrame::Heading;
  const ScenarioResult r = runScenario(s);
  expectNoViolation(s, r);
  double turned = 0.0;  // how far the ring turned: the bearing of drone1's slot around the person
  const auto& slots = r.slot_paths[0];
  for (std::size_t k = 1; k < slots.size(); ++k) {
    const Eigen::Vector3d a = slots[k - 1][0].second - r.target_paths[0][k - 1];
    const Eigen::Vector3d b = slots[k][0].second - r.target_paths[0][k];
    turned += std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y()));
  }
  EXPECT_GT(turned, M_PI) << "the ring must turn for the test to mean anything";
  EXPECT_LT(r.slot_error_rms_m, 0.7);
}

TEST(FormationSim, TenDronesSwapIntoFormationsWithoutAViolation) {
  const Scenario s = fleetScaleScenario(10);
  const ScenarioResult r = runScenario(s);
  expectNoViolation(s, r);
  EXPECT_EQ(r.slot_assignments, 2);
  EXPECT_LT(r.slot_error_rms_m, 0.4);  // measured 0.243 m
}

TEST(FormationSim, FiftyDronesSwapIntoFormationsWithoutAViolation) {
  const Scenario s = fleetScaleScenario(50);
  const ScenarioResult r = runScenario(s);
  expectNoViolation(s, r);
  EXPECT_EQ(r.slot_assignments, 10);
  EXPECT_LT(r.slot_error_rms_m, 0.8);  // measured 0.616 m (one drone of 50 is held back behind a ring)
}
