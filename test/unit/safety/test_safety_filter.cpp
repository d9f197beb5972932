#include "pf_tracker/core/safety/safety_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace pf_tracker {
namespace {

const double kT = SafetyConfig().reaction_time_s;  // the horizontal reaction time the rows use [s]

/// The formulas below are checked on the margins themselves: no tracking buffer (tested on its own).
SafetyConfig exactMargins() {
  SafetyConfig c;
  c.tracking_buffer_m = 0.0;
  return c;
}

SafetyHazard wall(const std::string& id, double clearance_m, const Eigen::Vector3d& normal_W) {
  SafetyHazard h;
  h.id = id;
  h.kind = SafetyHazard::Kind::Static;
  h.clearance_m = clearance_m;
  h.normal_W = normal_W.normalized();
  return h;
}

TEST(MaxClosingSpeed, StopsExactlyAtTheMarginAndHasTheDocumentedLimits) {
  const double T = 0.6, a = 1.5;
  for (double h : {0.01, 0.3, 1.0, 4.0}) {
    const double c = maxClosingSpeed(h, T, a);
    EXPECT_NEAR(c * T + c * c / (2 * a), h, 1e-12) << h;  // reaction distance + braking distance
  }
  EXPECT_NEAR(maxClosingSpeed(1.0, 1e-9, a), std::sqrt(2 * a * 1.0), 1e-6);  // T -> 0: sqrt(2 a h)
  EXPECT_NEAR(maxClosingSpeed(1.0, T, 1e12), 1.0 / T, 1e-6);                // a -> inf: h / T
  EXPECT_NEAR(maxClosingSpeed(-0.1, T, a), -0.1 / T, 1e-12);                 // inside: open at 1/T
  EXPECT_NEAR(maxClosingSpeed(0.0, T, a), 0.0, 1e-15);
  // C1 at h = 0: slope 1/T from both sides
  const double eps = 1e-7;
  EXPECT_NEAR((maxClosingSpeed(eps, T, a) - maxClosingSpeed(-eps, T, a)) / (2 * eps), 1.0 / T, 1e-4);
  EXPECT_THROW(maxClosingSpeed(1.0, 0.0, a), std::invalid_argument);
  EXPECT_THROW(maxClosingSpeed(1.0, T, -1.0), std::invalid_argument);
}

TEST(SafetyConfig, ValidateNamesTheField) {
  SafetyConfig c;
  c.reaction_time_s = -1.0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reaction_time_s"), std::string::npos) << e.what();
  }
  c = SafetyConfig();
  c.speed_polygon_sides = 2;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = SafetyConfig();
  c.geofence_enabled = true;
  c.geofence_min_W = Eigen::Vector3d(0, 0, 0);
  c.geofence_max_W = Eigen::Vector3d(0.4, 5, 5);
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(SafetyFilter, CutsTheClosingSpeedTowardAWallAndLeavesTheRestAlone) {
  const SafetyFilter f{exactMargins()};
  // Wall ahead (+x) at 1.0 m hull clearance: normal from the wall toward the drone is -x.
  const std::vector<SafetyHazard> hz = {wall("wall", 1.0, -Eigen::Vector3d::UnitX())};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(2.0, 0.5, 0), hz);
  EXPECT_EQ(d.status, SafetyStatus::Active);
  const double c_max = maxClosingSpeed(0.5, kT, 1.5);
  EXPECT_NEAR(d.v_safe_W.x(), c_max, 1e-9);
  EXPECT_NEAR(d.v_safe_W.y(), 0.5, 1e-9);  // least squares: the tangential part is kept
  EXPECT_EQ(d.worst_id, "wall");
  EXPECT_NEAR(d.worst_distance_m, 0.5, 1e-12);
  // Flying away: untouched.
  const SafetyDecision away =
      f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(-2.0, 0.5, 0), hz);
  EXPECT_EQ(away.status, SafetyStatus::Ok);
  EXPECT_TRUE(away.v_safe_W.isApprox(Eigen::Vector3d(-2.0, 0.5, 0)));
}

TEST(SafetyFilter, InsideTheMarginItOpensTheGap) {
  const SafetyFilter f{exactMargins()};
  const std::vector<SafetyHazard> hz = {wall("wall", 0.3, -Eigen::Vector3d::UnitX())};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), hz);
  EXPECT_NEAR(d.v_safe_W.x(), -0.2 / kT, 1e-9);  // away from the wall at (m - d) / T
  EXPECT_LT(d.min_distance_m, 0.0);
}

TEST(SafetyFilter, MeasurementAgeLengthensTheReactionTime) {
  const SafetyFilter f{exactMargins()};
  SafetyHazard h = wall("wall", 1.0, -Eigen::Vector3d::UnitX());
  const double fresh =
      f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(3, 0, 0), {h}).v_safe_W.x();
  h.age_s = 0.2;
  const double old =
      f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(3, 0, 0), {h}).v_safe_W.x();
  EXPECT_NEAR(old, maxClosingSpeed(0.5, kT + 0.2, 1.5), 1e-9);
  EXPECT_LT(old, fresh);
  h.age_s = 5.0;  // beyond max_measurement_age_s
  EXPECT_THROW(f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(3, 0, 0), {h}),
               std::invalid_argument);
}

TEST(SafetyFilter, ABodyComingAtTheDroneMakesItFlee) {
  const SafetyFilter f{exactMargins()};
  SafetyHazard body;
  body.id = "person";
  body.kind = SafetyHazard::Kind::Body;
  body.clearance_m = 1.2;
  body.normal_W = Eigen::Vector3d::UnitY();  // the person is on -y, walking +y at 1.5 m/s
  body.velocity_W = Eigen::Vector3d(0, 1.5, 0);
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {body});
  EXPECT_EQ(d.status, SafetyStatus::Active);
  EXPECT_NEAR(d.v_safe_W.y(), 1.5 - maxClosingSpeed(0.7, kT, 1.5), 1e-9);
}

TEST(SafetyFilter, ABodyFasterThanTheDroneIsInfeasibleButTheWallStaysHard) {
  SafetyConfig c = exactMargins();
  const SafetyFilter f{c};
  SafetyHazard body;
  body.id = "runner";
  body.kind = SafetyHazard::Kind::Body;
  body.clearance_m = 0.6;
  body.normal_W = Eigen::Vector3d::UnitX();
  body.velocity_W = Eigen::Vector3d(4.0, 0, 0);  // faster than speed_limit 2.5
  // A wall behind the drone (+x side) at 0.8 m.
  const std::vector<SafetyHazard> hz = {body, wall("wall", 0.8, -Eigen::Vector3d::UnitX())};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), hz);
  EXPECT_EQ(d.status, SafetyStatus::Infeasible);
  EXPECT_GT(d.relaxation_mps, 0.0);
  // The wall's row holds exactly: the drone does not flee into it.
  EXPECT_LE(d.v_safe_W.x(), maxClosingSpeed(0.3, kT, 1.5) + 1e-8);
  // ... and it uses all of the room the wall leaves to get away from the body.
  EXPECT_NEAR(d.v_safe_W.x(), maxClosingSpeed(0.3, kT, 1.5), 1e-6);
}

TEST(SafetyFilter, ReciprocalPeersTakeHalfTheBudgetEach) {
  const SafetyFilter f{exactMargins()};
  const Eigen::Vector3d p1(0, 0, 1), p2(2.0, 0, 1);
  SafetyHazard peer_of_1;
  peer_of_1.id = "drone2";
  peer_of_1.kind = SafetyHazard::Kind::Peer;
  peer_of_1.peer_position_W = p2;
  SafetyHazard peer_of_2 = peer_of_1;
  peer_of_2.id = "drone1";
  peer_of_2.peer_position_W = p1;
  const SafetyDecision d1 = f.filter(p1, Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 0, 0), {peer_of_1});
  const SafetyDecision d2 = f.filter(p2, Eigen::Vector3d::Zero(), Eigen::Vector3d(-2, 0, 0), {peer_of_2});
  const double c_pair = maxClosingSpeed(2.0 - 0.6 - 0.2, kT, 1.5);
  EXPECT_NEAR(d1.v_safe_W.x(), 0.5 * c_pair, 1e-9);
  EXPECT_NEAR(-d2.v_safe_W.x(), 0.5 * c_pair, 1e-9);
  EXPECT_NEAR(d1.v_safe_W.x() - d2.v_safe_W.x(), c_pair, 1e-9);  // the halves add up to the pair's budget
  // A non-cooperative (stale) peer: full responsibility, with its velocity.
  peer_of_1.cooperative = false;
  peer_of_1.velocity_W = Eigen::Vector3d(-1.0, 0, 0);
  const SafetyDecision d3 = f.filter(p1, Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 0, 0), {peer_of_1});
  EXPECT_NEAR(d3.v_safe_W.x(), c_pair - 1.0, 1e-9);
}

TEST(SafetyFilter, DownwashEllipsoidIsTallerThanWide) {
  const SafetyFilter f{exactMargins()};
  SafetyHazard peer;
  peer.id = "drone2";
  peer.kind = SafetyHazard::Kind::Peer;
  // 1.0 m straight above: inside the 1.2 m vertical extent (plus margin).
  peer.peer_position_W = Eigen::Vector3d(0, 0, 2.0);
  const std::vector<SafetyRow> above = f.rows(Eigen::Vector3d(0, 0, 1.0), {peer});
  EXPECT_LT(above[0].distance_m, 0.0);
  EXPECT_NEAR(above[0].distance_m, (0.5 * 1.0 - 0.6 - 0.2) / 0.5, 1e-12);  // physical metres along z
  EXPECT_NEAR(above[0].row.normal.z(), -1.0, 1e-12);
  // 1.0 m beside: outside.
  peer.peer_position_W = Eigen::Vector3d(1.0, 0, 1.0);
  const std::vector<SafetyRow> beside = f.rows(Eigen::Vector3d(0, 0, 1.0), {peer});
  EXPECT_NEAR(beside[0].distance_m, 1.0 - 0.6 - 0.2, 1e-12);
  // The row's normal is the ellipsoid's (not the centre line's) on a diagonal.
  peer.peer_position_W = Eigen::Vector3d(1.0, 0, 2.0);
  const std::vector<SafetyRow> diag = f.rows(Eigen::Vector3d(0, 0, 1.0), {peer});
  EXPECT_GT(std::abs(diag[0].row.normal.x()), 2.0 * std::abs(diag[0].row.normal.z()));
}

TEST(SafetyFilter, GeofenceFacesAreRowsOfTheSameProblem) {
  SafetyConfig c = exactMargins();
  c.geofence_enabled = true;
  c.geofence_min_W = Eigen::Vector3d(-3, -3, 0);
  c.geofence_max_W = Eigen::Vector3d(3, 3, 3);
  const SafetyFilter f{c};
  // 1.0 m from +x face, an obstacle pushing the drone toward it: both decided together.
  SafetyHazard h = wall("pole", 0.4, Eigen::Vector3d::UnitX());  // inside the margin: wants +x at 0.1 / T
  const SafetyDecision d = f.filter(Eigen::Vector3d(2.0, 0, 1.5), Eigen::Vector3d::Zero(), Eigen::Vector3d(3, 0, 0), {h});
  EXPECT_EQ(d.status, SafetyStatus::Active);
  EXPECT_NEAR(d.v_safe_W.x(), maxClosingSpeed(1.0 - 0.25, kT, 1.5), 1e-9);
  EXPECT_EQ(d.worst_id, "geofence:+x");
}

TEST(SafetyFilter, SpeedPolygonBoundsTheCommand) {
  const SafetyFilter f{exactMargins()};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(5, 5, 3), {});
  EXPECT_LE(d.v_safe_W.head<2>().norm(), 2.5 / std::cos(M_PI / 12) + 1e-9);
  EXPECT_NEAR(d.v_safe_W.z(), 0.7, 1e-9);
}

TEST(SafetyFilter, HeadOnStallGetsARightHandSidestep) {
  const SafetyFilter f{exactMargins()};
  // A person standing straight ahead (+x) at the margin: the wish is exactly into them.
  SafetyHazard person = wall("person", 0.5, -Eigen::Vector3d::UnitX());
  person.kind = SafetyHazard::Kind::Body;
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(1.5, 0, 0), {person});
  EXPECT_TRUE(d.sidestep);
  EXPECT_LT(d.v_safe_W.y(), -0.5);  // right of +x is -y
  EXPECT_LE(d.v_safe_W.x(), 1e-9);
}

TEST(SafetyFilter, AWishIntoAWallGetsNoSidestep) {
  const SafetyFilter f{exactMargins()};
  // A corridor along x (walls at +-y): the field's push from the north wall points into the south
  // one. A sidestep would run the drone along the corridor; the filter only cuts the push.
  const std::vector<SafetyHazard> hz = {wall("south", 0.9, Eigen::Vector3d::UnitY()),
                                        wall("north", 0.75, -Eigen::Vector3d::UnitY())};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, -2.5, 0), hz);
  EXPECT_EQ(d.status, SafetyStatus::Active);
  EXPECT_FALSE(d.sidestep);
  EXPECT_NEAR(d.v_safe_W.x(), 0.0, 1e-9);
  EXPECT_NEAR(d.v_safe_W.y(), -maxClosingSpeed(0.4, kT, 1.5), 1e-6);
}

TEST(SafetyFilter, MeasuredViolationIsReported) {
  const SafetyFilter f{exactMargins()};
  const std::vector<SafetyHazard> hz = {wall("wall", 0.6, -Eigen::Vector3d::UnitX())};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d(2.0, 0, 0), Eigen::Vector3d::Zero(), hz);
  EXPECT_TRUE(d.measured_violation);
}

TEST(SafetyFilter, BadHazardsAreRejectedByName) {
  const SafetyFilter f{exactMargins()};
  SafetyHazard h = wall("w", 1.0, Eigen::Vector3d::UnitX());
  h.normal_W = Eigen::Vector3d(2, 0, 0);
  try {
    f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {h});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hazards[0] (w).normal_W"), std::string::npos) << e.what();
  }
  h = wall("w", std::nan(""), Eigen::Vector3d::UnitX());
  EXPECT_THROW(f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {h}),
               std::invalid_argument);
}

TEST(SafetyFilter, DisabledPassesThrough) {
  SafetyConfig c = exactMargins();
  c.enabled = false;
  const SafetyFilter f{c};
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(9, 0, 0),
                                    {wall("w", 0.1, -Eigen::Vector3d::UnitX())});
  EXPECT_EQ(d.status, SafetyStatus::Disabled);
  EXPECT_EQ(d.v_safe_W.x(), 9.0);
}

// Property: whatever the hazards, a feasible decision satisfies every row, and an infeasible one
// satisfies every Hard and Firm row and violates the rest by at most its relaxation.
TEST(SafetyFilter, EveryDecisionSatisfiesItsRows) {
  SafetyConfig c = exactMargins();
  c.geofence_enabled = true;
  const SafetyFilter f{c};
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int infeasible = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p(3 * g(rng), 3 * g(rng), 1.5 + 0.5 * g(rng));
    std::vector<SafetyHazard> hz;
    const int n = static_cast<int>(u(rng) * 12);
    for (int i = 0; i < n; ++i) {
      SafetyHazard h;
      h.id = "h" + std::to_string(i);
      const double r = u(rng);
      h.kind = r < 0.4 ? SafetyHazard::Kind::Static : r < 0.7 ? SafetyHazard::Kind::Body : SafetyHazard::Kind::Peer;
      h.clearance_m = 0.2 + 2.0 * u(rng);
      h.normal_W = Eigen::Vector3d(g(rng), g(rng), 0.3 * g(rng)).normalized();
      h.velocity_W = h.kind == SafetyHazard::Kind::Static ? Eigen::Vector3d::Zero()
                                                          : Eigen::Vector3d(2 * g(rng), 2 * g(rng), 0.2 * g(rng));
      h.peer_position_W = p + Eigen::Vector3d(2 * g(rng), 2 * g(rng), g(rng));
      h.cooperative = u(rng) < 0.7;
      h.age_s = 0.1 * u(rng);
      hz.push_back(h);
    }
    const Eigen::Vector3d wish(3 * g(rng), 3 * g(rng), g(rng));
    const SafetyDecision d = f.filter(p, Eigen::Vector3d::Zero(), wish, hz);
    infeasible += d.status == SafetyStatus::Infeasible ? 1 : 0;
    for (const SafetyRow& r : d.rows) {
      const double slack = r.row.normal.dot(d.v_safe_W) - r.row.offset;
      if (d.status != SafetyStatus::Infeasible || r.row.tier == QpRow::Tier::Hard) {
        EXPECT_GE(slack, -1e-8) << "problem " << k << " row " << r.id;
      } else {
        EXPECT_GE(slack, -d.relaxation_mps - 1e-8) << "problem " << k << " row " << r.id;
      }
    }
  }
  EXPECT_GT(infeasible, 20);
}


TEST(SafetyFilter, TheTrackingBufferMovesEveryBarrierOutByItsSize) {
  // The barriers plan with margin + buffer, so the velocity loop's lag eats the buffer, not the margin.
  SafetyConfig buffered = exactMargins();
  buffered.tracking_buffer_m = 0.05;
  const SafetyFilter with{buffered}, without{exactMargins()};
  const Eigen::Vector3d p(0, 0, 1);
  SafetyHazard body = wall("person", 1.2, Eigen::Vector3d(0, -1, 0));
  body.kind = SafetyHazard::Kind::Body;
  const std::vector<SafetyRow> a = with.rows(p, {wall("w", 1.0, Eigen::Vector3d(-1, 0, 0)), body});
  const std::vector<SafetyRow> b = without.rows(p, {wall("w", 0.95, Eigen::Vector3d(-1, 0, 0)),
                                                    [&] { SafetyHazard h = body; h.clearance_m = 1.15; return h; }()});
  ASSERT_GE(a.size(), 2u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(a[i].distance_m, b[i].distance_m, 1e-12) << a[i].id;
    EXPECT_NEAR(a[i].row.offset, b[i].row.offset, 1e-12) << a[i].id;
  }
  EXPECT_NEAR(a[0].distance_m, 1.0 - 0.5 - 0.05, 1e-12);
  // flown at the wall: the filtered speed toward it is the buffered barrier's, 0.05 m short of the margin
  const SafetyDecision d = with.filter(p, Eigen::Vector3d::Zero(), Eigen::Vector3d(2, 0, 0),
                                       {wall("w", 0.55, Eigen::Vector3d(-1, 0, 0))});
  EXPECT_NEAR(d.v_safe_W.x(), 0.0, 1e-9);
  buffered.tracking_buffer_m = -0.01;
  EXPECT_THROW(buffered.validate(), std::invalid_argument);
}

TEST(SafetyFilter, TheBrakingFollowsTheAirframeAndTheSpeedTheEscapeEndsAt) {
  const SafetyFilter f{exactMargins()};
  SafetyAirframe nominal;  // c1 0.58, c2 sin(0.21) 3.71: full tilt 2.15 m/s^2, 0.7 of it > 1.5
  SafetyAirframe weak;     // drag and gain -30 %: full tilt 1.05 m/s^2
  weak.drag_per_s = 0.58 * 0.7;
  weak.full_tilt_speed_mps = 17.8 * 0.7 * std::sin(0.21);
  EXPECT_DOUBLE_EQ(f.horizontalDecel(nominal, 0.0), 1.5);                  // the configured cap
  EXPECT_NEAR(f.horizontalDecel(weak, 0.0), 0.7 * 0.406 * 2.598, 2e-3);   // 0.74 m/s^2
  // Fleeing a body at 2 m/s ends at 2 m/s, where drag takes most of full tilt.
  EXPECT_NEAR(f.horizontalDecel(nominal, 2.0), 0.7 * 0.58 * (3.71 - 2.0), 3e-3);
  EXPECT_DOUBLE_EQ(f.horizontalDecel(nominal, -1.0), 1.5);  // moving away: as the map
  EXPECT_DOUBLE_EQ(f.horizontalDecel(weak, 2.45), 0.05);    // nearly as fast as the drone: the floor
  // Faster than the drone can flee (its 2.6 m/s full tilt, the nominal one's 2.5 m/s speed limit):
  // beyond the guarantee, the configured braking (the row stays feasible far away, the dodge acts).
  EXPECT_DOUBLE_EQ(f.horizontalDecel(weak, 3.0), 1.5);
  EXPECT_DOUBLE_EQ(f.horizontalDecel(nominal, 2.5), 1.5);
  EXPECT_LT(f.horizontalDecel(nominal, 2.49), 0.7 * 0.58 * 1.3);
  // The rows use it: a wall, and a person walking at the drone.
  SafetyHazard body = wall("person", 1.2, Eigen::Vector3d::UnitY());
  body.kind = SafetyHazard::Kind::Body;
  body.velocity_W = Eigen::Vector3d(0, 1.5, 0);
  const std::vector<SafetyHazard> hz = {wall("w", 1.5, -Eigen::Vector3d::UnitX()), body};
  const std::vector<SafetyRow> rows = f.rows(Eigen::Vector3d::Zero(), hz, weak);
  EXPECT_NEAR(rows[0].max_closing_mps, maxClosingSpeed(1.0, kT, f.horizontalDecel(weak, 0.0)), 1e-12);
  EXPECT_NEAR(rows[1].max_closing_mps, maxClosingSpeed(0.7, kT, f.horizontalDecel(weak, 1.5)), 1e-12);
  EXPECT_LT(rows[1].max_closing_mps, f.rows(Eigen::Vector3d::Zero(), hz)[1].max_closing_mps);
  const SafetyDecision d = f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), hz, weak);
  EXPECT_NEAR(d.horizontal_decel_mps2, f.horizontalDecel(weak, 0.0), 1e-12);
  EXPECT_NEAR(d.v_safe_W.y(), 1.5 - rows[1].max_closing_mps, 1e-9);  // flees earlier than on the nominal one
  // Without an airframe every row plans with the configured 1.5 m/s^2.
  EXPECT_DOUBLE_EQ(f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), hz)
                       .horizontal_decel_mps2, 1.5);
  // A bad airframe is named; a fraction of 0 turns the scaling off.
  SafetyAirframe bad = weak;
  bad.drag_per_s = std::nan("");
  try {
    f.filter(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), hz, bad);
    ADD_FAILURE() << "a NaN drag was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SafetyAirframe.drag_per_s"), std::string::npos) << e.what();
  }
  SafetyConfig off = exactMargins();
  off.horizontal_decel_fraction = 0.0;
  EXPECT_DOUBLE_EQ(SafetyFilter(off).horizontalDecel(weak, 2.0), 1.5);
  off.horizontal_decel_fraction = 1.5;
  EXPECT_THROW(off.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace pf_tracker
