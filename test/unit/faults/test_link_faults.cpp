// LinkFaultModel: each fault does what it says at its rate, the schedule switches at its phase
// boundaries, and a seed replays the same fates.
#include "pf_tracker/core/faults/link_faults.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace pf_tracker::faults;

namespace {

std::vector<std::uint8_t> datagram(std::uint32_t i) {
  return {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8), static_cast<std::uint8_t>(i >> 16), 0x55};
}

std::uint32_t idOf(const std::vector<std::uint8_t>& d) { return d[0] | (d[1] << 8) | (d[2] << 16); }

// Sends n datagrams 5 ms apart and collects every delivery (draining up to 10 s later).
std::vector<std::vector<std::uint8_t>> run(LinkFaultModel& m, int n, double gap_s = 0.005) {
  std::vector<std::vector<std::uint8_t>> out;
  for (int i = 0; i < n; ++i) {
    const double t = i * gap_s;
    m.popDue(t, out);
    const auto d = datagram(static_cast<std::uint32_t>(i));
    m.onDatagram(t, d.data(), d.size());
  }
  m.popDue(n * gap_s + 10.0, out);
  return out;
}

// |observed - p| within 5 standard deviations of a binomial with n trials.
void expectRate(double observed, double p, int n, const char* what) {
  EXPECT_NEAR(observed, p, 5.0 * std::sqrt(p * (1 - p) / n) + 1e-9) << what;
}

}  // namespace

TEST(LinkFaults, NoFaultDeliversEverythingInOrderAtOnce) {
  LinkFaultModel m{LinkFaultSchedule{}};
  std::vector<std::vector<std::uint8_t>> out;
  const auto d = datagram(7);
  m.onDatagram(1.0, d.data(), d.size());
  EXPECT_EQ(m.popDue(1.0, out), 1u);
  EXPECT_EQ(out[0], d);
  LinkFaultModel m2{LinkFaultSchedule{}};
  const auto all = run(m2, 1000);
  ASSERT_EQ(all.size(), 1000u);
  for (std::uint32_t i = 0; i < all.size(); ++i) EXPECT_EQ(idOf(all[i]), i);
}

TEST(LinkFaults, LossDuplicationAndCorruptionHappenAtTheirRates) {
  constexpr int n = 20000;
  LinkFaultSchedule s;
  s.baseline.loss_rate = 0.2;
  s.baseline.duplicate_rate = 0.1;
  s.baseline.corrupt_rate = 0.05;
  LinkFaultModel m(s);
  const auto out = run(m, n);
  const auto& c = m.counters();
  EXPECT_EQ(c.received, static_cast<std::uint64_t>(n));
  expectRate(double(c.dropped) / n, 0.2, n, "loss");
  expectRate(double(c.duplicated) / (n - c.dropped), 0.1, n - static_cast<int>(c.dropped), "duplicates");
  expectRate(double(c.corrupted) / (n - c.dropped), 0.05, n - static_cast<int>(c.dropped), "corruption");
  EXPECT_EQ(out.size(), (n - c.dropped) + c.duplicated);
  int damaged = 0;
  for (const auto& d : out) damaged += d[3] != 0x55 || idOf(d) >= static_cast<std::uint32_t>(n);
  EXPECT_GT(damaged, 0);
  EXPECT_LE(damaged, static_cast<int>(2 * c.corrupted)) << "only corrupted datagrams (and their duplicates) differ";
}

TEST(LinkFaults, DelayAndJitterBoundTheLatencyAndJitterReorders) {
  LinkFaultSchedule s;
  s.baseline.delay_s = 0.1;
  s.baseline.jitter_s = 0.05;
  LinkFaultModel m(s);
  std::vector<std::vector<std::uint8_t>> out;
  const auto d = datagram(1);
  m.onDatagram(0.0, d.data(), d.size());
  EXPECT_EQ(m.popDue(0.0999, out), 0u) << "nothing before the constant delay";
  EXPECT_EQ(m.popDue(0.1501, out), 1u) << "everything by delay + jitter";
  LinkFaultModel m2(s);
  const auto all = run(m2, 2000);  // 5 ms apart, 50 ms jitter: must reorder some
  ASSERT_EQ(all.size(), 2000u);
  int inversions = 0;
  for (std::size_t i = 1; i < all.size(); ++i) inversions += idOf(all[i]) < idOf(all[i - 1]);
  EXPECT_GT(inversions, 100);
}

TEST(LinkFaults, ReorderHoldsADatagramBehindItsSuccessors) {
  LinkFaultSchedule s;
  s.baseline.reorder_rate = 1.0;
  s.baseline.reorder_hold_s = 0.02;
  LinkFaultModel m(s);
  std::vector<std::vector<std::uint8_t>> out;
  const auto a = datagram(1);
  m.onDatagram(0.0, a.data(), a.size());
  EXPECT_EQ(m.popDue(0.019, out), 0u);
  EXPECT_EQ(m.popDue(0.020, out), 1u);
  EXPECT_EQ(m.counters().reordered, 1u);
}

TEST(LinkFaults, BlackoutPhaseDropsEverythingOnlyInsideItsWindow) {
  LinkFaultSchedule s;
  LinkFaultPhase p;
  p.start_s = 1.0;
  p.end_s = 2.0;
  p.impairment.blackout = true;
  s.phases.push_back(p);
  LinkFaultModel m(s);
  EXPECT_FALSE(m.activeAt(0.999).blackout);
  EXPECT_TRUE(m.activeAt(1.0).blackout);
  EXPECT_TRUE(m.activeAt(1.999).blackout);
  EXPECT_FALSE(m.activeAt(2.0).blackout);
  const auto out = run(m, 600);  // 0 .. 3 s
  EXPECT_EQ(m.counters().blacked_out, 200u);
  for (const auto& d : out) {
    const double sent_s = idOf(d) * 0.005;
    EXPECT_TRUE(sent_s < 1.0 - 1e-9 || sent_s >= 2.0 - 1e-9) << "datagram sent at " << sent_s << " s got through";
  }
}

TEST(LinkFaults, TheSameSeedReplaysTheSameFatesAndAnotherSeedDoesNot) {
  LinkFaultSchedule s;
  s.baseline.loss_rate = 0.3;
  s.baseline.jitter_s = 0.03;
  s.seed = 42;
  LinkFaultModel a(s), b(s);
  const auto ra = run(a, 3000), rb = run(b, 3000);
  EXPECT_EQ(ra, rb);
  s.seed = 43;
  LinkFaultModel c(s);
  EXPECT_NE(run(c, 3000), ra);
}

TEST(LinkFaults, YamlScheduleParsesAndBadInputIsNamed) {
  const auto s = parseLinkFaultSchedule(
      "{seed: 3, loss_rate: 0.1, jitter_s: 0.02, phases: [{start_s: 5, end_s: 6, blackout: true}]}", "at");
  EXPECT_EQ(s.seed, 3u);
  EXPECT_DOUBLE_EQ(s.baseline.loss_rate, 0.1);
  EXPECT_DOUBLE_EQ(s.baseline.jitter_s, 0.02);
  ASSERT_EQ(s.phases.size(), 1u);
  EXPECT_TRUE(s.phases[0].impairment.blackout);
  EXPECT_DOUBLE_EQ(s.phases[0].end_s, 6.0);
  EXPECT_TRUE(parseLinkFaultSchedule("", "at").baseline.none());

  auto expectBad = [](const std::string& yaml, const std::string& needle) {
    try {
      parseLinkFaultSchedule(yaml, "navdata");
      ADD_FAILURE() << yaml << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectBad("{loss_rate: 1.5}", "navdata.loss_rate");
  expectBad("{lossrate: 0.1}", "unknown key 'lossrate'");
  expectBad("{delay_s: -1}", "navdata.delay_s");
  expectBad("{jitter_s: .nan}", "navdata.jitter_s");
  expectBad("{phases: [{start_s: 2, end_s: 1}]}", "navdata.phases[0]");
  expectBad("{phases: [{start_s: 0, end_s: 1, corrupt_rate: x}]}", "navdata.phases[0].corrupt_rate");
  expectBad("{seed: -3}", "navdata.seed");
  expectBad("[1, 2]", "navdata: must be a mapping");
  expectBad("{a: [", "navdata: not valid YAML");
}
