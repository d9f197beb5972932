#include "pf_tracker/core/map/navigation_function.hpp"
#include "pf_tracker/core/map/navigation_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

using namespace pf_tracker;

namespace {

struct Box {
  Eigen::Vector2d lo, hi;
};

double clearanceTo(const std::vector<Box>& boxes, const Eigen::Vector2d& p) {
  double c = 1e9;
  for (const Box& b : boxes) {
    const Eigen::Vector2d q = p.cwiseMax(b.lo).cwiseMin(b.hi);
    c = std::min(c, (p - q).norm());
  }
  return c;
}

NavigationFunction make(const std::vector<Box>& boxes) {
  NavigationConfig c;
  c.required_clearance_m = 0.8;
  return NavigationFunction(c, [boxes](const Eigen::Vector2d& p) { return clearanceTo(boxes, p); });
}

/// Follows the carrots from start; returns the end point and whether the goal was reached.
bool follow(const NavigationFunction& nav, Eigen::Vector2d p, const Eigen::Vector2d& goal, Eigen::Vector2d* end,
            double* min_clearance, const std::vector<Box>& boxes) {
  *min_clearance = 1e9;
  for (int k = 0; k < 400; ++k) {
    const NavigationWaypoint w = nav.waypoint(p);
    if (!w.valid) break;
    const Eigen::Vector2d step = w.carrot_W - p;
    if (step.norm() < 1e-9) break;
    p += std::min(0.05, step.norm()) * step.normalized();
    *min_clearance = std::min(*min_clearance, clearanceTo(boxes, p));
    if ((p - goal).norm() < 0.06) break;
  }
  *end = p;
  return (p - goal).norm() < 0.06;
}

const std::vector<Box> kU = {{{0.4, -1.0}, {0.6, 1.0}}, {{-1.0, 0.8}, {0.6, 1.0}}, {{-1.0, -1.0}, {0.6, -0.8}}};

TEST(NavigationFunction, GoesAroundAUWithoutATrap) {
  NavigationFunction nav = make(kU);
  const Eigen::Vector2d goal(2.0, 0.0);
  ASSERT_TRUE(nav.plan(goal));
  Eigen::Vector2d end;
  double min_c = 0;
  EXPECT_TRUE(follow(nav, Eigen::Vector2d(-4.0, 0.0), goal, &end, &min_c, kU)) << end.transpose();
  // The way keeps the required clearance up to the grid's resolution (clearance is sampled per cell).
  EXPECT_GE(min_c, 0.8 - std::sqrt(2.0) * 0.1);
  // From the U's mouth, where the field alone is caught in the local minimum, too.
  EXPECT_TRUE(follow(nav, Eigen::Vector2d(-1.5, 0.0), goal, &end, &min_c, kU)) << end.transpose();
}

TEST(NavigationFunction, EveryConnectedFreeCellDescends) {
  NavigationFunction nav = make(kU);
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, 0.0)));
  int checked = 0;
  for (double x = -5.5; x < 5.5; x += 0.37) {
    for (double y = -4.5; y < 4.5; y += 0.41) {
      const Eigen::Vector2d p(x, y);
      if (!nav.isFree(p)) continue;
      const NavigationWaypoint w = nav.waypoint(p);
      ASSERT_TRUE(w.valid) << p.transpose();  // one connected region here
      if (!w.direct) {
        EXPECT_LT(nav.waypoint(w.carrot_W).cost_to_go, w.cost_to_go) << p.transpose();
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

TEST(NavigationFunction, AGapTooNarrowForHullAndMarginIsNotEntered) {
  const std::vector<Box> wall = {{{-0.1, -5.0}, {0.1, -0.5}}, {{-0.1, 0.5}, {0.1, 5.0}}};  // 1.0 m gap, full width
  NavigationFunction nav = make(wall);
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(3.0, 0.0)));
  EXPECT_FALSE(nav.waypoint(Eigen::Vector2d(-3.0, 0.0)).valid);  // not connected: no way, none invented
  EXPECT_FALSE(nav.segmentClear(Eigen::Vector2d(-3.0, 0.0), Eigen::Vector2d(3.0, 0.0)));
  const std::vector<Box> wide = {{{-0.1, -5.0}, {0.1, -1.0}}, {{-0.1, 1.0}, {0.1, 5.0}}};  // 2.0 m gap
  NavigationFunction nav2 = make(wide);
  ASSERT_TRUE(nav2.plan(Eigen::Vector2d(3.0, 0.0)));
  EXPECT_TRUE(nav2.waypoint(Eigen::Vector2d(-3.0, 0.0)).valid);
}

TEST(NavigationFunction, OutsideTheSlabThereIsNoWaypoint) {
  NavigationFunction nav = make(kU);  // slab [-6, 6] x [-5, 5]
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, 0.0)));
  EXPECT_FALSE(nav.waypoint(Eigen::Vector2d(-7.0, 0.0)).valid);
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, 5.5)));  // a goal beyond the slab (snapped plan exists)
  EXPECT_FALSE(nav.waypoint(Eigen::Vector2d(-3.0, 4.0)).valid);
}

TEST(NavigationFunction, ClearLineGoesStraightToTheGoal) {
  NavigationFunction nav = make(kU);
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, 3.0)));
  const NavigationWaypoint w = nav.waypoint(Eigen::Vector2d(-2.0, 3.0));
  ASSERT_TRUE(w.valid);
  EXPECT_TRUE(w.direct);
  EXPECT_TRUE(w.carrot_W.isApprox(Eigen::Vector2d(2.0, 3.0)));
}

TEST(NavigationFunction, GoalInsideTheMarginIsSnappedToAFreeCell) {
  NavigationFunction nav = make(kU);
  EXPECT_TRUE(nav.plan(Eigen::Vector2d(0.9, 0.0)));  // 0.3 m behind the U's back wall: not free
  EXPECT_TRUE(nav.waypoint(Eigen::Vector2d(3.0, 0.0)).valid);
  NavigationFunction boxed = make({{{-3.0, -3.0}, {3.0, 3.0}}});  // the goal deep inside a 6 m block
  EXPECT_FALSE(boxed.plan(Eigen::Vector2d(0.0, 0.0)));  // no free cell within 1 m: no plan
  EXPECT_FALSE(boxed.waypoint(Eigen::Vector2d(-4.5, 0.0)).valid);
}

TEST(NavigationFunction, HysteresisKeepsTheSideWhenTheGoalMovesALittle) {
  // A broad wall on the line; the goal straight behind it: both sides cost the same. Nudging the goal
  // slightly to the other side must not flip the way while the drone is already going one way.
  const std::vector<Box> wall = {{{-0.1, -1.2}, {0.1, 1.2}}};
  NavigationFunction nav = make(wall);
  const Eigen::Vector2d drone(-2.0, 0.3);
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, 0.05), &drone));
  const NavigationWaypoint first = nav.waypoint(drone);
  ASSERT_TRUE(first.valid && !first.direct);
  const double side = first.carrot_W.y() - drone.y();
  ASSERT_GT(side, 0.0);  // the drone is left of the line: left
  ASSERT_TRUE(nav.plan(Eigen::Vector2d(2.0, -0.15), &drone));  // goal nudged right
  const NavigationWaypoint second = nav.waypoint(drone);
  EXPECT_GT(second.carrot_W.y() - drone.y(), 0.0);
}

TEST(NavigationPlanner, PlansInTheBackgroundAndReplansWhenTheMapChanges) {
  std::atomic<bool> wall_there{false};
  const std::vector<Box> wall = {{{-0.1, -1.2}, {0.1, 1.2}}};
  NavigationConfig c;
  c.required_clearance_m = 0.8;
  NavigationPlanner planner(c, [&](const Eigen::Vector2d& p, double) {
    return wall_there ? clearanceTo(wall, p) : 3.0;
  }, 20.0);
  const Eigen::Vector3d drone(-2.0, 0.1, 1.0), goal(2.0, 0.0, 1.0);
  EXPECT_FALSE(planner.waypoint("drone1", drone).valid);  // no goal yet
  planner.setGoal("drone1", goal, drone);
  auto waitFor = [&](auto pred) {
    for (int k = 0; k < 300 && !pred(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return pred();
  };
  ASSERT_TRUE(waitFor([&] { return planner.waypoint("drone1", drone).valid; }));
  EXPECT_TRUE(planner.waypoint("drone1", drone).direct);  // open space: straight for the goal
  wall_there = true;
  planner.mapChanged();
  ASSERT_TRUE(waitFor([&] { return !planner.waypoint("drone1", drone).direct; }));  // now around the wall
  const NavigationWaypoint w = planner.waypoint("drone1", drone);
  EXPECT_TRUE(w.valid);
  EXPECT_GT(std::abs(w.carrot_W.y()), 0.3);  // sideways, toward an end of the wall
  planner.clearGoal("drone1");
  EXPECT_FALSE(planner.waypoint("drone1", drone).valid);
  EXPECT_GT(planner.plans(), 1);
}

TEST(NavigationConfig, ValidateNamesTheField) {
  NavigationConfig c;
  c.resolution_m = 0.0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("resolution_m"), std::string::npos);
  }
  c = NavigationConfig();
  c.hysteresis = 1.5;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

}  // namespace
