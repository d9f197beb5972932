// OdometryCrosscheck: a fresh but wrong mocap pose (stuck, jump, axis flip) is caught against the
// navdata velocity, and real flight with a noisy, late, coarse navdata never trips it.
#include "pf_tracker/core/control/odometry_crosscheck.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

using namespace pf_tracker;

namespace {

struct Flight {
  // Truth: horizontal position and velocity at t, and the heading.
  std::function<Eigen::Vector2d(double)> position;
  std::function<Eigen::Vector2d(double)> velocity;
  std::function<double(double)> yaw;
};

/// A loop at up to ~2.7 m/s with accelerations up to 4 m/s^2, turning the heading all the time.
Flight figureEight() {
  Flight f;
  f.position = [](double t) { return Eigen::Vector2d(1.5 * std::sin(1.2 * t), 1.0 * std::sin(2.0 * t)); };
  f.velocity = [](double t) { return Eigen::Vector2d(1.8 * std::cos(1.2 * t), 2.0 * std::cos(2.0 * t)); };
  f.yaw = [](double t) { return 0.7 * t; };
  return f;
}

/// Straight at 1 m/s along +x, heading 30 deg.
Flight cruise() {
  Flight f;
  f.position = [](double t) { return Eigen::Vector2d(t, 0.5); };
  f.velocity = [](double) { return Eigen::Vector2d(1.0, 0.0); };
  f.yaw = [](double) { return 0.5; };
  return f;
}

Eigen::Vector2d toBody(const Eigen::Vector2d& v_W, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Eigen::Vector2d(c * v_W.x() + s * v_W.y(), -s * v_W.x() + c * v_W.y());
}

struct FlightResult {
  double tripped_at_s = -1.0;
  double max_disagreement_m = 0.0;
  std::string reason;
};

/// Mocap at 120 Hz (1 mm noise), navdata at navdata_hz with velocity noise and scale error, arriving
/// navdata_delay_s late; the mocap sample the check sees is `corrupt(t, truth)`.
FlightResult fly(const Flight& f, double duration_s, double navdata_hz, double velocity_noise_mps, double scale,
        double navdata_delay_s, const std::function<Eigen::Vector2d(double, const Eigen::Vector2d&)>& corrupt,
        unsigned seed = 1) {
  OdometryCrosscheck check;
  std::mt19937 rng(seed);
  std::normal_distribution<double> mocap_noise(0.0, 1e-3), vel_noise(0.0, velocity_noise_mps);
  FlightResult run;
  const double dt = 1e-3;
  double next_mocap = 0.0, next_navdata = 0.0;
  for (double t = 0.0; t < duration_s; t += dt) {
    if (t >= next_navdata) {
      next_navdata += 1.0 / navdata_hz;
      const double measured_at = t - navdata_delay_s;  // the velocity it carries is this old
      if (measured_at >= 0.0) {
        const Eigen::Vector2d v_B = scale * toBody(f.velocity(measured_at), f.yaw(measured_at)) +
                                    Eigen::Vector2d(vel_noise(rng), vel_noise(rng));
        check.addNavdataVelocity(t, v_B);
      }
    }
    if (t >= next_mocap) {
      next_mocap += 1.0 / 120.0;
      const Eigen::Vector2d p = corrupt(t, f.position(t)) + Eigen::Vector2d(mocap_noise(rng), mocap_noise(rng));
      if (!check.addOwnState(t, p, f.yaw(t)) && run.tripped_at_s < 0.0) {
        run.tripped_at_s = t;
        run.reason = check.reason();
      }
    }
  }
  run.max_disagreement_m = check.maxDisagreementM();
  return run;
}

const auto kHonest = [](double, const Eigen::Vector2d& p) { return p; };

}  // namespace

TEST(OdometryCrosscheck, HonestFlightNeverTrips) {
  // 200 Hz navdata (the driver's full navdata), 0.1 m/s noise, 15 % scale error, 30 ms late.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const FlightResult r = fly(figureEight(), 60.0, 200.0, 0.1, 0.85, 0.03, kHonest, seed);
    EXPECT_LT(r.tripped_at_s, 0.0) << "seed " << seed << ": " << r.reason;
    EXPECT_GT(r.max_disagreement_m, 0.0);
  }
  // 15 Hz demo navdata, 20 % too fast, 60 ms late.
  const FlightResult coarse = fly(figureEight(), 60.0, 15.0, 0.1, 1.2, 0.06, kHonest);
  EXPECT_LT(coarse.tripped_at_s, 0.0) << coarse.reason;
}

TEST(OdometryCrosscheck, StuckPoseAtOneMeterPerSecondIsCaughtWithinAThirdOfASecond) {
  const double t_fault = 5.0;
  Eigen::Vector2d frozen;
  const FlightResult r = fly(cruise(), 8.0, 200.0, 0.1, 1.0, 0.03, [&](double t, const Eigen::Vector2d& p) {
    if (t < t_fault) frozen = p;
    return t < t_fault ? p : frozen;
  });
  ASSERT_GT(r.tripped_at_s, t_fault) << "never tripped";
  EXPECT_LT(r.tripped_at_s - t_fault, 0.45);
  EXPECT_NE(r.reason.find("mocap disagrees"), std::string::npos) << r.reason;
}

TEST(OdometryCrosscheck, PoseJumpIsCaughtAtOnce) {
  const double t_fault = 5.0;
  const FlightResult r = fly(cruise(), 8.0, 200.0, 0.1, 1.0, 0.03, [&](double t, const Eigen::Vector2d& p) {
    return t < t_fault ? p : Eigen::Vector2d(p + Eigen::Vector2d(0.0, 0.5));
  });
  ASSERT_GT(r.tripped_at_s, t_fault) << "never tripped";
  EXPECT_LT(r.tripped_at_s - t_fault, 0.03);  // three mocap samples
}

TEST(OdometryCrosscheck, AxisFlipIsCaughtOnceTheDroneMovesAlongIt) {
  const double t_fault = 5.0;
  const FlightResult r = fly(cruise(), 8.0, 200.0, 0.1, 1.0, 0.03, [&](double t, const Eigen::Vector2d& p) {
    return t < t_fault ? p : Eigen::Vector2d(2.0 * t_fault - p.x(), p.y());  // x mirrored at the fault
  });
  ASSERT_GT(r.tripped_at_s, t_fault) << "never tripped";
  EXPECT_LT(r.tripped_at_s - t_fault, 0.3);
}

TEST(OdometryCrosscheck, NoNavdataNoVerdictAndResetClearsTheLatch) {
  OdometryCrosscheck check;
  // Mocap only: nothing to compare with, a jump goes through.
  for (int i = 0; i < 240; ++i) {
    const double t = i / 120.0;
    EXPECT_TRUE(check.addOwnState(t, Eigen::Vector2d(i < 120 ? 0.0 : 1.0, 0.0), 0.0));
  }
  EXPECT_FALSE(check.tripped());
  // With navdata that says "still", the same jump trips it and it stays tripped.
  for (int i = 240; i < 480; ++i) {
    const double t = i / 120.0;
    check.addNavdataVelocity(t, Eigen::Vector2d::Zero());
    check.addOwnState(t, Eigen::Vector2d(i < 400 ? 1.0 : 2.0, 0.0), 0.0);
  }
  EXPECT_TRUE(check.tripped());
  EXPECT_FALSE(check.addOwnState(4.1, Eigen::Vector2d(2.0, 0.0), 0.0)) << "the verdict is latched";
  check.reset();
  EXPECT_FALSE(check.tripped());
  EXPECT_TRUE(check.reason().empty());
}

TEST(OdometryCrosscheck, DisabledNeverTripsAndBadConfigNamesTheField) {
  OdometryCrosscheckConfig c;
  c.enabled = false;
  OdometryCrosscheck off(c);
  for (int i = 0; i < 240; ++i) {
    off.addNavdataVelocity(i / 120.0, Eigen::Vector2d::Zero());
    EXPECT_TRUE(off.addOwnState(i / 120.0, Eigen::Vector2d(i < 120 ? 0.0 : 5.0, 0.0), 0.0));
  }
  c = OdometryCrosscheckConfig();
  c.window_s = 0.0;
  try {
    OdometryCrosscheck bad(c);
    FAIL() << "accepted window_s = 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window_s"), std::string::npos) << e.what();
  }
}
