// MocapFaultInjector: every fault type does what it says, only on its body and inside its window.
#include "pf_tracker/core/faults/mocap_faults.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace pf_tracker::faults;

namespace {

MocapSample sample(const std::string& body, double t, const Eigen::Vector3d& p) {
  MocapSample s;
  s.body = body;
  s.stamp_s = t;
  s.position_W = p;
  return s;
}

// Feeds `seconds` of a 100 Hz mocap with a drone moving along x at 1 m/s and a static person at
// (2, 3, 1); returns every released sample (all released by the end).
std::vector<MocapSample> fly(MocapFaultInjector& inj, double seconds) {
  std::vector<MocapSample> out;
  const int n = static_cast<int>(std::lround(seconds * 100));
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.01;
    inj.onFrame(t, {sample("drone", t, Eigen::Vector3d(t, 0, 1)), sample("person", t, Eigen::Vector3d(2, 3, 1))});
    for (auto& frame : inj.popDue(t)) out.insert(out.end(), frame.begin(), frame.end());
  }
  for (auto& frame : inj.popDue(1e9)) out.insert(out.end(), frame.begin(), frame.end());
  return out;
}

MocapFault fault(MocapFaultType type, double start_s, double end_s) {
  MocapFault f;
  f.type = type;
  f.body = "drone";
  f.start_s = start_s;
  f.end_s = end_s;
  return f;
}

std::vector<MocapSample> of(const std::vector<MocapSample>& all, const std::string& body) {
  std::vector<MocapSample> out;
  for (const auto& s : all) if (s.body == body) out.push_back(s);
  return out;
}

}  // namespace

TEST(MocapFaults, OffDropsOnlyThatBodyInsideTheWindow) {
  MocapFaultInjector inj({fault(MocapFaultType::kOff, 1.0, 2.0)});
  const auto out = fly(inj, 3.0);
  const auto drone = of(out, "drone");
  EXPECT_EQ(drone.size(), 200u);
  for (const auto& s : drone) EXPECT_TRUE(s.stamp_s < 1.0 - 1e-9 || s.stamp_s >= 2.0 - 1e-9) << s.stamp_s;
  EXPECT_EQ(of(out, "person").size(), 300u) << "other bodies unaffected";
  EXPECT_EQ(inj.counters().dropped, 100u);
}

TEST(MocapFaults, StuckFreezesThePoseButNotTheStamps) {
  MocapFaultInjector inj({fault(MocapFaultType::kStuck, 1.0, 2.0)});
  const auto drone = of(fly(inj, 3.0), "drone");
  ASSERT_EQ(drone.size(), 300u);
  for (const auto& s : drone) {
    if (s.stamp_s >= 1.0 - 1e-9 && s.stamp_s < 2.0 - 1e-9) EXPECT_NEAR(s.position_W.x(), 1.0, 1e-9) << s.stamp_s;
    else EXPECT_NEAR(s.position_W.x(), s.stamp_s, 1e-9);
  }
  EXPECT_NEAR(drone[150].stamp_s, 1.5, 1e-9);
}

TEST(MocapFaults, GarbageJumpFlipAndYUpAlterThePosition) {
  MocapFault jump = fault(MocapFaultType::kJump, 0.0, 1e9);
  jump.offset_m = Eigen::Vector3d(0.5, 0, 0);
  MocapFaultInjector a({jump});
  for (const auto& s : of(fly(a, 1.0), "drone")) EXPECT_NEAR(s.position_W.x(), s.stamp_s + 0.5, 1e-9);

  MocapFaultInjector b({fault(MocapFaultType::kGarbage, 0.5, 1e9)});
  const auto g = of(fly(b, 1.0), "drone");
  EXPECT_TRUE(std::isfinite(g[10].position_W.x()));
  EXPECT_TRUE(std::isnan(g[60].position_W.x()));

  MocapFault flip = fault(MocapFaultType::kAxisFlip, 0.0, 1e9);
  flip.axis = 'x';
  flip.body = "person";
  MocapFaultInjector c({flip});
  EXPECT_NEAR(of(fly(c, 0.1), "person")[0].position_W.x(), -2.0, 1e-12);

  MocapFault yup = fault(MocapFaultType::kYUp, 0.0, 1e9);
  yup.body = "person";
  MocapFaultInjector d({yup});
  const auto p = of(fly(d, 0.1), "person")[0];
  EXPECT_TRUE(p.position_W.isApprox(Eigen::Vector3d(2, 1, -3), 1e-12)) << p.position_W.transpose();
}

TEST(MocapFaults, SwapTradesTheTwoNames) {
  MocapFault swap = fault(MocapFaultType::kSwap, 0.0, 1e9);
  swap.other_body = "person";
  MocapFaultInjector inj({swap});
  const auto out = fly(inj, 0.5);
  const auto drone = of(out, "drone"), person = of(out, "person");
  ASSERT_EQ(drone.size(), 50u);
  ASSERT_EQ(person.size(), 50u);
  EXPECT_TRUE(drone[0].position_W.isApprox(Eigen::Vector3d(2, 3, 1))) << "the drone's name carries the person's pose";
  EXPECT_NEAR(person[20].position_W.x(), 0.2, 1e-9);
}

TEST(MocapFaults, SlowKeepsEveryNthAndIntermittentAlternates) {
  MocapFault slow = fault(MocapFaultType::kSlow, 0.0, 1e9);
  slow.keep_every = 4;
  MocapFaultInjector a({slow});
  EXPECT_EQ(of(fly(a, 2.0), "drone").size(), 50u);

  // Window boundaries between 10 ms samples, so that no sample sits on a boundary.
  MocapFault blink = fault(MocapFaultType::kIntermittent, 1.005, 3.005);
  blink.on_s = 0.2;
  blink.off_s = 0.3;
  MocapFaultInjector b({blink});
  const auto drone = of(fly(b, 4.0), "drone");
  EXPECT_EQ(drone.size(), 101u + 4 * 20u + 99u);  // 0.00-1.00, 4 "on" slots of 0.2 s, 3.01-3.99
  for (const auto& s : drone) {
    if (s.stamp_s < 1.005 || s.stamp_s >= 3.005) continue;
    EXPECT_LT(std::fmod(s.stamp_s - 1.005, 0.5), 0.2) << s.stamp_s;
  }
}

TEST(MocapFaults, DelayedReleasesLaterWithTheOriginalStamp) {
  MocapFault late = fault(MocapFaultType::kDelayed, 0.0, 1e9);
  late.delay_s = 0.2;
  MocapFaultInjector inj({late});
  inj.onFrame(1.0, {sample("drone", 0.995, Eigen::Vector3d(1, 0, 1)), sample("person", 0.995, Eigen::Vector3d(2, 3, 1))});
  auto now = inj.popDue(1.0);
  ASSERT_EQ(now.size(), 1u);
  EXPECT_EQ(now[0].size(), 1u);
  EXPECT_EQ(now[0][0].body, "person");
  EXPECT_TRUE(inj.popDue(1.199).empty());
  auto later = inj.popDue(1.2);
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(later[0][0].body, "drone");
  EXPECT_DOUBLE_EQ(later[0][0].stamp_s, 0.995);
}

TEST(MocapFaults, YamlParsesAndBadFaultsAreNamed) {
  const auto f = parseMocapFaults(
      "[{body: drone1, type: off, start_s: 10, end_s: 12},"
      " {body: person, type: jump, offset_m: [0.5, 0, 0], start_s: 5},"
      " {body: a, type: swap, other_body: b}]",
      "mocap_faults");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].type, MocapFaultType::kOff);
  EXPECT_DOUBLE_EQ(f[0].end_s, 12.0);
  EXPECT_TRUE(std::isinf(f[1].end_s));
  EXPECT_DOUBLE_EQ(f[1].offset_m.x(), 0.5);
  EXPECT_EQ(f[2].other_body, "b");
  auto expectBad = [](const std::string& yaml, const std::string& needle) {
    try {
      parseMocapFaults(yaml, "mocap_faults");
      ADD_FAILURE() << yaml << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectBad("[{body: a, type: explode}]", "unknown mocap fault type 'explode'");
  expectBad("[{body: a, type: off, start_s: 3, end_s: 2}]", "mocap_faults[0].end_s");
  expectBad("[{body: a, type: swap}]", "mocap_faults[0].other_body");
  expectBad("[{body: a, type: slow, keep_every: 1}]", "keep_every");
  expectBad("[{body: a, type: axis_flip, axis: w}]", "axis");
  expectBad("[{body: a, type: off, when: 3}]", "unknown key 'when'");
  expectBad("[{type: off}]", "needs body and type");
  expectBad("[{body: a, type: jump, offset_m: [1, 2]}]", "offset_m");
  expectBad("{body: a}", "must be a list");
}
