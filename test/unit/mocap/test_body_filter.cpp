// BodyFilter, body YAML configuration, and the simulated mocap observer.
#include "pf_tracker/core/mocap/body_config.hpp"
#include "pf_tracker/core/mocap/body_filter.hpp"
#include "pf_tracker/core/sim/body_filter_sim.hpp"
#include "pf_tracker/core/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <limits>
#include <random>
#include <vector>

using namespace pf_tracker;

namespace {

Eigen::Quaterniond yawQ(double yaw) { return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())); }

struct TrackRun {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> v_est;
};

// Feeds a trajectory observed by the simulated mocap (noise as configured, no occlusion) to a filter.
TrackRun track(Trajectory& traj, const std::vector<double>& stamps, double noise_m, BodyFilter& f) {
  MocapSimConfig mc;
  mc.position_noise_m = noise_m;
  mc.seed = 7;
  MocapObserver obs(mc, {"body"});
  TrackRun r;
  for (double t : stamps) {
    const TrajectorySample s = traj.sample(t);
    const auto m = obs.observe(0, t, s.position_W, yawQ(s.yaw_rad));
    EXPECT_TRUE(m.has_value());
    const SampleStatus st = f.update(t, m->first, m->second);
    EXPECT_TRUE(st == SampleStatus::kAccepted || st == SampleStatus::kInitialized) << toString(st) << " at " << t;
    r.t.push_back(t);
    r.v_est.push_back(f.estimate().velocity_W);
  }
  return r;
}

// RMS of |v_est(t) - v_true(t - tau)| over samples with t >= from_s.
double rmsError(Trajectory& traj, const TrackRun& r, double from_s, double tau) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < from_s) continue;
    sum += (r.v_est[i] - traj.sample(r.t[i] - tau).velocity_W).squaredNorm();
    ++n;
  }
  return std::sqrt(sum / n);
}

// The time shift of the truth that best explains the estimate: the estimate's lag [s].
double lag(Trajectory& traj, const TrackRun& r, double from_s) {
  double best_tau = 0.0, best = std::numeric_limits<double>::infinity();
  for (double tau = -0.05; tau <= 0.05; tau += 0.0005) {
    const double e = rmsError(traj, r, from_s, tau);
    if (e < best) {
      best = e;
      best_tau = tau;
    }
  }
  return best_tau;
}

std::vector<double> regularStamps(double hz, double duration_s, double t0 = 1.0) {
  std::vector<double> s;
  for (int i = 0; i < static_cast<int>(duration_s * hz); ++i) s.push_back(t0 + i / hz);
  return s;
}

}  // namespace

TEST(BodyFilter, CircleAt120HzMeetsVelocityAccuracyAndLag) {
  CircleTrajectory circle(Eigen::Vector3d(0, 0, 1), 1.0, 1.0, false, 0.0);  // 1 m/s, 1 m radius
  BodyFilter f;
  const TrackRun r = track(circle, regularStamps(120.0, 20.0), 1e-3, f);
  const double rms = rmsError(circle, r, 2.0, 0.0);
  const double tau = lag(circle, r, 2.0);
  EXPECT_LE(rms, 0.03) << "velocity RMS error [m/s]";
  EXPECT_LE(std::abs(tau), 0.020) << "lag [s]";
  RecordProperty("velocity_rms_mm_per_s", static_cast<int>(rms * 1000.0));
  RecordProperty("lag_ms_x10", static_cast<int>(tau * 10000.0));
  std::printf("circle 1 m/s @120 Hz, 1 mm noise: velocity RMS %.1f mm/s, lag %.1f ms\n", rms * 1e3, tau * 1e3);
  // Sanity of the metric: a finite difference of the same samples is several times worse.
  MocapSimConfig mc;
  mc.seed = 7;
  MocapObserver obs(mc, {"body"});
  TrackRun fd;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  for (double t : regularStamps(120.0, 20.0)) {
    const Eigen::Vector3d p = obs.observe(0, t, circle.sample(t).position_W, Eigen::Quaterniond::Identity())->first;
    fd.t.push_back(t);
    fd.v_est.push_back((p - prev) * 120.0);
    prev = p;
  }
  const double fd_rms = rmsError(circle, fd, 2.0, 0.5 / 120.0);
  std::printf("finite difference of the same samples: velocity RMS %.1f mm/s\n", fd_rms * 1e3);
  EXPECT_GT(fd_rms, 3.0 * rms);
  EXPECT_NEAR(f.estimate().yaw_rate_radps, 1.0, 0.1);
}

TEST(BodyFilter, CircleWithIrregularStampsStaysAccurate) {
  CircleTrajectory circle(Eigen::Vector3d(0, 0, 1), 1.0, 1.0, true, 0.3);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> dt(0.004, 0.014);  // 70-250 Hz jitter
  std::vector<double> stamps;
  for (double t = 1.0; t < 21.0; t += dt(rng)) stamps.push_back(t);
  BodyFilter f;
  const TrackRun r = track(circle, stamps, 1e-3, f);
  EXPECT_LE(rmsError(circle, r, 2.0, 0.0), 0.03);
  EXPECT_LE(std::abs(lag(circle, r, 2.0)), 0.020);
}

TEST(BodyFilter, DuplicateAndOutOfOrderStampsAreIgnored) {
  BodyFilter f;
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_EQ(f.update(1.0, Eigen::Vector3d(0, 0, 0), q), SampleStatus::kInitialized);
  for (int i = 1; i <= 20; ++i) {
    EXPECT_EQ(f.update(1.0 + 0.01 * i, Eigen::Vector3d(0.005 * i, 0, 0), q), SampleStatus::kAccepted);
  }
  const BodyEstimate before = f.estimate();
  // Same stamp again, even with a different pose: ignored, estimate untouched.
  EXPECT_EQ(f.update(1.2, Eigen::Vector3d(0.3, 0, 0), q), SampleStatus::kDuplicate);
  EXPECT_EQ(f.update(1.15, Eigen::Vector3d(0.075, 0, 0), q), SampleStatus::kOutOfOrder);
  EXPECT_EQ(f.estimate().stamp_s, before.stamp_s);
  EXPECT_EQ(f.estimate().position_W, before.position_W);
  EXPECT_EQ(f.estimate().velocity_W, before.velocity_W);
  EXPECT_NEAR(f.estimate().velocity_W.x(), 0.5, 0.05);
}

TEST(BodyFilter, OutlierJumpIsRejectedAndDoesNotSpikeVelocity) {
  BodyFilter f;
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const double v = 0.8, dt = 1.0 / 120.0;
  double max_dev = 0.0;
  for (int i = 0; i < 240; ++i) {
    const double t = i * dt;
    Eigen::Vector3d p(v * t, 0.0, 1.0);
    const bool outlier = (i == 150 || i == 151);  // a reflection seen for two frames, 0.5 m away
    if (outlier) p.y() += 0.5;
    const SampleStatus s = f.update(t, p, q);
    if (outlier) {
      EXPECT_EQ(s, SampleStatus::kJump);
    } else if (i > 0) {
      EXPECT_EQ(s, SampleStatus::kAccepted);
    }
    if (i > 120) max_dev = std::max(max_dev, (f.estimate().velocity_W - Eigen::Vector3d(v, 0, 0)).norm());
  }
  EXPECT_LT(max_dev, 0.05) << "velocity disturbed by the rejected outlier [m/s]";
  // A rejected sample must not refresh the stale timer.
  BodyFilterConfig c;
  c.jump_reset_count = 1000;
  c.frozen_after_identical = 0;  // the same synthetic pose again and again: not the frozen test here
  BodyFilter g(c);
  g.update(0.0, Eigen::Vector3d::Zero(), q);
  for (int i = 1; i <= 15; ++i) EXPECT_EQ(g.update(0.01 * i, Eigen::Vector3d(5, 0, 0), q), SampleStatus::kJump);
  EXPECT_TRUE(g.stale(0.151));
  // Once stale, the next sample restarts the filter wherever the body is now.
  EXPECT_EQ(g.update(0.16, Eigen::Vector3d(5, 0, 0), q), SampleStatus::kInitialized);
}

TEST(BodyFilter, TeleportedBodyRestartsAfterConsecutiveJumps) {
  BodyFilterConfig c;
  c.jump_reset_count = 5;
  c.frozen_after_identical = 0;  // noise-free synthetic poses: a real mocap never repeats one bit for bit
  BodyFilter f(c);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  int t = 0;
  for (; t < 50; ++t) f.update(t * 0.01, Eigen::Vector3d(0, 0, 1), q);
  for (int k = 1; k <= 4; ++k, ++t) EXPECT_EQ(f.update(t * 0.01, Eigen::Vector3d(2, 0, 1), q), SampleStatus::kJump);
  EXPECT_EQ(f.update(t * 0.01, Eigen::Vector3d(2, 0, 1), q), SampleStatus::kInitialized);
  EXPECT_EQ(f.estimate().position_W, Eigen::Vector3d(2, 0, 1));
  EXPECT_EQ(f.estimate().velocity_W, Eigen::Vector3d::Zero()) << "a teleport must not become a velocity spike";
  EXPECT_FALSE(f.valid(t * 0.01)) << "not valid until min_samples after a restart";
}

TEST(BodyFilter, StaleAfterGapAndRecovers) {
  BodyFilter f;  // stale_after 0.15 s, min_samples 10
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_TRUE(f.stale(0.0));
  EXPECT_FALSE(f.valid(0.0));
  for (int i = 0; i < 20; ++i) f.update(i * 0.01, Eigen::Vector3d(0.01 * i, 0, 0), q);
  const double last = 0.19;
  EXPECT_TRUE(f.valid(last));
  EXPECT_FALSE(f.stale(last + 0.149));
  EXPECT_TRUE(f.stale(last + 0.151));
  EXPECT_NEAR(f.age(last + 0.151), 0.151, 1e-12);
  // Samples return after the gap: the filter restarts (old velocity is meaningless) and becomes valid
  // again after min_samples.
  EXPECT_EQ(f.update(1.0, Eigen::Vector3d(3, 0, 0), q), SampleStatus::kInitialized);
  EXPECT_FALSE(f.stale(1.0));
  EXPECT_FALSE(f.valid(1.0));
  for (int i = 1; i < 10; ++i) f.update(1.0 + 0.01 * i, Eigen::Vector3d(3 + 1e-4 * i, 0, 0), q);
  EXPECT_TRUE(f.valid(1.09));
}

TEST(BodyFilter, FrozenPoseWithFreshStampsGoesStale) {
  BodyFilter f;  // frozen_after_identical 10, stale_after 0.15 s
  const Eigen::Quaterniond q = yawQ(0.3);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-3);
  // A still body with a real mocap's noise is never "frozen".
  for (int i = 0; i < 600; ++i) {
    const Eigen::Vector3d p(1.0 + noise(rng), 2.0 + noise(rng), 0.5 + noise(rng));
    ASSERT_EQ(f.update(i / 120.0, p, q) == SampleStatus::kFrozen, false) << "sample " << i;
  }
  const double t0 = 599 / 120.0;
  EXPECT_TRUE(f.valid(t0));
  // The stream freezes: the same pose bit for bit, stamps still advancing (PX4's "stuck").
  const Eigen::Vector3d stuck(1.0, 2.0, 0.5);
  int first_frozen = -1;
  for (int k = 1; k <= 60; ++k) {
    const SampleStatus s = f.update(t0 + k / 120.0, stuck, q);
    if (s == SampleStatus::kFrozen && first_frozen < 0) first_frozen = k;
    if (first_frozen > 0) {
      EXPECT_EQ(s, SampleStatus::kFrozen) << "repeat " << k;
    }
  }
  // The first copy is a new sample; it is the 10th identical one that is rejected.
  EXPECT_EQ(first_frozen, 10);
  const double last_accepted = t0 + 9 / 120.0;
  EXPECT_NEAR(f.age(t0 + 60 / 120.0), 60 / 120.0 - 9 / 120.0, 1e-9);
  EXPECT_TRUE(f.stale(last_accepted + 0.151));
  // The stream comes back (noise again): the filter restarts and is valid after min_samples.
  const double t1 = t0 + 61 / 120.0;
  EXPECT_EQ(f.update(t1, Eigen::Vector3d(1.2, 2.0, 0.5), q), SampleStatus::kInitialized);
  for (int i = 1; i < 10; ++i) f.update(t1 + i / 120.0, Eigen::Vector3d(1.2 + noise(rng), 2.0, 0.5), q);
  EXPECT_TRUE(f.valid(t1 + 9 / 120.0));
}

TEST(BodyFilter, FrozenCheckCanBeDisabledAndDuplicatesDoNotCount) {
  BodyFilterConfig c;
  c.frozen_after_identical = 0;
  BodyFilter off(c);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int i = 0; i < 100; ++i) EXPECT_NE(off.update(i * 0.01, Eigen::Vector3d(1, 0, 0), q), SampleStatus::kFrozen);
  EXPECT_TRUE(off.valid(0.99));
  // The same stamp again is a duplicate, not a repeat of a frozen stream.
  BodyFilter on;
  on.update(0.0, Eigen::Vector3d(1, 0, 0), q);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(on.update(0.0, Eigen::Vector3d(1, 0, 0), q), SampleStatus::kDuplicate);
  c.frozen_after_identical = -1;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(BodyFilter, InvalidSamplesAreRejectedWithoutRefreshingStaleness) {
  BodyFilter f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_EQ(f.update(nan, Eigen::Vector3d::Zero(), q), SampleStatus::kInvalid);
  EXPECT_EQ(f.update(0.0, Eigen::Vector3d(0, nan, 0), q), SampleStatus::kInvalid);
  EXPECT_EQ(f.update(0.0, Eigen::Vector3d::Zero(), Eigen::Quaterniond(2, 0, 0, 0)), SampleStatus::kInvalid);
  EXPECT_FALSE(f.initialized());
  f.update(0.0, Eigen::Vector3d::Zero(), q);
  EXPECT_EQ(f.update(0.1, Eigen::Vector3d(0, 0, std::numeric_limits<double>::infinity()), q), SampleStatus::kInvalid);
  EXPECT_TRUE(f.stale(0.16));
}

TEST(BodyFilter, YawRateAcrossTheWrap) {
  BodyFilter f;
  double max_err = 0.0;
  for (int i = 0; i < 1200; ++i) {  // 10 s at 1 rad/s: crosses +-pi
    const double t = i / 120.0;
    f.update(t, Eigen::Vector3d::Zero(), yawQ(2.5 + t));
    if (t > 1.0) max_err = std::max(max_err, std::abs(f.estimate().yaw_rate_radps - 1.0));
  }
  EXPECT_LT(max_err, 0.05);
  EXPECT_NEAR(std::remainder(f.estimate().yaw_rad - (2.5 + 1199 / 120.0), 2 * M_PI), 0.0, 0.01);
}

TEST(BodyFilter, KeepsRollAndPitchOfTheMeasurement) {
  BodyFilter f;
  const Eigen::Quaterniond q = yawQ(0.7) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(-0.05, Eigen::Vector3d::UnitX());
  for (int i = 0; i < 10; ++i) f.update(i * 0.01, Eigen::Vector3d(1e-4 * i, 0, 0), q);
  EXPECT_LT(f.estimate().orientation_W.angularDistance(q), 1e-6);
}

TEST(BodyFilter, PredictExtrapolatesWithoutChangingTheFilter) {
  BodyFilter f;
  for (int i = 0; i < 100; ++i) f.update(i * 0.01, Eigen::Vector3d(0.5 * i * 0.01, 0, 0), Eigen::Quaterniond::Identity());
  const BodyEstimate now = f.estimate();
  const BodyEstimate later = f.predict(now.stamp_s + 0.1);
  EXPECT_NEAR(later.position_W.x() - now.position_W.x(), 0.05, 0.005);
  EXPECT_GT(later.position_var_m2.x(), now.position_var_m2.x());
  EXPECT_EQ(f.estimate().position_W, now.position_W);
}

TEST(BodyFilterConfig, RejectsBadValuesNamingTheField) {
  BodyFilterConfig c;
  c.stale_after_s = -1.0;
  try {
    BodyFilter f(c);
    FAIL() << "accepted negative stale_after_s";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stale_after_s"), std::string::npos) << e.what();
  }
  c = BodyFilterConfig();
  c.jerk_psd = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(RateEstimator, MeasuresTheSampleRate) {
  RateEstimator r(50);
  EXPECT_EQ(r.rateHz(), 0.0);
  for (int i = 0; i < 200; ++i) r.add(i / 120.0);
  EXPECT_NEAR(r.rateHz(), 120.0, 1e-6);
}

// ---- body configuration ----
TEST(BodyConfig, ExampleFileParses) {
  const auto bodies = loadBodiesFile(std::string(PF_SOURCE_DIR) + "/config/bodies_example.yaml");
  ASSERT_GE(bodies.size(), 3u);
  bool drone = false, target = false, obstacle = false;
  for (const auto& b : bodies) {
    drone |= b.role == BodyRole::kDrone;
    target |= b.role == BodyRole::kTarget;
    if (b.role == BodyRole::kObstacle) {
      obstacle = true;
      EXPECT_FALSE(b.shape.empty());
    }
    if (b.trajectory.IsMap()) {
      EXPECT_NO_THROW(makeTrajectory(b.trajectory)) << b.name;
    }
  }
  EXPECT_TRUE(drone && target && obstacle);
}

TEST(BodyConfig, EveryShippedBodiesFileParses) {
  // Fleet and scenario files of the whole project share this format: a typo there fails here, not in
  // the middle of a launch.
  int files = 0;
  for (const char* dir : {"/config", "/config/scenarios", "/test/integration"}) {
    const std::filesystem::path d = std::string(PF_SOURCE_DIR) + dir;
    if (!std::filesystem::is_directory(d)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(d)) {
      if (entry.path().extension() != ".yaml") continue;
      const YAML::Node root = YAML::LoadFile(entry.path().string());
      if (!root.IsMap() || !root["bodies"]) continue;
      ++files;
      std::vector<BodyConfig> bodies;
      ASSERT_NO_THROW(bodies = loadBodiesFile(entry.path().string())) << entry.path();
      for (const auto& b : bodies) {
        if (!b.trajectory.IsMap()) continue;
        std::unique_ptr<Trajectory> t;
        ASSERT_NO_THROW(t = makeTrajectory(b.trajectory)) << entry.path() << ": " << b.name;
        for (double s = 0.0; s < 120.0; s += 0.5) ASSERT_TRUE(t->sample(s).position_W.allFinite());
      }
    }
  }
  EXPECT_GE(files, 2);
}

TEST(BodyConfig, DefaultsFrameToName) {
  const auto b = parseBodies(YAML::Load("bodies: [{name: drone1, role: drone}]"));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].frame, "drone1");
  EXPECT_TRUE(b[0].pose_topic.empty());
}

TEST(BodyConfig, BadEntriesNameTheProblem) {
  auto expectError = [](const char* yaml, const char* needle) {
    try {
      parseBodies(YAML::Load(yaml));
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectError("bodies: [{name: a, role: drone, colour: red}]", "unknown key 'colour'");
  expectError("bodies: [{name: a, role: pilot}]", "role");
  expectError("bodies: [{name: p, role: obstacle}]", "needs a shape");
  expectError("bodies: [{name: p, role: obstacle, shape: box, dimensions: [1, 2]}]", "3 values");
  expectError("bodies: [{name: p, role: obstacle, shape: sphere, dimensions: [-1]}]", "dimensions[0]");
  expectError("bodies: [{name: a, role: drone}, {name: a, role: target}]", "duplicate name");
  expectError("bodies: [{name: a, role: drone}, {name: b, frame: a, role: target}]", "frame 'a'");
  expectError("bodies: [{name: 1a, role: drone}]", "name must match");
  expectError("bodies: [{role: drone}]", "missing 'name'");
  expectError("robots: []", "'bodies:' list");
  EXPECT_THROW(loadBodiesFile("/nonexistent/bodies.yaml"), std::invalid_argument);
}

// ---- simulated mocap ----
TEST(MocapObserver, SeededNoiseIsReproducibleWithTheConfiguredStd) {
  MocapSimConfig c;
  c.seed = 42;
  MocapObserver a(c, {"x", "y"}), b(c, {"x", "y"});
  double sum2 = 0.0, ang2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto ma = a.observe(0, i * 0.01, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond::Identity());
    const auto mb = b.observe(0, i * 0.01, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond::Identity());
    ASSERT_TRUE(ma && mb);
    ASSERT_EQ(ma->first, mb->first);
    sum2 += (ma->first - Eigen::Vector3d(1, 2, 3)).squaredNorm();
    ang2 += std::pow(ma->second.angularDistance(Eigen::Quaterniond::Identity()), 2);
  }
  EXPECT_NEAR(std::sqrt(sum2 / (3 * n)), 1e-3, 5e-5);
  EXPECT_NEAR(std::sqrt(ang2 / (3 * n)), c.orientation_noise_rad, 0.1 * c.orientation_noise_rad);
}

TEST(MocapObserver, ScriptedAndRandomOcclusions) {
  MocapSimConfig c;
  c.scripted = {{"y", 1.0, 0.5}};
  MocapObserver o(c, {"x", "y"});
  EXPECT_FALSE(o.occluded(1, 0.99));
  EXPECT_TRUE(o.occluded(1, 1.0));
  EXPECT_TRUE(o.occluded(1, 1.49));
  EXPECT_FALSE(o.occluded(1, 1.5));
  EXPECT_FALSE(o.occluded(0, 1.2));
  c.scripted = {{"z", 0.0, 1.0}};
  EXPECT_THROW(MocapObserver(c, {"x"}), std::invalid_argument);

  c.scripted.clear();
  c.occlusion_rate_hz = 0.5;
  MocapObserver r(c, {"x"});
  int hidden = 0, episodes = 0;
  bool was = false;
  const int n = 100000;  // 1000 s at 100 Hz
  for (int i = 0; i < n; ++i) {
    const bool h = r.occluded(0, i * 0.01);
    hidden += h;
    episodes += h && !was;
    was = h;
  }
  // Expected ~0.5 episodes/s, mean duration 0.3 s: ~13 % hidden.
  EXPECT_NEAR(episodes / 1000.0, 0.5 / (1.0 + 0.5 * 0.3), 0.1);
  EXPECT_NEAR(static_cast<double>(hidden) / n, 0.13, 0.04);
}

TEST(PoseHistory, InterpolatesAndLimitsExtrapolation) {
  PoseHistory h(1.0, 0.1);
  EXPECT_FALSE(h.at(0.0));
  EXPECT_TRUE(h.add(0.0, Eigen::Vector3d(0, 0, 0), yawQ(0.0), Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(h.add(0.1, Eigen::Vector3d(0.1, 0, 0), yawQ(0.2), Eigen::Vector3d(1, 0, 0)));
  EXPECT_FALSE(h.add(0.1, Eigen::Vector3d(5, 0, 0), yawQ(0.0), Eigen::Vector3d::Zero()));
  const auto mid = h.at(0.05);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->first.x(), 0.05, 1e-12);
  EXPECT_NEAR(yawOf(mid->second), 0.1, 1e-9);
  const auto ahead = h.at(0.15);
  ASSERT_TRUE(ahead);
  EXPECT_NEAR(ahead->first.x(), 0.15, 1e-12);
  EXPECT_FALSE(h.at(0.25));
  EXPECT_FALSE(h.at(-0.01));
}
