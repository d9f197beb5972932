// Issue 12, the adaptation in the command mapping and the field: the trim estimate (cancelled, bounded,
// reset), the latency-aware heading, the identified constants taking over only when confident and
// inside the bounds, the paper variant with the trim estimate, and the restoring term on the ring.
// Flown on the emulator's dynamics (DroneDynamics) with a command latency, judged by its true state.
#include "pf_tracker/core/control/command_mapping.hpp"
#include "pf_tracker/core/control/potential_field.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <random>

using namespace pf_tracker;

namespace {

struct Flight {
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();
  MappingOutput last;
  double lateral_rms_mps = 0.0;  // RMS of world-y velocity over the second half
  double lateral_max_mps = 0.0;  // its largest deviation there
};

// Mapping -> latency -> plant at 40 Hz; v_des(t) and yaw-rate request given.
Flight fly(const MappingConfig& mc, const DynamicsParams& plant, double seconds,
           const std::function<Eigen::Vector3d(double)>& v_des, double yaw_rate_radps = 0.0, double latency_s = 0.1,
           CommandMapper* reuse = nullptr) {
  CommandMapper own(mc);
  CommandMapper& mapper = reuse ? *reuse : own;
  DroneDynamics drone(plant, mc.limits);
  DynamicsState s0;
  s0.position_W.z() = 1.0;
  drone.reset(s0);
  std::deque<std::pair<double, CommandFractions>> queue;
  Flight f;
  double sq = 0.0;
  int n = 0;
  for (int k = 0; k * 0.005 < seconds; ++k) {
    const double t = k * 0.005;
    if (k % 5 == 0) {
      MappingInput in;
      in.velocity_command_W = v_des(t);
      in.yaw_rate_command_radps = yaw_rate_radps;
      in.velocity_W = drone.state().velocity_W;
      in.yaw_rad = drone.state().yaw_rad;
      in.stamp_s = t;
      f.last = mapper.map(in);
      queue.emplace_back(t + latency_s, f.last.command);
    }
    while (!queue.empty() && queue.front().first <= t + 1e-9) {
      drone.setCommand(queue.front().second);
      queue.pop_front();
    }
    drone.step(0.005);
    if (t > seconds / 2) {
      sq += std::pow(drone.state().velocity_W.y() - v_des(t).y(), 2);
      f.lateral_max_mps = std::max(f.lateral_max_mps, std::abs(drone.state().velocity_W.y() - v_des(t).y()));
      ++n;
    }
  }
  f.velocity_W = drone.state().velocity_W;
  f.lateral_rms_mps = n ? std::sqrt(sq / n) : 0.0;
  return f;
}

MappingConfig model(bool identify = false) {
  MappingConfig c;
  c.kind = MappingKind::Model;
  c.identify = identify;
  c.identifier.velocity_filter_jerk_psd = 0.0;  // fly() measures the true velocity: no mocap filter
  return c;
}

DynamicsParams trimmed(double deg) {
  DynamicsParams p;
  p.trim_roll_rad = p.trim_pitch_rad = deg * M_PI / 180.0;
  return p;
}

const auto kHold = [](double) { return Eigen::Vector3d::Zero(); };

// Random velocity requests, a new one every second: the excitation an identifier needs.
std::function<Eigen::Vector3d(double)> randomSteps(unsigned seed) {
  auto steps = std::make_shared<std::vector<Eigen::Vector3d>>();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < 200; ++i) steps->emplace_back(u(rng), u(rng), 0.0);
  return [steps](double t) { return (*steps)[static_cast<std::size_t>(t)]; };
}

}  // namespace

TEST(Adaptation, TrimIsEstimatedAndCancelled) {
  // 2 deg of flat trim on roll and pitch: c1 c2 sin(2 deg) ~ 0.36 m/s^2 per axis.
  MappingConfig on = model(), off = model();
  off.trim_compensation = false;
  const Flight with = fly(on, trimmed(2.0), 20.0, kHold);
  const Flight without = fly(off, trimmed(2.0), 20.0, kHold);
  const double expected = 0.58 * 17.8 * std::sin(2.0 * M_PI / 180.0) * std::sqrt(2.0);
  std::printf("hold under 2 deg trim: |v| %.4f m/s with the estimate (|b| %.3f, expected %.3f m/s^2), %.4f without\n",
              with.velocity_W.head<2>().norm(), with.last.model.bias_mps2_W.norm(), expected,
              without.velocity_W.head<2>().norm());
  EXPECT_LT(with.velocity_W.head<2>().norm(), 0.005);
  EXPECT_GT(without.velocity_W.head<2>().norm(), 0.03);  // b / K: the drift that walks it round the ring
  EXPECT_NEAR(with.last.model.bias_mps2_W.norm(), expected, 0.15 * expected);
  EXPECT_EQ(without.last.model.bias_mps2_W.norm(), 0.0);
}

TEST(Adaptation, TrimEstimateIsBoundedAndResetOnRequest) {
  MappingConfig c = model();
  c.trim_max_rad = std::asin(0.3 / (c.drag_per_s * c.thrust_speed_mps));  // 0.3 m/s^2 here
  CommandMapper mapper(c);
  const Flight f = fly(c, trimmed(4.0), 15.0, kHold, 0.0, 0.1, &mapper);  // needs ~0.7 m/s^2 per axis
  EXPECT_LE(f.last.model.bias_mps2_W.norm(), 0.3 + 1e-9);
  EXPECT_GT(f.last.model.bias_mps2_W.norm(), 0.29);  // it went to the bound, not beyond
  mapper.resetDisturbance();
  MappingInput in;
  in.stamp_s = 100.0;
  EXPECT_EQ(mapper.map(in).model.bias_mps2_W.norm(), 0.0);
}

// A trim is an angle: on an airframe with drag and gain +30 % the same 2 deg on both axes is 0.86 m/s^2,
// beyond the old bound of 0.6 m/s^2 (which held the estimate to 70 % of it). The bound is now
// c1 c2 sin(trim_max_rad) of the model in use.
TEST(Adaptation, TheTrimBoundIsAnAngleOnEveryAirframe) {
  DynamicsParams strong = trimmed(2.0);
  strong.drag_per_s *= 1.3;
  strong.thrust_speed_mps *= 1.3;
  MappingConfig c = model();
  c.drag_per_s = strong.drag_per_s;
  c.thrust_speed_mps = strong.thrust_speed_mps;
  const Flight f = fly(c, strong, 20.0, kHold);
  const double expected = strong.drag_per_s * strong.thrust_speed_mps * std::sin(2.0 * M_PI / 180.0) * std::sqrt(2.0);
  std::printf("strong airframe, 2 deg trim: |b| %.3f of %.3f m/s^2, |v| %.4f m/s\n", f.last.model.bias_mps2_W.norm(),
              expected, f.velocity_W.head<2>().norm());
  EXPECT_NEAR(f.last.model.bias_mps2_W.norm(), expected, 0.05 * expected);
  EXPECT_LT(f.velocity_W.head<2>().norm(), 0.01);
}

// At full tilt only the flight part of the request is scaled down; the trim's cancellation stays whole.
// Scaled with it, a 2 deg roll trim pushed a drone accelerating at full pitch sideways (experiment 2's
// obstacle pass at 0.2 s latency: 0.14 m/s toward the side away from its pass).
TEST(Adaptation, AtFullTiltTheTrimIsStillCancelled) {
  const MappingConfig c = model();
  auto v_des = [](double t) { return t < 15.0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(4.0, 0.0, 0.0); };
  const Flight f = fly(c, trimmed(2.0), 17.0, v_des, 0.0, 0.2);
  std::printf("full pitch under a 2 deg trim: sideways drift at most %.3f m/s, forward %.2f m/s\n", f.lateral_max_mps,
              f.velocity_W.x());
  EXPECT_GT(f.velocity_W.x(), 1.5);  // it did accelerate at full tilt
  EXPECT_LT(f.lateral_max_mps, 0.03);
}

// The approach profile brakes on what the trim's cancellation leaves: with the 2 deg trim estimated, a
// way toward the goal along the trim's push keeps 1 - |b| / (c1 c2 sin(limit)) of the authority, a way
// against it all of it (the trim then helps the braking), and so do no way, no estimate or the option off.
TEST(Adaptation, TheApproachLeavesOutTheTrimsShareOfTheBraking) {
  const MappingConfig on = model();
  MappingConfig off = model();
  off.approach_counts_trim = false;
  CommandMapper with(on), without(off);
  const Flight f = fly(on, trimmed(2.0), 20.0, kHold, 0.0, 0.1, &with);
  fly(off, trimmed(2.0), 20.0, kHold, 0.0, 0.1, &without);
  const Eigen::Vector2d b = f.last.model.bias_mps2_W.head<2>();
  const double full_tilt = on.drag_per_s * on.thrust_speed_mps * std::sin(on.limits.euler_angle_max_rad);
  const double base = with.approachAuthorityRatio();
  const double yaw = 0.0;  // fly() holds heading 0
  std::printf("2 deg trim: |b| %.3f m/s^2 of %.3f at full tilt; toward it %.3f, against it %.3f of %.3f\n", b.norm(),
              full_tilt, with.approachAuthorityRatio(b, yaw), with.approachAuthorityRatio(-b, yaw), base);
  ASSERT_GT(b.norm(), 0.3);  // the trim was estimated (0.36 m/s^2 per axis)
  EXPECT_NEAR(with.approachAuthorityRatio(3.0 * b, yaw), base * (1.0 - b.norm() / full_tilt), 1e-9);
  EXPECT_LT(with.approachAuthorityRatio(b, yaw), 0.8 * base);  // 2 deg on both axes: ~24 % of the braking
  EXPECT_DOUBLE_EQ(with.approachAuthorityRatio(-b, yaw), base);
  const Eigen::Vector2d along_x(1.0, 0.0);  // only the push along the way counts
  EXPECT_NEAR(with.approachAuthorityRatio(along_x, yaw), base * (1.0 - std::max(0.0, b.x()) / full_tilt), 1e-9);
  EXPECT_DOUBLE_EQ(with.approachAuthorityRatio(Eigen::Vector2d::Zero(), yaw), base);
  EXPECT_DOUBLE_EQ(without.approachAuthorityRatio(b, yaw), without.approachAuthorityRatio());
  MappingConfig no_trim = model();
  no_trim.trim_compensation = false;
  CommandMapper not_estimated(no_trim);
  fly(no_trim, trimmed(2.0), 5.0, kHold, 0.0, 0.1, &not_estimated);
  EXPECT_DOUBLE_EQ(not_estimated.approachAuthorityRatio(b, yaw), not_estimated.approachAuthorityRatio());
}

TEST(Adaptation, PaperVariantKeepsTheLawAndGainsTheTrimEstimate) {
  MappingConfig paper;
  paper.kind = MappingKind::Paper;
  paper.identify = false;
  MappingConfig paper_trim = paper;
  paper_trim.paper_trim = true;
  // Without trim and at rest both send the same command (the law is unchanged).
  {
    CommandMapper a(paper), b(paper_trim);
    MappingInput in;
    in.velocity_command_W = Eigen::Vector3d(0.5, -0.2, 0.1);
    const MappingOutput oa = a.map(in), ob = b.map(in);
    EXPECT_DOUBLE_EQ(oa.command.linear_x, ob.command.linear_x);
    EXPECT_DOUBLE_EQ(oa.command.linear_y, ob.command.linear_y);
  }
  const Flight with = fly(paper_trim, trimmed(2.0), 20.0, kHold);
  const Flight without = fly(paper, trimmed(2.0), 20.0, kHold);
  std::printf("paper hold under 2 deg trim: |v| %.4f with the estimate, %.4f without\n", with.velocity_W.head<2>().norm(),
              without.velocity_W.head<2>().norm());
  EXPECT_LT(with.velocity_W.head<2>().norm(), 0.2 * without.velocity_W.head<2>().norm());
}

TEST(Adaptation, LatencyAwareHeadingKeepsTheThrustPointedWhileTurning) {
  // Turning at 1.5 rad/s while flying world +x at 1 m/s: rotating with the measured heading points the
  // thrust ~ 1.5 * 0.1 rad off when it is applied, a sideways velocity error.
  // (The trim estimate is off in both: it would absorb part of a steady misdirection as a bias.)
  MappingConfig on = model(), off = model();
  on.trim_compensation = off.trim_compensation = false;
  on.heading_prediction = true;
  off.heading_prediction = false;
  const auto east = [](double) { return Eigen::Vector3d(1.0, 0.0, 0.0); };
  const Flight with = fly(on, DynamicsParams{}, 8.0, east, 1.5);
  const Flight without = fly(off, DynamicsParams{}, 8.0, east, 1.5);
  std::printf("turning at 1.5 rad/s: lateral velocity RMS %.3f m/s with the predicted heading, %.3f without\n",
              with.lateral_rms_mps, without.lateral_rms_mps);
  EXPECT_LT(with.lateral_rms_mps, 0.5 * without.lateral_rms_mps);
}

TEST(Adaptation, IdentifiedConstantsTakeOverOnAMismatchedPlant) {
  DynamicsParams plant;
  plant.drag_per_s = 0.58 * 0.7;
  plant.thrust_speed_mps = 17.8 * 1.3;
  const Flight f = fly(model(true), plant, 40.0, randomSteps(3), 0.0, 0.15);
  std::printf("identified c1 %.3f (true %.3f), c2 %.2f (true %.2f), latency %.2f s (true 0.15), confidence %.2f\n",
              f.last.model.drag_per_s, plant.drag_per_s, f.last.model.thrust_speed_mps, plant.thrust_speed_mps,
              f.last.model.latency_s, f.last.estimate.confidence);
  ASSERT_TRUE(f.last.model.identified);
  EXPECT_NEAR(f.last.model.drag_per_s, plant.drag_per_s, 0.1 * plant.drag_per_s);
  EXPECT_NEAR(f.last.model.thrust_speed_mps, plant.thrust_speed_mps, 0.1 * plant.thrust_speed_mps);
  EXPECT_NEAR(f.last.model.latency_s, 0.15, 0.051);
  // identify: false keeps the constants whatever the plant.
  const Flight fixed = fly(model(false), plant, 40.0, randomSteps(3), 0.0, 0.15);
  EXPECT_FALSE(fixed.last.model.identified);
  EXPECT_DOUBLE_EQ(fixed.last.model.drag_per_s, 0.58);
  EXPECT_DOUBLE_EQ(fixed.last.model.thrust_speed_mps, 17.8);
}

TEST(Adaptation, AnEstimateOutsideTheBoundsIsNotUsed) {
  DynamicsParams plant;
  plant.thrust_speed_mps = 17.8 * 3.0;  // beyond bound_high = 2 x nominal
  const Flight f = fly(model(true), plant, 40.0, randomSteps(5), 0.0, 0.1);
  EXPECT_FALSE(f.last.model.identified);
  EXPECT_FALSE(f.last.estimate.valid);
  EXPECT_DOUBLE_EQ(f.last.model.thrust_speed_mps, 17.8);
  EXPECT_DOUBLE_EQ(f.last.model.drag_per_s, 0.58);
}

TEST(Adaptation, RingRestoringTurnsTheGoalTowardThePreferredBearing) {
  const PotentialField field{FieldConfig{}};
  DroneState d;
  d.position_W = Eigen::Vector3d(0.0, 1.0, 1.0);  // on the ring at bearing 90 deg
  TargetState t;
  const FieldOutput free = field.track(d, t, {});
  t.preferred_bearing_rad = M_PI;  // wants to be at 180 deg: the goal turns counter-clockwise
  const FieldOutput restored = field.track(d, t, {});
  EXPECT_NEAR(free.v_command_W.head<2>().norm(), 0.0, 1e-9);  // on the ring: a curve of equilibria
  EXPECT_LT(restored.v_command_W.x(), -0.05);                 // toward bearing 180 deg
  // A walking target fades the term out.
  t.velocity_W = Eigen::Vector3d(0.5, 0.0, 0.0);
  TargetState t_free = t;
  t_free.preferred_bearing_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(field.track(d, t, {}).v_command_W.isApprox(field.track(d, t_free, {}).v_command_W, 1e-12));
  t.preferred_bearing_rad = std::numeric_limits<double>::infinity();
  EXPECT_THROW(field.track(d, t, {}), std::invalid_argument);
}
