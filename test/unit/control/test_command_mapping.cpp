// Command mappings: ardrone_autonomy signs and scales, clamping that keeps direction, the model
// mapping's drag feed-forward and velocity loop on the identified dynamics, and refusal of bad input.
#include "pf_tracker/core/control/command_mapping.hpp"
#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <limits>

using namespace pf_tracker;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

MappingConfig config(MappingKind kind) {
  MappingConfig c;
  c.kind = kind;
  return c;
}

MappingInput input(const Eigen::Vector3d& v_cmd, double yaw, double stamp = 0.0,
                   const Eigen::Vector3d& v = Eigen::Vector3d::Zero(), double yaw_rate = 0.0) {
  MappingInput in;
  in.velocity_command_W = v_cmd;
  in.yaw_rad = yaw;
  in.stamp_s = stamp;
  in.velocity_W = v;
  in.yaw_rate_command_radps = yaw_rate;
  return in;
}

std::string thrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<nothing thrown>";
}

// Closes the loop: mapping -> latency -> identified dynamics, constant desired velocity.
struct LoopResult {
  Eigen::Vector3d velocity_W;
  CommandFractions last_command;
};
LoopResult flyAtVelocity(const MappingConfig& mc, const Eigen::Vector3d& v_des_W, double yaw, double seconds,
                         double latency_s = 0.1) {
  CommandMapper mapper(mc);
  DroneDynamics drone(DynamicsParams{}, mc.limits);
  DynamicsState s0;
  s0.position_W.z() = 1.0;
  s0.yaw_rad = yaw;
  drone.reset(s0);
  std::deque<std::pair<double, CommandFractions>> queue;
  const double dt = 0.005;
  const int per_control = 5;  // 40 Hz control
  CommandFractions last;
  for (int k = 0; k * dt < seconds; ++k) {
    const double t = k * dt;
    if (k % per_control == 0) {
      last = mapper.map(input(v_des_W, drone.state().yaw_rad, t, drone.state().velocity_W)).command;
      queue.emplace_back(t + latency_s, last);
    }
    while (!queue.empty() && queue.front().first <= t + 1e-9) {
      drone.setCommand(queue.front().second);
      queue.pop_front();
    }
    drone.step(dt);
  }
  return {drone.state().velocity_W, last};
}

}  // namespace

TEST(CommandMapping, ParsesMappingNames) {
  EXPECT_EQ(parseMappingKind("paper"), MappingKind::Paper);
  EXPECT_EQ(parseMappingKind("model"), MappingKind::Model);
  EXPECT_STREQ(toString(MappingKind::Paper), "paper");
  EXPECT_NE(thrownMessage([] { parseMappingKind("Model"); }).find("got 'Model'"), std::string::npos);
}

TEST(CommandMapping, PaperScalesBodyVelocityIntoTiltFractions) {
  CommandMapper mapper(config(MappingKind::Paper));
  const double k = mapper.config().paper_tilt_per_mps;
  // Heading 0: world = body.
  MappingOutput out = mapper.map(input(Eigen::Vector3d(0.4, 0.2, 0.35), 0.0));
  EXPECT_NEAR(out.command.linear_x, k * 0.4, 1e-12);
  EXPECT_NEAR(out.command.linear_y, k * 0.2, 1e-12);
  EXPECT_NEAR(out.command.linear_z, 0.5, 1e-12);  // 0.35 m/s of 0.7 m/s
  // Heading 90 deg: world +y is forward, world +x is to the right (negative linear_y).
  out = mapper.map(input(Eigen::Vector3d(0.0, 1.0, 0.0), M_PI / 2));
  EXPECT_NEAR(out.command.linear_x, k, 1e-12);
  EXPECT_NEAR(out.command.linear_y, 0.0, 1e-12);
  out = mapper.map(input(Eigen::Vector3d(1.0, 0.0, 0.0), M_PI / 2));
  EXPECT_NEAR(out.command.linear_x, 0.0, 1e-12);
  EXPECT_NEAR(out.command.linear_y, -k, 1e-12);
}

TEST(CommandMapping, ClampKeepsDirectionAndYawScale) {
  for (MappingKind kind : {MappingKind::Paper, MappingKind::Model}) {
    CommandMapper mapper(config(kind));
    const MappingOutput out = mapper.map(input(Eigen::Vector3d(8.0, 4.0, 5.0), 0.0, 0.0,
                                               Eigen::Vector3d::Zero(), 0.875));
    EXPECT_TRUE(out.clamped) << toString(kind);
    EXPECT_NEAR(out.command.linear_x, 1.0, 1e-12) << toString(kind);
    // Direction kept: the ratio of the fractions is that of the request in the body frame at the
    // heading the mapper rotated it with (the measured one for paper; for model the one predicted under
    // the yaw rate, issue 12) (exact for paper; for model the asin of small tilts is nearly linear).
    const Eigen::Vector3d request_B =
        bodyToWorld(Eigen::Vector3d(8.0, 4.0, 0.0), -out.model.predicted_yaw_rad);  // world -> body
    EXPECT_NEAR(out.command.linear_y / out.command.linear_x, request_B.y() / request_B.x(),
                kind == MappingKind::Paper ? 1e-12 : 0.01);
    if (kind == MappingKind::Paper) {
      EXPECT_DOUBLE_EQ(out.model.predicted_yaw_rad, 0.0);
    }
    EXPECT_DOUBLE_EQ(out.command.linear_z, 1.0);
    EXPECT_NEAR(out.command.angular_z, 0.5, 1e-12);  // 0.875 rad/s of 1.75 rad/s, CCW positive
    for (double f : {out.command.linear_x, out.command.linear_y, out.command.linear_z, out.command.angular_z}) {
      EXPECT_LE(std::abs(f), 1.0);
    }
  }
  CommandMapper mapper(config(MappingKind::Model));
  const MappingOutput spin = mapper.map(input(Eigen::Vector3d::Zero(), 0.0, 0.0, Eigen::Vector3d::Zero(), -9.0));
  EXPECT_DOUBLE_EQ(spin.command.angular_z, -1.0);
  EXPECT_TRUE(spin.clamped);
}

TEST(CommandMapping, ModelHoldsVelocityWithTheDragFeedForwardTilt) {
  // At steady state the commanded tilt must be the one that balances drag: sin(tilt) = v / c2.
  const MappingConfig mc = config(MappingKind::Model);
  const Eigen::Vector3d v_des(1.5, 0.0, 0.0);
  const LoopResult r = flyAtVelocity(mc, v_des, 0.0, 4.0);
  EXPECT_NEAR(r.velocity_W.x(), 1.5, 0.02);
  EXPECT_NEAR(r.velocity_W.y(), 0.0, 0.02);
  const double feed_forward = std::asin(1.5 / mc.thrust_speed_mps) / mc.limits.euler_angle_max_rad;
  EXPECT_NEAR(r.last_command.linear_x, feed_forward, 0.01);
  EXPECT_NEAR(r.last_command.linear_y, 0.0, 0.01);
}

TEST(CommandMapping, ModelVelocityLoopTracksAtAnyHeadingDespiteLatency) {
  const MappingConfig mc = config(MappingKind::Model);
  for (double yaw : {0.0, M_PI / 2, M_PI, -M_PI / 2, 2.0}) {
    const Eigen::Vector3d v_des(1.0, -0.8, 0.0);
    const LoopResult r = flyAtVelocity(mc, v_des, yaw, 3.0);
    EXPECT_LT((r.velocity_W - v_des).head<2>().norm(), 0.03) << "yaw " << yaw << ": " << r.velocity_W.transpose();
  }
  // Heading 90 deg, world +x requested: the drone must fly to its right, i.e. linear_y < 0.
  const LoopResult r = flyAtVelocity(mc, Eigen::Vector3d(1.0, 0.0, 0.0), M_PI / 2, 3.0);
  EXPECT_LT(r.last_command.linear_y, -0.1);
  EXPECT_NEAR(r.last_command.linear_x, 0.0, 0.02);
}

TEST(CommandMapping, ModelPredictorIsWhatMakesTheFastLoopStableUnderLatency) {
  // Without the prediction, the same loop gain under 100 ms latency rings: the test shows the
  // predictor is doing the work (and would catch it being switched off by mistake).
  MappingConfig with = config(MappingKind::Model);
  MappingConfig without = with;
  without.prediction_horizon_s = 0.0;
  const Eigen::Vector3d v_des(1.0, 0.0, 0.0);
  auto peak = [&](const MappingConfig& mc) {
    CommandMapper mapper(mc);
    DroneDynamics drone(DynamicsParams{}, mc.limits);
    std::deque<std::pair<double, CommandFractions>> queue;
    double peak_v = 0.0;
    for (int k = 0; k < 800; ++k) {
      const double t = k * 0.005;
      if (k % 5 == 0) queue.emplace_back(t + 0.1, mapper.map(input(v_des, 0.0, t, drone.state().velocity_W)).command);
      while (!queue.empty() && queue.front().first <= t + 1e-9) {
        drone.setCommand(queue.front().second);
        queue.pop_front();
      }
      drone.step(0.005);
      peak_v = std::max(peak_v, drone.state().velocity_W.x());
    }
    return peak_v;
  };
  const double with_peak = peak(with);
  const double without_peak = peak(without);
  std::printf("velocity step 0 -> 1 m/s, peak: %.3f with predictor, %.3f without\n", with_peak, without_peak);
  EXPECT_LT(with_peak, 1.08);
  EXPECT_GT(without_peak, with_peak + 0.1);
}

TEST(CommandMapping, NonFiniteInputIsRejectedNamingTheFieldAndLeavesNoTrace) {
  CommandMapper mapper(config(MappingKind::Model));
  CommandMapper reference(config(MappingKind::Model));
  mapper.map(input(Eigen::Vector3d(1.0, 0.0, 0.0), 0.0, 0.0));
  reference.map(input(Eigen::Vector3d(1.0, 0.0, 0.0), 0.0, 0.0));
  EXPECT_NE(thrownMessage([&] { mapper.map(input(Eigen::Vector3d(1.0, kNaN, 0.0), 0.0, 0.025)); })
                .find("input.velocity_command_W.y"),
            std::string::npos);
  EXPECT_NE(thrownMessage([&] { mapper.map(input(Eigen::Vector3d::Zero(), kNaN, 0.025)); }).find("input.yaw_rad"),
            std::string::npos);
  EXPECT_NE(thrownMessage([&] {
              mapper.map(input(Eigen::Vector3d::Zero(), 0.0, 0.025, Eigen::Vector3d(0, 0, kNaN)));
            }).find("input.velocity_W.z"),
            std::string::npos);
  EXPECT_NE(thrownMessage([&] {
              mapper.map(input(Eigen::Vector3d::Zero(), 0.0, 0.025, Eigen::Vector3d::Zero(),
                               std::numeric_limits<double>::infinity()));
            }).find("input.yaw_rate_command_radps"),
            std::string::npos);
  EXPECT_NE(thrownMessage([&] { mapper.map(input(Eigen::Vector3d::Zero(), 0.0, -1.0)); })
                .find("input.stamp_s must not go backwards"),
            std::string::npos);
  // The refused inputs changed nothing: the next valid step equals the reference's.
  const MappingOutput a = mapper.map(input(Eigen::Vector3d(1.0, 0.5, 0.0), 0.0, 0.025, Eigen::Vector3d(0.1, 0, 0)));
  const MappingOutput b = reference.map(input(Eigen::Vector3d(1.0, 0.5, 0.0), 0.0, 0.025, Eigen::Vector3d(0.1, 0, 0)));
  EXPECT_EQ(a.command.linear_x, b.command.linear_x);
  EXPECT_EQ(a.command.linear_y, b.command.linear_y);
}

TEST(CommandMapping, ConfigValidationNamesTheField) {
  MappingConfig c;
  c.limits.euler_angle_max_rad = 0.6;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(c); }).find("DroneLimits.euler_angle_max_rad"), std::string::npos);
  c = MappingConfig{};
  c.limits.control_vz_max_mps = 0.0;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(c); }).find("DroneLimits.control_vz_max_mps"), std::string::npos);
  c = MappingConfig{};
  c.velocity_loop_gain_per_s = kNaN;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(c); }).find("MappingConfig.velocity_loop_gain_per_s"),
            std::string::npos);
  c = MappingConfig{};
  c.prediction_horizon_s = -0.1;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(c); }).find("MappingConfig.prediction_horizon_s"), std::string::npos);
  c = MappingConfig{};
  c.paper_tilt_per_mps = 0.0;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(c); }).find("MappingConfig.paper_tilt_per_mps"), std::string::npos);
}

TEST(CommandMapping, ZeroRequestAtRestIsAnExactHoverCommand) {
  // At rest with nothing asked, both mappings give all-zero fractions (the driver's hover flag).
  for (MappingKind kind : {MappingKind::Paper, MappingKind::Model}) {
    CommandMapper mapper(config(kind));
    EXPECT_TRUE(mapper.map(input(Eigen::Vector3d::Zero(), 0.7)).command.isHover()) << toString(kind);
  }
}

// The state the field is evaluated at (MappingConfig::predict_position): with no tilt sent, the model
// lets drag decay the velocity over the measurement's age plus the latency, dv/dt = -c1 v, so the
// displacement is v0 (1 - exp(-c1 H)) / c1 and the velocity v0 exp(-c1 H); predict() changes nothing.
TEST(CommandMapping, PredictIsWhereTheModelPutsTheDroneWhenTheCommandActs) {
  MappingConfig mc = config(MappingKind::Model);
  mc.identify = false;
  mc.trim_compensation = false;
  CommandMapper mapper(mc), twin(mc);
  MappingInput in = input(Eigen::Vector3d(0.5, 0.0, 0.0), 0.0, 1.0, Eigen::Vector3d(1.0, -0.5, 0.2));
  in.measurement_age_s = 0.05;
  const MappingPrediction p = mapper.predict(in);
  const double H = 0.05 + mc.prediction_horizon_s, c1 = mc.drag_per_s;
  EXPECT_NEAR(p.horizon_s, H, 1e-12);
  EXPECT_NEAR(p.displacement_W.x(), 1.0 * (1.0 - std::exp(-c1 * H)) / c1, 1e-4);
  EXPECT_NEAR(p.displacement_W.y(), -0.5 * (1.0 - std::exp(-c1 * H)) / c1, 1e-4);
  EXPECT_NEAR(p.displacement_W.z(), 0.2 * H, 1e-12);  // no vertical model: the measured climb rate
  EXPECT_NEAR(p.velocity_W.x(), 1.0 * std::exp(-c1 * H), 1e-4);
  EXPECT_DOUBLE_EQ(p.velocity_W.z(), 0.2);
  // Nothing changed: the next map() equals the twin's, which was never asked to predict.
  const MappingOutput a = mapper.map(in), b = twin.map(in);
  EXPECT_EQ(a.command.linear_x, b.command.linear_x);
  EXPECT_EQ(a.command.linear_y, b.command.linear_y);
  // With a command sent the prediction moves on with it: 0.5 m/s asked at 1 m/s is a tilt back,
  // which (after the latency) brakes harder than the drag alone.
  MappingInput later = in;
  later.stamp_s = 1.5;
  const MappingPrediction q = mapper.predict(later);
  EXPECT_LT(q.velocity_W.x(), 1.0 * std::exp(-c1 * (0.5 + H)) - 0.02);

  // `paper`, or predict_position off: the measured state.
  for (bool paper : {true, false}) {
    MappingConfig off = config(paper ? MappingKind::Paper : MappingKind::Model);
    off.predict_position = false;
    if (paper) off.predict_position = true;
    const MappingPrediction z = CommandMapper(off).predict(in);
    EXPECT_TRUE(z.displacement_W.isZero());
    EXPECT_EQ(z.horizon_s, 0.0);
    EXPECT_TRUE(z.velocity_W.isApprox(in.velocity_W));
  }
  MappingInput bad = in;
  bad.velocity_W.x() = kNaN;
  EXPECT_NE(thrownMessage([&] { mapper.predict(bad); }).find("input.velocity_W.x"), std::string::npos);
}

TEST(CommandMapping, AuthorityRatioIsOneOnTheConfiguredConstants) {
  MappingConfig mc = config(MappingKind::Model);
  mc.identify = false;
  EXPECT_DOUBLE_EQ(CommandMapper(mc).authorityRatio(), 1.0);
  mc.identify = true;  // nothing identified yet: the constants
  EXPECT_DOUBLE_EQ(CommandMapper(mc).authorityRatio(), 1.0);
  mc.limits.euler_angle_max_rad = 0.3;  // a raised tilt limit does not count (see authorityRatio)
  EXPECT_DOUBLE_EQ(CommandMapper(mc).authorityRatio(), 1.0);
}

// The approach counts approach_tilt_credit of a raised limit's gain: (sin 0.44 / sin 0.21)^0.5 = 1.429
// on the nominal constants; none at the nominal limit or with the credit 0; a credit outside [0, 1]
// is named.
TEST(CommandMapping, ApproachAuthorityCountsPartOfARaisedTiltLimit) {
  MappingConfig mc = config(MappingKind::Model);
  mc.identify = false;
  EXPECT_DOUBLE_EQ(CommandMapper(mc).approachAuthorityRatio(), 1.0);
  mc.limits.euler_angle_max_rad = 0.44;
  const double tilt_gain = std::sin(0.44) / std::sin(0.21);
  EXPECT_NEAR(CommandMapper(mc).approachAuthorityRatio(), std::pow(tilt_gain, 0.5), 1e-12);
  EXPECT_NEAR(CommandMapper(mc).approachAuthorityRatio(), 1.429, 1e-3);
  CommandMapper raised_later(config(MappingKind::Model));
  raised_later.setTiltLimit(0.44);  // the limit confirmed in flight counts the same way
  EXPECT_NEAR(raised_later.approachAuthorityRatio(), std::pow(tilt_gain, 0.5), 1e-12);
  mc.approach_tilt_credit = 0.0;
  EXPECT_DOUBLE_EQ(CommandMapper(mc).approachAuthorityRatio(), 1.0);
  mc.approach_tilt_credit = 1.5;
  EXPECT_NE(thrownMessage([&] { CommandMapper m(mc); }).find("MappingConfig.approach_tilt_credit"), std::string::npos);
}

// The identified model comes into use at identify_min_confidence and stays in use down to
// identify_release_confidence, never while the estimate is invalid (outside the bounds).
TEST(CommandMapping, IdentifiedModelInUseHasHysteresis) {
  PlantEstimate e;
  e.valid = true;
  const double on = 0.5, off = 0.25;
  e.confidence = 0.4;
  EXPECT_FALSE(identifiedModelInUse(false, e, on, off)) << "not yet confident";
  EXPECT_TRUE(identifiedModelInUse(true, e, on, off)) << "in use: a dip to 0.4 keeps it";
  e.confidence = 0.5;
  EXPECT_TRUE(identifiedModelInUse(false, e, on, off));
  e.confidence = 0.2;
  EXPECT_FALSE(identifiedModelInUse(true, e, on, off)) << "below the release level";
  e.confidence = 0.9;
  e.valid = false;
  EXPECT_FALSE(identifiedModelInUse(true, e, on, off)) << "an invalid estimate is never used";
  MappingConfig c;
  c.identify_release_confidence = 0.6;  // above identify_min_confidence
  EXPECT_THROW(CommandMapper m(c), std::invalid_argument);
}


// The tilt limit that restores the nominal full-tilt acceleration on a weaker airframe: c1 c2 sin(e)
// is the same as the nominal one's at 0.21 rad; a stronger airframe keeps the nominal limit; the
// firmware's 0.52 rad caps it; bad inputs are refused by name.
TEST(CommandMapping, TiltLimitForNominalAuthorityRestoresFullTiltAcceleration) {
  const double nominal = 0.21;
  EXPECT_DOUBLE_EQ(tiltLimitForNominalAuthority(nominal, 1.0), nominal);
  EXPECT_DOUBLE_EQ(tiltLimitForNominalAuthority(nominal, 1.69), nominal) << "a stronger airframe keeps it";
  for (double ratio : {0.9, 0.7, 0.49}) {
    const double e = tiltLimitForNominalAuthority(nominal, ratio);
    EXPECT_GT(e, nominal);
    EXPECT_NEAR(ratio * std::sin(e), std::sin(nominal), 1e-12) << "ratio " << ratio;
  }
  EXPECT_NEAR(tiltLimitForNominalAuthority(nominal, 0.49), 0.4397, 1e-3);  // drag and gain both -30 %
  EXPECT_DOUBLE_EQ(tiltLimitForNominalAuthority(nominal, 0.2), 0.52) << "capped at the firmware's range";
  EXPECT_DOUBLE_EQ(tiltLimitForNominalAuthority(nominal, 0.2, 0.35), 0.35);
  try {
    tiltLimitForNominalAuthority(nominal, std::nan(""));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("authority_ratio"), std::string::npos) << ex.what();
  }
  EXPECT_THROW(tiltLimitForNominalAuthority(0.0, 0.5), std::invalid_argument);
  EXPECT_THROW(tiltLimitForNominalAuthority(nominal, -1.0), std::invalid_argument);
}

// A raise is worth a change in flight only when it adds more than min_gain of full-tilt acceleration:
// relative, so the same estimate noise does not ask at a high limit what it would not at 0.21 rad.
TEST(CommandMapping, ATiltLimitRaiseIsWorthwhileOnlyBeyondTheEstimateNoise) {
  const double gain = 0.07;
  // from 0.21 rad as the old absolute step (0.015 rad: 7.0 % more): 0.222 rad gives 5.6 %, 0.23 rad 9.4 %
  EXPECT_FALSE(tiltLimitRaiseWorthwhile(0.21, 0.222, gain));
  EXPECT_TRUE(tiltLimitRaiseWorthwhile(0.21, 0.23, gain));
  EXPECT_TRUE(tiltLimitRaiseWorthwhile(0.21, tiltLimitForNominalAuthority(0.21, 0.49), gain));
  // an operator's 0.44 rad against a loaded machine's estimate of 0.459 rad: 4 % more, noise
  EXPECT_FALSE(tiltLimitRaiseWorthwhile(0.44, 0.459, gain));
  EXPECT_TRUE(tiltLimitRaiseWorthwhile(0.44, 0.49, gain));  // 10.5 % more
  EXPECT_FALSE(tiltLimitRaiseWorthwhile(0.44, 0.30, gain)) << "never lowered";
  EXPECT_FALSE(tiltLimitRaiseWorthwhile(0.44, 0.44, 0.0));
  EXPECT_THROW(tiltLimitRaiseWorthwhile(0.44, std::nan(""), gain), std::invalid_argument);
  EXPECT_THROW(tiltLimitRaiseWorthwhile(0.0, 0.3, gain), std::invalid_argument);
  EXPECT_THROW(tiltLimitRaiseWorthwhile(0.21, 0.3, -0.1), std::invalid_argument);
}
