// The formation ring: slot geometry (bearing, radius, height), heading vs world frame, the slot's
// velocity (target + ring turn, checked against a finite difference), membership and re-assignment.
#include "pf_tracker/core/fleet/formation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

using namespace pf_tracker;

namespace {
constexpr double kPi = 3.14159265358979323846;

FormationConfig ring3(FormationFrame frame = FormationFrame::Heading) {
  FormationConfig c;
  c.name = "f";
  c.target = "person";
  c.frame = frame;
  c.radius_m = 1.5;
  c.height_m = 1.2;
  for (double deg : {180.0, 60.0, -60.0}) {
    FormationSlotSpec s;
    s.bearing_rad = deg * kPi / 180.0;
    c.slots.push_back(s);
  }
  c.drones = {"a", "b", "c"};
  return c;
}

double wrapAngleForTest(double a) { return std::atan2(std::sin(a), std::cos(a)); }

double bearingDeg(const SlotState& s, const Eigen::Vector3d& target) {
  const Eigen::Vector3d d = s.position_W - target;
  return std::atan2(d.y(), d.x()) * 180.0 / kPi;
}
}  // namespace

TEST(FormationGeometry, SlotsOnTheRingAtTheirBearingsAndHeights) {
  FormationConfig c = ring3();
  c.slots[1].radius_m = 2.0;
  c.slots[2].height_m = 1.8;
  FormationGeometry g(c);
  const Eigen::Vector3d target(1, 2, 0.9);
  g.update(target, Eigen::Vector3d(0, 0.5, 0), 0.0);  // walking +y: heading 90 deg
  const auto s = g.slots(3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR((s[0].position_W - target).head<2>().norm(), 1.5, 1e-12);
  EXPECT_NEAR((s[1].position_W - target).head<2>().norm(), 2.0, 1e-12);
  EXPECT_NEAR(bearingDeg(s[0], target), -90.0, 1e-9);  // 180 deg from the heading: behind the walker
  EXPECT_NEAR(bearingDeg(s[1], target), 150.0, 1e-9);
  EXPECT_NEAR(s[0].position_W.z(), 1.2, 1e-12);
  EXPECT_NEAR(s[2].position_W.z(), 1.8, 1e-12);
  EXPECT_NEAR(s[0].velocity_W.y(), 0.5, 1e-12);  // no turn: the slot moves with the target
}

TEST(FormationGeometry, WorldFrameKeepsBearingsHeadingFrameTurns) {
  FormationGeometry world(ring3(FormationFrame::World));
  FormationGeometry heading(ring3(FormationFrame::Heading));
  const Eigen::Vector3d target(0, 0, 0);
  for (int k = 0; k <= 100; ++k) {  // 10 s walking +y: the heading ring turns to 90 deg
    world.update(target, Eigen::Vector3d(0, 1, 0), 0.1 * k);
    heading.update(target, Eigen::Vector3d(k == 0 ? 1 : 0, k == 0 ? 0 : 1, 0), 0.1 * k);
  }
  EXPECT_NEAR(bearingDeg(world.slots(3)[0], target), 180.0, 1e-9);
  EXPECT_NEAR(heading.headingRad(), kPi / 2, 1e-9);
  EXPECT_NEAR(bearingDeg(heading.slots(3)[0], target), -90.0, 1e-9);
}

TEST(FormationGeometry, TurnIsRateLimitedAndSlotVelocityIsItsDerivative) {
  FormationConfig c = ring3();
  c.heading_rate_limit_radps = 0.5;
  FormationGeometry g(c);
  const double dt = 0.01;
  g.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0.0);
  // the person turns on the spot to walk -y: the ring may turn at 0.5 rad/s only
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  const Eigen::Vector3d v(0, -1, 0);
  std::vector<SlotState> before = g.slots(3);
  for (int k = 1; k <= 50; ++k) {
    target += v * dt;
    g.update(target, v, k * dt);
    const std::vector<SlotState> after = g.slots(3);
    EXPECT_NEAR(std::abs(g.headingRateRadps()), 0.5, 1e-9);
    for (std::size_t i = 0; i < 3; ++i) {
      const Eigen::Vector3d fd = (after[i].position_W - before[i].position_W) / dt;
      // the analytic velocity is at the end of the step; the finite difference in its middle
      EXPECT_LT((fd - after[i].velocity_W).norm(), 1.5 * 0.5 * 0.5 * dt + 1e-6) << "slot " << i;
    }
    before = after;
  }
  EXPECT_NEAR(g.headingRad(), -0.25, 1e-9);  // 0.5 s at 0.5 rad/s, clockwise toward -90 deg
}

TEST(FormationGeometry, StandingTargetKeepsItsLastHeading) {
  FormationGeometry g(ring3());
  g.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0), 0.0);
  g.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.05, -0.05, 0), 0.1);  // below heading_min_speed
  EXPECT_NEAR(g.headingRad(), kPi / 2, 1e-12);
}

TEST(Formation, AssignsMinimumTravelAndReassignsOnLeaveAndJoin) {
  FormationConfig c = ring3(FormationFrame::World);
  c.even_spacing = true;  // a leave re-spaces the ring to 180 deg, a join back to 120 deg
  Formation f(c);
  const Eigen::Vector3d target(0, 0, 0);
  // drones near the slots at 180, 60, -60 deg but listed in another order
  std::vector<Eigen::Vector3d> p = {{0.8, 1.4, 1.2}, {0.8, -1.4, 1.2}, {-1.6, 0.1, 1.2}};
  ASSERT_TRUE(f.update(target, Eigen::Vector3d::Zero(), 0.0, p));
  std::set<int> slots;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT((f.slotOf(i).position_W - p[i]).norm(), 0.3) << "member " << i << " got a far slot";
    slots.insert(f.slotOf(i).index);
  }
  EXPECT_EQ(slots.size(), 3u);
  EXPECT_FALSE(f.update(target, Eigen::Vector3d::Zero(), 0.1, p)) << "no re-assignment without a change";

  f.leave("b");
  EXPECT_FALSE(f.assigned());
  p.erase(p.begin() + 1);
  ASSERT_TRUE(f.update(target, Eigen::Vector3d::Zero(), 0.2, p));
  ASSERT_EQ(f.allSlots().size(), 2u);
  const double spacing = std::abs(bearingDeg(f.slotOf(0), target) - bearingDeg(f.slotOf(1), target));
  EXPECT_NEAR(std::fmod(spacing, 360.0), 180.0, 1e-9);

  f.join("b");
  p.push_back({0.8, -1.4, 1.2});
  ASSERT_TRUE(f.update(target, Eigen::Vector3d::Zero(), 0.3, p));
  EXPECT_EQ(f.allSlots().size(), 3u);
  EXPECT_EQ(f.assignmentCount(), 3);
  EXPECT_THROW(f.join("b"), std::invalid_argument);
  EXPECT_THROW(f.leave("zz"), std::invalid_argument);
}

TEST(Formation, PeriodicReassignmentWhenTheRingTurnsUnderTheDrones) {
  // The ring turns 120 deg under three drones that stay put: with reassign_period_s each drone takes
  // the slot that came to it (a re-assignment), without it they keep their slots (now 120 deg away).
  for (const double period : {0.0, 0.5}) {
    FormationConfig c = ring3(FormationFrame::Heading);
    c.heading_rate_limit_radps = 1.0;
    c.reassign_period_s = period;
    Formation f(c);
    std::vector<Eigen::Vector3d> p;
    f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0.0, {Eigen::Vector3d::Constant(std::nan("")),
                                                                      Eigen::Vector3d::Constant(std::nan("")),
                                                                      Eigen::Vector3d::Constant(std::nan(""))});
    for (const SlotState& s : f.allSlots()) p.push_back(s.position_W);  // each drone on a slot
    ASSERT_TRUE(f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0.0, p));
    const std::vector<int> first = f.assignment();
    const double heading = 2.0 * kPi / 3.0;
    for (int k = 1; k <= 40; ++k) {  // walking toward +120 deg: the ring turns there within 2.1 s
      f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(std::cos(heading), std::sin(heading), 0), 0.1 * k, p);
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < 3; ++i) worst = std::max(worst, (f.slotOf(i).position_W - p[i]).norm());
    if (period > 0.0) {
      EXPECT_GE(f.assignmentCount(), 2);
      EXPECT_LT(worst, 1e-6) << "each drone should hold the slot that came to it";
    } else {
      EXPECT_EQ(f.assignmentCount(), 1);
      EXPECT_EQ(f.assignment(), first);
      EXPECT_GT(worst, 2.0);
    }
  }
}

TEST(Formation, ReferenceGoesAroundTheRingNeverAcross) {
  FormationConfig c = ring3(FormationFrame::World);
  c.max_arc_step_rad = 0.7;
  Formation f(c);
  // drone a sits opposite its slot (slot at 180 deg -> put a at 0 deg): it must get a ring point 0.7
  // rad round from itself, at the ring radius, not the slot across the target
  std::vector<Eigen::Vector3d> p = {{0.75, 1.3, 1.2}, {0.75, -1.3, 1.2}, {-1.5, 0.0, 1.2}};
  ASSERT_TRUE(f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0, p));
  // find a member whose slot is far round from it by swapping two positions after the assignment
  const std::size_t m = 0;
  const SlotState slot = f.slotOf(m);
  const Eigen::Vector3d opposite = -slot.position_W + Eigen::Vector3d(0, 0, 2 * slot.position_W.z());
  const SlotState ref = f.referenceFor(m, opposite);
  EXPECT_NEAR(ref.position_W.head<2>().norm(), 1.5, 1e-9) << "on the ring";
  const double own = std::atan2(opposite.y(), opposite.x());
  EXPECT_NEAR(std::abs(wrapAngleForTest(ref.bearing_W_rad - own)), 0.7, 1e-9);
  // near its slot it gets the slot itself
  const SlotState near = f.referenceFor(m, slot.position_W + Eigen::Vector3d(0.1, 0.0, 0.0));
  EXPECT_TRUE(near.position_W.isApprox(slot.position_W, 1e-12));
}

TEST(Formation, WaitsForEveryPosition) {
  Formation f(ring3());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Eigen::Vector3d> p = {{0, 1, 1}, {nan, nan, nan}, {1, 0, 1}};
  EXPECT_FALSE(f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0, p));
  EXPECT_FALSE(f.assigned());
  EXPECT_THROW(f.slotOf(0), std::logic_error);
  EXPECT_THROW(f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0, {{0, 0, 1}}), std::invalid_argument);
}

TEST(Formation, ExplicitSlotsFullRingRefusesAJoin) {
  Formation f(ring3());
  EXPECT_THROW(f.join("d"), std::invalid_argument);
  f.leave("c");
  EXPECT_NO_THROW(f.join("d"));
}

TEST(FormationConfig, BadConfigsNameTheField) {
  auto expectNamed = [](FormationConfig c, const std::string& field) {
    try {
      c.validate();
      FAIL() << "accepted, expected an error naming " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  FormationConfig c = ring3();
  c.radius_m = -1;
  expectNamed(c, "radius_m");
  c = ring3();
  c.target = "";
  expectNamed(c, "target");
  c = ring3();
  c.slots[2].bearing_rad = c.slots[1].bearing_rad + 0.1;  // 0.15 m apart
  expectNamed(c, "min_slot_spacing_m");
  c = ring3();
  c.drones.push_back("d");
  expectNamed(c, "drones");
  c = ring3();
  c.drones[2] = "a";
  expectNamed(c, "twice");
  c = ring3();
  c.even_spacing = true;
  c.radius_m = 0.3;  // 3 drones on a 0.3 m ring: 0.52 m apart
  expectNamed(c, "min_slot_spacing_m");
  EXPECT_THROW(parseFormationFrame("body"), std::invalid_argument);
  EXPECT_EQ(parseFormationFrame("world"), FormationFrame::World);
}
