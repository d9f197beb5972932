// The safety scenario suite on the core-only simulation (ground truth, every physics step): no
// contact and every margin kept in each physically feasible scenario, every scenario that should
// arrive arrives; the infeasible ones are flagged by the filter itself.
#include "pf_tracker/core/sim/scenario_sim.hpp"

#include "pf_tracker/core/control/command_mapping.hpp"

#include <gtest/gtest.h>

#include <cstdio>

using namespace pf_tracker;

namespace {

const Scenario& byName(const std::vector<Scenario>& suite, const std::string& name) {
  for (const Scenario& s : suite) {
    if (s.name == name) return s;
  }
  throw std::out_of_range("no scenario " + name);
}

TEST(Scenarios, FeasibleOnesKeepEveryMarginAndArrive) {
  const std::vector<Scenario> suite = scenarioSuite();
  ASSERT_GE(suite.size(), 20u);
  int feasible = 0;
  for (const Scenario& s : suite) {
    const ScenarioResult r = runScenario(s);
    std::printf("%-24s map %.2f people %.2f drones %.2f contact %d margin %d reached %d t %.1f infeasible %d\n",
                r.name.c_str(), r.min_static_clearance_m, r.min_body_clearance_m, r.min_peer_ellipsoid_m, r.contact,
                r.margin_kept, r.reached, r.reach_time_s, r.infeasible_steps);
    EXPECT_EQ(r.own_hover_steps, 0) << s.name << ": avoidance switched off while flying";
    if (s.feasible) {
      ++feasible;
      EXPECT_FALSE(r.contact) << s.name;
      EXPECT_TRUE(r.margin_kept) << s.name << ": map " << r.min_static_clearance_m << " people "
                                 << r.min_body_clearance_m << " drones " << r.min_peer_ellipsoid_m;
    }
    if (s.expect_reached) {
      EXPECT_TRUE(r.reached) << s.name;
    }
  }
  EXPECT_GE(feasible, 15);
}

// On a weak airframe (drag and thrust gain both -30 %: full tilt at 0.21 rad gives 1.05 m/s^2, less
// than the 1.5 m/s^2 the filter's barriers plan with) the guarantee does not hold at the default tilt
// limit: the 2 m/s corridor runner and the person walking through the fleet come inside the people
// margin. At the recommended limit (tiltLimitForNominalAuthority, README "A weak airframe") both keep
// every margin again. Measured: 0.123 / 0.427 m at 0.21 rad, 0.529 / 0.562 m at 0.44 rad (margin 0.5 m).
TEST(Scenarios, AWeakAirframeKeepsThePeopleMarginWhereItsBrakingAllows) {
  // Drag and gain -30 %: full tilt gives 1.05 m/s^2 at 0.21 rad and 2.6 m/s at most. The filter plans
  // its braking on the airframe the mapping flies (the identified one once confident, here configured):
  // 0.7 of what full tilt has left at the speed the escape ends at (SafetyConfig::horizontal_decel_fraction).
  const std::vector<Scenario> suite = scenarioSuite();
  auto weak = [&](const char* name, bool model_known, double tilt_rad) {
    Scenario s = byName(suite, name);
    EXPECT_TRUE(s.feasible) << name;
    s.plant.drag_per_s *= 0.7;
    s.plant.thrust_speed_mps *= 0.7;
    if (model_known) {
      s.controller.mapping.drag_per_s = s.plant.drag_per_s;
      s.controller.mapping.thrust_speed_mps = s.plant.thrust_speed_mps;
    }
    s.controller.mapping.limits.euler_angle_max_rad = tilt_rad;
    const ScenarioResult r = runScenario(s);
    std::printf("%-22s weak airframe, model %s, tilt %.2f rad: people %.3f m, map %.3f m, infeasible steps %d\n", name,
                model_known ? "known" : "nominal", tilt_rad, r.min_body_clearance_m, r.min_static_clearance_m,
                r.infeasible_steps);
    EXPECT_FALSE(r.contact) << name;
    return r;
  };
  const double raised = tiltLimitForNominalAuthority(0.21, 0.49);
  for (const char* name : {"corridor_runner_2mps", "person_through_fleet"}) {
    // at the recommended tilt limit every margin is kept, whatever the model
    for (bool known : {false, true}) {
      const ScenarioResult r = weak(name, known, raised);
      EXPECT_TRUE(r.margin_kept) << name << ": people " << r.min_body_clearance_m << " map " << r.min_static_clearance_m;
    }
  }
  // At 0.21 rad, with the model known: the person walking at 1 m/s is escaped with the margin (it was
  // lost, 0.43 m, when the filter planned with the configured 1.5 m/s^2)...
  EXPECT_TRUE(weak("person_through_fleet", true, 0.21).margin_kept);
  // ... the runner at 2 m/s in the corridor is beyond this airframe: at 2 m/s full tilt has 0.24 m/s^2
  // left, and getting ahead of the runner needs ~4.8 m of warning (estimated from its full-tilt acceleration and 0.7 s reaction), the map reports 3.5 m. The filter
  // says so (infeasible) while it keeps the walls and loses part of the margin, not the drone.
  const ScenarioResult runner = weak("corridor_runner_2mps", true, 0.21);
  EXPECT_GT(runner.infeasible_steps, 0);
  EXPECT_GE(runner.min_static_clearance_m, 0.5);
  EXPECT_GT(runner.min_body_clearance_m, 0.25) << "half the margin at least";
  // With the nominal constants on this airframe (before the identification flight) nothing is
  // guaranteed: reported above (people 0.48 / 0.46 m, no contact).
  weak("corridor_runner_2mps", false, 0.21);
  weak("person_through_fleet", false, 0.21);
}

TEST(Scenarios, TheNarrowGapIsNotSqueezedThrough) {
  const ScenarioResult r = runScenario(byName(scenarioSuite(), "gap_0.4m_wall"));
  double max_x = -1e9;
  for (const Eigen::Vector3d& p : r.paths[0]) max_x = std::max(max_x, p.x());
  EXPECT_LT(max_x, -0.1 - 0.3 - 0.5 + 0.01);  // stays in front of the wall, outside the margin
  EXPECT_FALSE(r.reached);
}

TEST(Scenarios, ARunnerFasterThanTheDroneIsReportedInfeasible) {
  const std::vector<Scenario> suite = scenarioSuite();
  const Scenario& s = byName(suite, "corridor_runner_3mps");
  ASSERT_FALSE(s.feasible);
  const ScenarioResult r = runScenario(s);
  EXPECT_GT(r.infeasible_steps, 0);        // the filter said so while it happened
  EXPECT_GT(r.min_static_clearance_m, 0.5);  // and kept the walls hard meanwhile
}

TEST(Scenarios, TheCorridorRunnerKeepsTheMarginFromAnyStartAcrossTheCorridor) {
  // The paper's 1/d^3 repulsion between two walls 2.4 m apart has a centring stiffness of ~47 1/s:
  // with 0.1 s latency and the filter's braking limit near each wall, a drone started off the axis
  // swings between the walls and is still moving when the runner comes. With the stiffness limited
  // (and the barriers' tracking buffer) the swing is about halved and every margin is kept.
  const Scenario base = byName(scenarioSuite(), "corridor_runner_2mps");
  ASSERT_TRUE(base.feasible);
  for (double y0 : {0.0, 0.1, 0.25, -0.3}) {
    Scenario s = base;
    s.drones[0].start_W.y() = y0;
    const ScenarioResult r = runScenario(s);
    EXPECT_TRUE(r.margin_kept) << "y0 " << y0 << ": walls " << r.min_static_clearance_m << " m, runner "
                               << r.min_body_clearance_m << " m";
    EXPECT_GE(r.min_static_clearance_m, 0.5) << y0;
    EXPECT_GE(r.min_body_clearance_m, 0.5) << y0;
  }
  // The walls alone (no runner), from 0.15 m off the axis: the swing across the corridor after 8 s.
  auto swing = [&](double stiffness_max_per_s) {
    Scenario s = base;
    s.cylinders[0].start_s = s.cylinders[0].stop_s = 1e3;
    s.duration_s = 12.0;
    s.drones[0].start_W.y() = 0.15;
    s.controller.field.repulsion_stiffness_max_per_s = stiffness_max_per_s;
    const ScenarioResult r = runScenario(s);
    const double dt = 1.0 / s.control_rate_hz;
    double amplitude = 0.0;
    for (std::size_t i = 0; i < r.paths[0].size(); ++i) {
      if (i * dt > 8.0) amplitude = std::max(amplitude, std::abs(r.paths[0][i].y()));
    }
    return amplitude;
  };
  const double paper = swing(0.0), limited = swing(base.controller.field.repulsion_stiffness_max_per_s);
  EXPECT_GT(paper, 0.12) << "the paper's profile keeps swinging by about its start offset";
  EXPECT_LT(limited, 0.7 * paper) << "limited " << limited << " m, paper " << paper << " m";
}

TEST(Scenarios, WithoutTheNavigationFunctionTheUShapeTraps) {
  Scenario s = byName(scenarioSuite(), "u_shape");
  s.navigation = false;
  const ScenarioResult r = runScenario(s);
  EXPECT_FALSE(r.reached);  // the paper's field alone: the local minimum inside the U
  EXPECT_FALSE(r.contact);  // ... but the filter still keeps it off the walls
  EXPECT_TRUE(r.margin_kept);
}

}  // namespace
