// PotentialField: the analytic velocities are the negative gradients of their potentials (checked by
// central differences at many random points), repulsion points away and grows as the clearance shrinks,
// the closing-speed term acts only while closing in, the standoff goal is an equilibrium, the hold mode
// holds a point, the collinear local minimum is escaped deterministically, and bad inputs are refused.
#include "pf_tracker/core/control/potential_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

using pf_tracker::DroneState;
using pf_tracker::FieldConfig;
using pf_tracker::FieldOutput;
using pf_tracker::ObstacleSample;
using pf_tracker::PotentialField;
using pf_tracker::TargetState;

namespace {

constexpr int kRandomPoints = 500;
constexpr double kHull_m = 0.3;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d numericalGradient(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& x,
                                  double h = 1e-6) {
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d a = x;
    Eigen::Vector3d b = x;
    a[i] += h;
    b[i] -= h;
    g[i] = (f(a) - f(b)) / (2.0 * h);
  }
  return g;
}

Eigen::Vector3d randomVector(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

Eigen::Vector3d randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// A spherical obstacle seen from a drone at q: the sample the obstacle map would give.
ObstacleSample sphereSample(const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& q,
                            const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero()) {
  ObstacleSample s;
  s.id = "sphere";
  const Eigen::Vector3d offset = q - centre;
  s.normal_W = offset.normalized();
  s.clearance_m = offset.norm() - radius - kHull_m;
  s.nearest_point_W = centre + radius * s.normal_W;
  s.velocity_W = velocity;
  return s;
}

void expectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol, const std::string& what) {
  EXPECT_LT((a - b).norm(), tol) << what << ": " << a.transpose() << " vs " << b.transpose();
}

std::string thrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<nothing thrown>";
}

}  // namespace

// ---------------------------------------------------------------- gradients

TEST(PotentialFieldGradient, AttractivePositionIsNegativeGradientAtRandomPoints) {
  // Cover all three segments of the approach profile (linear, sqrt, constant), and the pure paper law.
  for (double accel : {1.2, 0.0}) {
    FieldConfig cfg;
    cfg.approach_accel_mps2 = accel;
    const PotentialField field(cfg);
    std::mt19937 rng(7);
    int checked = 0;
    for (int i = 0; i < kRandomPoints; ++i) {
      const Eigen::Vector3d q_t = randomVector(rng, -3.0, 3.0);
      const Eigen::Vector3d q_d = q_t + randomVector(rng, -6.0, 6.0);
      const double yaw = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
      const Eigen::Vector3d e = field.standoffGoal(q_d, yaw, q_t) - q_d;
      if ((q_d - q_t).head<2>().norm() < 0.05 || e.norm() < 1e-3) continue;  // off the singular points
      auto U = [&](const Eigen::Vector3d& q) {
        return field.attractivePotential((field.standoffGoal(q, yaw, q_t) - q).norm());
      };
      const Eigen::Vector3d analytic = field.attractivePositionVelocity(e);
      expectNear(analytic, -numericalGradient(U, q_d), 1e-5 * std::max(1.0, analytic.norm()), "attractive");
      ++checked;
    }
    EXPECT_GT(checked, kRandomPoints * 9 / 10);
  }
}

TEST(PotentialFieldGradient, AttractivePositionIsTheOutputOfTrack) {
  // The same check through track(): the breakdown reported is the gradient of the same potential.
  const PotentialField field{FieldConfig{}};
  std::mt19937 rng(11);
  for (int i = 0; i < kRandomPoints; ++i) {
    TargetState target;
    target.position_W = randomVector(rng, -3.0, 3.0);
    DroneState drone;
    drone.position_W = target.position_W + randomVector(rng, -5.0, 5.0);
    if ((drone.position_W - target.position_W).head<2>().norm() < 0.05) continue;
    const FieldOutput out = field.track(drone, target, {});
    auto U = [&](const Eigen::Vector3d& q) {
      return field.attractivePotential((field.standoffGoal(q, drone.yaw_rad, target.position_W) - q).norm());
    };
    expectNear(out.v_attractive_position_W, -numericalGradient(U, drone.position_W), 1e-5, "track attractive");
  }
}

TEST(PotentialFieldGradient, NearTheGoalTheAttractionIsThePapersLambda1TimesError) {
  const PotentialField field{FieldConfig{}};
  const Eigen::Vector3d e(0.1, -0.2, 0.05);  // well inside the linear segment
  expectNear(field.attractivePositionVelocity(e), field.config().lambda1_per_s * e, 1e-12, "lambda1 e");
  EXPECT_NEAR(field.attractivePotential(e.norm()), 0.5 * field.config().lambda1_per_s * e.squaredNorm(), 1e-12);
}

TEST(PotentialFieldGradient, AttractiveVelocityTermIsNegativeGradient) {
  FieldConfig cfg;
  cfg.lambda2 = 0.7;
  const PotentialField field(cfg);
  std::mt19937 rng(3);
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector3d p_t = randomVector(rng, -2.0, 2.0);
    const Eigen::Vector3d p_d = randomVector(rng, -2.0, 2.0);
    auto U = [&](const Eigen::Vector3d& p) { return field.attractiveVelocityPotential(p, p_t); };
    expectNear(field.attractiveVelocityVelocity(p_d, p_t), -numericalGradient(U, p_d), 1e-6, "lambda2 term");
  }
}

TEST(PotentialFieldGradient, RepulsivePositionIsNegativeGradientAtRandomPoints) {
  const PotentialField field{FieldConfig{}};
  const FieldConfig& cfg = field.config();
  std::mt19937 rng(5);
  int checked = 0;
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector3d centre = randomVector(rng, -2.0, 2.0);
    const double radius = std::uniform_real_distribution<double>(0.1, 1.0)(rng);
    // Field distance d uniformly over (0, d0 + 0.5): inside the clamp, the active band, and beyond.
    const double d = std::uniform_real_distribution<double>(0.0, cfg.influence_distance_m + 0.5)(rng);
    if (std::abs(d - cfg.influence_distance_m) < 1e-3 || std::abs(d - cfg.min_clearance_m) < 1e-3 ||
        std::abs(d - field.repulsionKnee_m()) < 1e-3) {
      continue;
    }
    const Eigen::Vector3d q = centre + (radius + kHull_m + cfg.safety_margin_m + d) * randomUnit(rng);
    DroneState drone;
    drone.position_W = q;
    const ObstacleSample s = sphereSample(centre, radius, q);
    auto U = [&](const Eigen::Vector3d& x) {
      return field.repulsivePositionPotential(sphereSample(centre, radius, x).clearance_m);
    };
    const Eigen::Vector3d analytic = field.repulsion(drone, s, Eigen::Vector3d::Zero()).v_position_W;
    expectNear(analytic, -numericalGradient(U, q), 1e-5 * std::max(1.0, analytic.norm()), "repulsive");
    ++checked;
  }
  EXPECT_GT(checked, kRandomPoints * 9 / 10);
}

TEST(PotentialFieldRepulsion, StiffnessIsLimitedBelowTheKneeAndThePaperLawHoldsAboveIt) {
  FieldConfig cfg;
  cfg.repulsion_stiffness_max_per_s = 4.0;
  const PotentialField limited{cfg};
  cfg.repulsion_stiffness_max_per_s = 0.0;
  const PotentialField paper{cfg};
  const double knee = limited.repulsionKnee_m();
  EXPECT_NEAR(knee, std::pow(3.0 * cfg.eta1_m4ps / 4.0, 0.25), 1e-12);  // 3 eta1 / knee^4 = k_max
  EXPECT_NEAR(paper.repulsionKnee_m(), cfg.min_clearance_m, 1e-15);
  const double margin = cfg.safety_margin_m;
  double previous = limited.repulsivePositionSpeed(margin - 0.5);
  for (double d = -0.5; d < cfg.influence_distance_m; d += 0.001) {
    const double v = limited.repulsivePositionSpeed(margin + d);
    if (d >= knee) {
      EXPECT_NEAR(v, paper.repulsivePositionSpeed(margin + d), 1e-12) << d;
    }
    // slope |dv/dd| <= k_max everywhere below the knee, and the paper's (smaller) one above it
    EXPECT_LE(std::abs(v - previous), 4.0 * 0.001 * (1 + 1e-9) + 1e-12) << d;
    EXPECT_LE(v, previous + 1e-12) << "monotone: nearer is pushed harder, d " << d;
    EXPECT_GT(v, 0.0) << d;
    previous = v;
  }
  // C1 across the knee: the potential's derivative is the speed on both sides
  for (double d : {knee - 0.01, knee + 0.01, 0.0, -0.2}) {
    const double h = 1e-6;
    const double slope = -(limited.repulsivePositionPotential(margin + d + h) -
                           limited.repulsivePositionPotential(margin + d - h)) / (2 * h);
    EXPECT_NEAR(slope, limited.repulsivePositionSpeed(margin + d), 1e-5) << d;
  }
  cfg.repulsion_stiffness_max_per_s = -1.0;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
}

TEST(PotentialFieldGradient, RepulsiveVelocityTermIsNegativeGradient) {
  const PotentialField field{FieldConfig{}};
  std::mt19937 rng(9);
  for (int i = 0; i < kRandomPoints; ++i) {
    const Eigen::Vector3d n = randomUnit(rng);
    const Eigen::Vector3d p_o = randomVector(rng, -1.0, 1.0);
    const Eigen::Vector3d p_d = randomVector(rng, -2.0, 2.0);
    auto U = [&](const Eigen::Vector3d& p) { return field.repulsiveVelocityPotential(p - p_o, n); };
    expectNear(field.repulsiveVelocityVelocity(p_d - p_o, n), -numericalGradient(U, p_d), 1e-6, "eta2 term");
  }
}

// ---------------------------------------------------------------- repulsion properties

TEST(PotentialFieldRepulsion, PointsAwayAndGrowsAsClearanceShrinks) {
  const PotentialField field{FieldConfig{}};
  const FieldConfig& cfg = field.config();
  std::mt19937 rng(13);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d n = randomUnit(rng);
    DroneState drone;
    double previous = 0.0;
    // From outside the influence distance inward to the margin.
    for (double clearance = cfg.safety_margin_m + cfg.influence_distance_m + 0.3; clearance > cfg.safety_margin_m;
         clearance -= 0.05) {
      ObstacleSample s;
      s.clearance_m = clearance;
      s.normal_W = n;
      s.nearest_point_W = drone.position_W - clearance * n;
      const Eigen::Vector3d v = field.repulsion(drone, s, Eigen::Vector3d::Zero()).v_position_W;
      const double along = v.dot(n);
      EXPECT_NEAR((v - along * n).norm(), 0.0, 1e-12) << "repulsion not along the normal";
      if (clearance - cfg.safety_margin_m >= cfg.influence_distance_m) {
        EXPECT_EQ(v.norm(), 0.0) << "acts beyond the influence distance at clearance " << clearance;
      } else {
        EXPECT_GT(along, 0.0) << "not pointing away at clearance " << clearance;
        EXPECT_GT(along, previous) << "does not grow as clearance shrinks, at " << clearance;
      }
      previous = along;
    }
  }
}

TEST(PotentialFieldRepulsion, VelocityTermZeroWhenMovingAwayAndGrowsWithClosingSpeed) {
  const PotentialField field{FieldConfig{}};
  const Eigen::Vector3d n = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  ObstacleSample s;
  s.clearance_m = 1.0;  // inside the influence distance
  s.normal_W = n;
  DroneState drone;
  // Moving away (along +n) or sideways: no velocity repulsion.
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(n * 1.5), Eigen::Vector3d(-1.0, 1.0, 0.0), Eigen::Vector3d(0, 0, 1)}) {
    drone.velocity_W = v;
    EXPECT_EQ(field.repulsion(drone, s, Eigen::Vector3d::Zero()).v_velocity_W.norm(), 0.0) << v.transpose();
  }
  // Closing in at increasing speed: along +n, growing linearly (eta2 * closing).
  double previous = 0.0;
  for (double speed = 0.2; speed <= 2.0; speed += 0.2) {
    drone.velocity_W = -speed * n + Eigen::Vector3d(0.3, -0.3, 0.0);  // plus a sideways part, ignored
    const Eigen::Vector3d v = field.repulsion(drone, s, Eigen::Vector3d::Zero()).v_velocity_W;
    EXPECT_NEAR(v.dot(n), field.config().eta2 * speed, 1e-9);
    EXPECT_NEAR((v - v.dot(n) * n).norm(), 0.0, 1e-12);
    EXPECT_GT(v.dot(n), previous);
    previous = v.dot(n);
  }
  // Relative velocity counts: a static drone and an obstacle coming at it.
  drone.velocity_W.setZero();
  s.velocity_W = 1.0 * n;  // obstacle moves toward the drone
  EXPECT_NEAR(field.repulsion(drone, s, Eigen::Vector3d::Zero()).v_velocity_W.dot(n), field.config().eta2, 1e-9);
}

// ---------------------------------------------------------------- equilibria and modes

TEST(PotentialFieldGoal, ZeroAttractionAtStandoffGoalWithMatchedVelocity) {
  const PotentialField field{FieldConfig{}};
  std::mt19937 rng(17);
  for (int i = 0; i < 200; ++i) {
    TargetState target;
    target.position_W = randomVector(rng, -3.0, 3.0);
    target.velocity_W = randomVector(rng, -1.0, 1.0);
    target.velocity_W.z() = 0.0;
    const double bearing = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    DroneState drone;
    drone.position_W = target.position_W + field.config().standoff_radius_m *
                                               Eigen::Vector3d(std::cos(bearing), std::sin(bearing), 0.0);
    drone.position_W.z() = field.config().tracking_altitude_m;
    drone.velocity_W = target.velocity_W;
    const FieldOutput out = field.track(drone, target, {});
    EXPECT_LT(out.error_W.norm(), 1e-12);
    EXPECT_LT(out.v_attractive_position_W.norm(), 1e-9);
    EXPECT_LT(out.v_attractive_velocity_W.norm(), 1e-12);
    // Only the feed-forward of the target's motion remains: the drone moves with the target.
    expectNear(out.v_attractive_W, target.velocity_W, 1e-9, "moves with the target");
    target.velocity_W.setZero();
    drone.velocity_W.setZero();
    EXPECT_LT(field.track(drone, target, {}).v_command_W.norm(), 1e-9) << "static target: no motion";
  }
}

TEST(PotentialFieldGoal, GoalIsOneMetreFromTargetTowardDroneAtTrackingAltitude) {
  const PotentialField field{FieldConfig{}};
  TargetState target;
  target.position_W = Eigen::Vector3d(1.0, 2.0, 0.2);
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-3.0, 2.0, 1.7);
  const FieldOutput out = field.track(drone, target, {});
  expectNear(out.goal_W, Eigen::Vector3d(0.0, 2.0, 1.0), 1e-12, "goal");
  EXPECT_NEAR(out.yaw_reference_rad, 0.0, 1e-12);  // the target is straight along +x
  EXPECT_GT(out.v_command_W.x(), 0.0);
  EXPECT_LT(out.v_command_W.z(), 0.0);  // down to the tracking altitude
}

TEST(PotentialFieldGoal, HoldModeHoldsAnExplicitPointWithoutStandoff) {
  const PotentialField field{FieldConfig{}};
  const Eigen::Vector3d hold(0.5, -0.5, 1.2);
  DroneState drone;
  drone.position_W = hold;
  drone.yaw_rad = 0.3;
  FieldOutput out = field.hold(drone, hold, 0.3, {});
  EXPECT_LT(out.v_command_W.norm(), 1e-12) << "at the hold point nothing moves";
  EXPECT_EQ(out.yaw_rate_command_radps, 0.0);
  drone.position_W = hold + Eigen::Vector3d(0.1, 0.0, 0.0);
  out = field.hold(drone, hold, 1.0, {});
  expectNear(out.goal_W, hold, 1e-12, "hold goal is the point itself");
  expectNear(out.v_command_W, Eigen::Vector3d(-0.1 * field.config().lambda1_per_s, 0.0, 0.0), 1e-12, "back");
  EXPECT_NEAR(out.yaw_error_rad, 0.7, 1e-12);
  EXPECT_GT(out.yaw_rate_command_radps, 0.0);
}

TEST(PotentialFieldGoal, SpeedIsSaturatedKeepingDirection) {
  FieldConfig cfg;
  cfg.approach_accel_mps2 = 0.0;
  cfg.speed_limit_mps = 1.0;
  const PotentialField field(cfg);
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-10.0, 0.0, 1.0);
  ObstacleSample wall;  // a wall on the left pushes to the right (-y)
  wall.clearance_m = cfg.safety_margin_m + 0.3;
  wall.normal_W = Eigen::Vector3d(0.0, -1.0, 0.0);
  wall.nearest_point_W = drone.position_W + Eigen::Vector3d(0.0, wall.clearance_m, 0.0);
  const FieldOutput out = field.track(drone, TargetState{}, {wall});
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.v_command_W.norm(), 1.0, 1e-12);
  EXPECT_NEAR(out.v_command_W.normalized().dot(out.v_unsaturated_W.normalized()), 1.0, 1e-12);
  EXPECT_LT(out.v_command_W.y(), 0.0);
}

TEST(PotentialFieldYaw, FacesTheTargetWithWrappedErrorAcrossPi) {
  const PotentialField field{FieldConfig{}};
  DroneState drone;
  drone.position_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  TargetState target;
  const double ref = -M_PI + 0.05;  // target just below the -x axis
  target.position_W = Eigen::Vector3d(3.0 * std::cos(ref), 3.0 * std::sin(ref), 0.0);
  drone.yaw_rad = M_PI - 0.05;  // heading just above the -x axis
  const FieldOutput out = field.track(drone, target, {});
  EXPECT_NEAR(out.yaw_error_rad, 0.1, 1e-9) << "must turn 0.1 rad CCW, not 2 pi - 0.1 CW";
  EXPECT_NEAR(out.yaw_rate_command_radps, field.config().yaw_gain_per_s * 0.1, 1e-9);
  drone.yaw_rad = 0.0;  // facing away: error pi - 0.05... clamped yaw rate
  const FieldOutput away = field.track(drone, target, {});
  EXPECT_NEAR(std::abs(away.yaw_rate_command_radps), field.config().yaw_rate_limit_radps, 1e-12);
}

// ---------------------------------------------------------------- the collinear local minimum

namespace {

// Drone, obstacle and target on the x axis (or the mirror), obstacle between them.
FieldOutput collinear(const PotentialField& field, double direction, double obstacle_y_offset = 0.0) {
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-3.0 * direction, 0.0, 1.0);
  TargetState target;  // at the origin
  ObstacleSample pole;
  pole.id = "pole";
  const Eigen::Vector3d centre(-1.5 * direction, obstacle_y_offset, 1.0);
  const Eigen::Vector3d offset = drone.position_W - centre;
  pole.normal_W = offset.normalized();
  pole.clearance_m = offset.norm() - 0.2 - kHull_m;
  pole.nearest_point_W = centre + 0.2 * pole.normal_W;
  return field.track(drone, target, {pole});
}

}  // namespace

TEST(PotentialFieldEscape, ObstacleExactlyOnTheLineTurnsLeftDeterministically) {
  const PotentialField field{FieldConfig{}};
  // Travelling +x: left is +y.
  const FieldOutput east = collinear(field, +1.0);
  ASSERT_TRUE(east.repulsive.at(0).active);
  EXPECT_NEAR(east.v_repulsive_W.y(), 0.0, 1e-12) << "on the line the repulsion is purely head-on";
  EXPECT_GT(east.v_escape_W.y(), 0.1);
  EXPECT_NEAR(east.v_escape_W.x(), 0.0, 1e-12);
  EXPECT_GT(east.v_command_W.y(), 0.1) << "the summed command leaves the line";
  // Travelling -x: left is -y (a rule relative to the way, not a world direction).
  const FieldOutput west = collinear(field, -1.0);
  EXPECT_LT(west.v_escape_W.y(), -0.1);
  // Same input, same output: no randomness.
  EXPECT_EQ(collinear(field, +1.0).v_command_W, east.v_command_W);
}

TEST(PotentialFieldEscape, WithoutEscapeTheCollinearCaseHasNoSidewaysCommand) {
  // Demonstrates the local minimum the escape exists for: attraction and repulsion are collinear.
  FieldConfig cfg;
  cfg.escape_gain = 0.0;
  const PotentialField field(cfg);
  const FieldOutput out = collinear(field, +1.0);
  EXPECT_NEAR(out.v_command_W.y(), 0.0, 1e-12);
}

TEST(PotentialFieldEscape, GeometryDecidesTheSideWhenTheObstacleIsOffTheLine) {
  const PotentialField field{FieldConfig{}};
  // Obstacle a little to the left (+y) of the way east: pass it on the right (-y).
  EXPECT_LT(collinear(field, +1.0, +0.3).v_escape_W.y(), 0.0);
  // A little to the right: pass on the left.
  EXPECT_GT(collinear(field, +1.0, -0.3).v_escape_W.y(), 0.0);
}

TEST(PotentialFieldEscape, NoEscapeFromAnObstacleBehindOrBeyondTheGoal) {
  const PotentialField field{FieldConfig{}};
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-3.0, 0.0, 1.0);
  ObstacleSample behind;
  behind.normal_W = Eigen::Vector3d(1.0, 0.0, 0.0);  // obstacle on -x, the way is +x
  behind.clearance_m = 0.8;
  behind.nearest_point_W = drone.position_W - Eigen::Vector3d(0.8, 0.0, 0.0);
  EXPECT_EQ(field.track(drone, TargetState{}, {behind}).v_escape_W.norm(), 0.0);
  ObstacleSample beyond;  // ahead, but farther than the goal (2 m ahead)
  beyond.normal_W = Eigen::Vector3d(-1.0, 0.0, 0.0);
  beyond.clearance_m = 1.0;
  beyond.nearest_point_W = drone.position_W + Eigen::Vector3d(2.5, 0.0, 0.0);
  EXPECT_EQ(field.track(drone, TargetState{}, {beyond}).v_escape_W.norm(), 0.0);
}

// ---------------------------------------------------------------- input checks

TEST(PotentialFieldInput, NonFiniteInputsAreRejectedNamingTheField) {
  const PotentialField field{FieldConfig{}};
  DroneState drone;
  drone.position_W = Eigen::Vector3d(-2.0, 0.0, 1.0);
  TargetState target;
  ObstacleSample ok;
  ok.clearance_m = 1.0;
  ok.normal_W = Eigen::Vector3d(-1.0, 0.0, 0.0);

  DroneState bad_drone = drone;
  bad_drone.position_W.y() = kNaN;
  EXPECT_NE(thrownMessage([&] { field.track(bad_drone, target, {}); }).find("drone.position_W.y"), std::string::npos);
  bad_drone = drone;
  bad_drone.yaw_rad = std::numeric_limits<double>::infinity();
  EXPECT_NE(thrownMessage([&] { field.track(bad_drone, target, {}); }).find("drone.yaw_rad"), std::string::npos);
  bad_drone = drone;
  bad_drone.velocity_W.z() = kNaN;
  EXPECT_NE(thrownMessage([&] { field.hold(bad_drone, Eigen::Vector3d::Zero(), 0.0, {}); }).find("drone.velocity_W.z"),
            std::string::npos);
  TargetState bad_target = target;
  bad_target.velocity_W.x() = -std::numeric_limits<double>::infinity();
  EXPECT_NE(thrownMessage([&] { field.track(drone, bad_target, {}); }).find("target.velocity_W.x"), std::string::npos);
  EXPECT_NE(thrownMessage([&] { field.hold(drone, Eigen::Vector3d(0, kNaN, 0), 0.0, {}); }).find("hold_point_W.y"),
            std::string::npos);
  EXPECT_NE(thrownMessage([&] { field.hold(drone, Eigen::Vector3d::Zero(), kNaN, {}); }).find("hold_yaw_rad"),
            std::string::npos);

  ObstacleSample bad = ok;
  bad.clearance_m = kNaN;
  EXPECT_NE(thrownMessage([&] { field.track(drone, target, {ok, bad}); }).find("obstacles[1].clearance_m"),
            std::string::npos);
  bad = ok;
  bad.normal_W = Eigen::Vector3d(0.5, 0.0, 0.0);
  EXPECT_NE(thrownMessage([&] { field.track(drone, target, {bad}); }).find("obstacles[0].normal_W must be a unit"),
            std::string::npos);
  bad = ok;
  bad.velocity_W.y() = kNaN;
  EXPECT_NE(thrownMessage([&] { field.track(drone, target, {bad}); }).find("obstacles[0].velocity_W.y"),
            std::string::npos);
  bad = ok;
  bad.nearest_point_W.x() = kNaN;
  EXPECT_NE(thrownMessage([&] { field.track(drone, target, {bad}); }).find("obstacles[0].nearest_point_W.x"),
            std::string::npos);
}

TEST(PotentialFieldInput, ConfigValidationNamesFieldAndValue) {
  struct Case {
    std::function<void(FieldConfig&)> spoil;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](FieldConfig& c) { c.lambda1_per_s = -1.0; }, "FieldConfig.lambda1_per_s must be > 0, got -1"},
      {[](FieldConfig& c) { c.lambda2 = kNaN; }, "FieldConfig.lambda2"},
      {[](FieldConfig& c) { c.eta1_m4ps = -0.1; }, "FieldConfig.eta1_m4ps"},
      {[](FieldConfig& c) { c.eta2 = -2.0; }, "FieldConfig.eta2"},
      {[](FieldConfig& c) { c.influence_distance_m = 0.0; }, "FieldConfig.influence_distance_m"},
      {[](FieldConfig& c) { c.safety_margin_m = -0.5; }, "FieldConfig.safety_margin_m"},
      {[](FieldConfig& c) { c.min_clearance_m = 2.0; }, "FieldConfig.min_clearance_m must be < influence_distance_m"},
      {[](FieldConfig& c) { c.standoff_radius_m = -1.0; }, "FieldConfig.standoff_radius_m"},
      {[](FieldConfig& c) { c.speed_limit_mps = 0.0; }, "FieldConfig.speed_limit_mps"},
      {[](FieldConfig& c) { c.yaw_gain_per_s = kNaN; }, "FieldConfig.yaw_gain_per_s"},
      {[](FieldConfig& c) { c.tracking_altitude_m = kNaN; }, "FieldConfig.tracking_altitude_m"},
      {[](FieldConfig& c) { c.escape_gain = -1.0; }, "FieldConfig.escape_gain"},
      {[](FieldConfig& c) { c.approach_accel_mps2 = -1.0; }, "FieldConfig.approach_accel_mps2"},
      {[](FieldConfig& c) { c.collinear_tolerance = 1.0; }, "FieldConfig.collinear_tolerance"},
  };
  for (const Case& c : cases) {
    FieldConfig cfg;
    c.spoil(cfg);
    const std::string msg = thrownMessage([&] { PotentialField field(cfg); });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << msg;
  }
  EXPECT_NO_THROW(PotentialField(FieldConfig{}));
}

// The approach profile plans with approach_accel_mps2 x min(1, authority): a weaker airframe (the
// identified c1 c2 below nominal) gets a gentler sqrt profile, a stronger one no harder; the profile
// stays the gradient of the attractive potential; a bad ratio is refused and the last one kept.
TEST(PotentialFieldApproach, ProfileScalesWithTheIdentifiedAuthority) {
  FieldConfig c;
  c.approach_accel_mps2 = 1.4;
  c.lambda1_per_s = 3.0;
  PotentialField field(c);
  const Eigen::Vector3d e(1.0, 0.0, 0.0);  // beyond the lambda1 zone (2 a / lambda1^2 = 0.31 m)
  EXPECT_NEAR(field.attractivePositionVelocity(e).x(), std::sqrt(2.0 * 1.4 * 1.0), 1e-12);
  field.setAuthority(0.5);
  EXPECT_DOUBLE_EQ(field.approachAccel(), 0.7);
  EXPECT_NEAR(field.attractivePositionVelocity(e).x(), std::sqrt(2.0 * 0.7 * 1.0), 1e-12);
  for (double s : {0.05, 0.3, 0.8, 1.5, 4.0, 9.0}) {
    const double h = 1e-6;
    const double grad = (field.attractivePotential(s + h) - field.attractivePotential(s - h)) / (2.0 * h);
    EXPECT_NEAR(grad, field.attractivePositionVelocity(Eigen::Vector3d(s, 0.0, 0.0)).x(), 1e-5) << s;
  }
  field.setAuthority(2.0);  // stronger than nominal: no harder than tuned
  EXPECT_DOUBLE_EQ(field.approachAccel(), 1.4);
  EXPECT_THROW(field.setAuthority(0.0), std::invalid_argument);
  EXPECT_THROW(field.setAuthority(kNaN), std::invalid_argument);
  EXPECT_DOUBLE_EQ(field.authority(), 2.0);
  c.approach_scales_with_authority = false;
  PotentialField fixed(c);
  fixed.setAuthority(0.5);
  EXPECT_DOUBLE_EQ(fixed.approachAccel(), 1.4);
}

// lambda1 falls from lambda1_per_s to lambda1_lagged_per_s as the loop's delay (latency + tilt lag of
// the model flown) goes from lambda1_full_until_s to lambda1_lagged_from_s, never rises with it, and
// the attraction and its potential follow it; a bad delay or range is named and changes nothing.
TEST(PotentialFieldApproach, Lambda1FallsOnASlowLoop) {
  FieldConfig c;  // 3.0, 2.5 from 0.25 to 0.4 s
  PotentialField field(c);
  EXPECT_DOUBLE_EQ(field.lambda1(), 3.0);
  field.setLoopDelay(0.2);  // the nominal model: 0.1 s latency + 0.1 s lag
  EXPECT_DOUBLE_EQ(field.lambda1(), 3.0);
  field.setLoopDelay(0.325);
  EXPECT_NEAR(field.lambda1(), 2.75, 1e-12);
  field.setLoopDelay(0.6);
  EXPECT_DOUBLE_EQ(field.lambda1(), 2.5);
  const Eigen::Vector3d e(0.1, 0.0, 0.0);  // inside the lambda1 zone
  EXPECT_NEAR(field.attractivePositionVelocity(e).x(), 0.25, 1e-12);
  EXPECT_NEAR(field.attractivePotential(0.1), 0.5 * 2.5 * 0.01, 1e-12);
  EXPECT_THROW(field.setLoopDelay(-0.1), std::invalid_argument);
  EXPECT_THROW(field.setLoopDelay(kNaN), std::invalid_argument);
  EXPECT_DOUBLE_EQ(field.lambda1(), 2.5);
  c.lambda1_per_s = 1.5;  // a gain below the lagged one is not raised by a long delay
  PotentialField gentle(c);
  gentle.setLoopDelay(0.6);
  EXPECT_DOUBLE_EQ(gentle.lambda1(), 1.5);
  c.lambda1_lagged_from_s = 0.2;
  EXPECT_NE(thrownMessage([&] { PotentialField bad(c); }).find("FieldConfig.lambda1_lagged_from_s"), std::string::npos);
}
