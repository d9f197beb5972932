// The QP against an independent solver on thousands of random problems: scripts/qp_oracle.py writes
// problems and the answers of scipy's linprog (feasibility, relaxation t*) and of a brute-force KKT
// enumeration in numpy (the minimiser); this test solves each with solveProjectionQp / solveRelaxed.
#include "pf_tracker/core/safety/small_qp.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace pf_tracker {
namespace {

struct Case {
  int id = 0;
  Eigen::Vector3d v_des;
  std::vector<QpRow> rows;
  char verdict = '?';
  Eigen::Vector3d v_oracle;
  double t_star = 0.0;
  int relax_tier = -1;
};

std::vector<Case> generate(int count, int seed) {
  const std::string out = "/tmp/pf_qp_oracle_" + std::to_string(seed) + "_" + std::to_string(::getpid()) + ".txt";
  const std::string cmd = "/usr/bin/python3 " PF_SOURCE_DIR "/scripts/qp_oracle.py --count " + std::to_string(count) +
                          " --seed " + std::to_string(seed) + " --out " + out;
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << "the oracle failed (needs python3-numpy and python3-scipy: scripts/install_deps.sh): " << cmd;
  std::vector<Case> cases;
  std::ifstream f(out);
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream in(line);
    Case c;
    int m = 0;
    in >> c.id >> m >> c.v_des.x() >> c.v_des.y() >> c.v_des.z();
    for (int i = 0; i < m; ++i) {
      QpRow r;
      int tier = 0;
      in >> r.normal.x() >> r.normal.y() >> r.normal.z() >> r.offset >> tier;
      r.tier = tier == 0 ? QpRow::Tier::Hard : tier == 1 ? QpRow::Tier::Firm : QpRow::Tier::Soft;
      c.rows.push_back(r);
    }
    in >> c.verdict >> c.v_oracle.x() >> c.v_oracle.y() >> c.v_oracle.z() >> c.t_star >> c.relax_tier;
    EXPECT_FALSE(in.fail()) << "bad oracle line " << cases.size();
    cases.push_back(c);
  }
  std::remove(out.c_str());
  return cases;
}

double worstViolation(const std::vector<QpRow>& rows, const Eigen::Vector3d& v, double relax, int relax_tier) {
  double worst = 0.0;
  for (const QpRow& r : rows) {
    const double n = r.normal.norm();
    const bool relaxed = (relax_tier == 2 && r.tier == QpRow::Tier::Soft) ||
                         (relax_tier == 1 && r.tier != QpRow::Tier::Hard);
    const double slack = r.normal.dot(v) / n - r.offset / n + (relaxed ? relax : 0.0);
    worst = std::max(worst, -slack);
  }
  return worst;
}

TEST(QpOracle, MatchesIndependentSolverOnRandomProblems) {
  const std::vector<Case> cases = generate(2500, 20261216);
  ASSERT_EQ(cases.size(), 2500u);
  int feasible = 0, infeasible = 0, borderline = 0, enumerated = 0;
  int probes_total = 0, probes_max = 0, bisected = 0;
  double max_err_feasible = 0.0, max_err_relaxed = 0.0, max_err_t = 0.0;
  for (const Case& c : cases) {
    const QpResult gi = solveProjectionQp(c.v_des, c.rows);
    enumerated += gi.used_enumeration ? 1 : 0;
    if (c.verdict == 'B') {
      ++borderline;
      if (gi.status == QpStatus::Optimal) {
        EXPECT_LT(worstViolation(c.rows, gi.v, 0.0, -1), 1e-8) << "case " << c.id;
      }
      continue;
    }
    if (c.verdict == 'F') {
      ++feasible;
      ASSERT_EQ(gi.status, QpStatus::Optimal) << "case " << c.id << " is feasible";
      const double err = (gi.v - c.v_oracle).norm();
      max_err_feasible = std::max(max_err_feasible, err);
      EXPECT_LT(err, 1e-6) << "case " << c.id;
      EXPECT_LT(worstViolation(c.rows, gi.v, 0.0, -1), 1e-8) << "case " << c.id;
      EXPECT_LE(gi.active_count, 3);
      for (int j = 0; j < gi.active_count; ++j) EXPECT_GE(gi.multiplier[j], 0.0);
      continue;
    }
    ++infeasible;
    EXPECT_EQ(gi.status, QpStatus::Infeasible) << "case " << c.id << " is infeasible";
    const QpResult rel = solveRelaxed(c.v_des, c.rows);
    ASSERT_EQ(rel.status, QpStatus::Relaxed) << "case " << c.id;
    EXPECT_EQ(rel.relaxed_tier == QpRow::Tier::Soft ? 2 : 1, c.relax_tier) << "case " << c.id;
    const double terr = std::abs(rel.relaxation - c.t_star);
    max_err_t = std::max(max_err_t, terr);
    EXPECT_LT(terr, 1e-6) << "case " << c.id << " t* " << c.t_star << " got " << rel.relaxation;
    const double err = (rel.v - c.v_oracle).norm();
    max_err_relaxed = std::max(max_err_relaxed, err);
    EXPECT_LT(err, 1e-5) << "case " << c.id;
    EXPECT_LT(worstViolation(c.rows, rel.v, rel.relaxation, c.relax_tier), 1e-8) << "case " << c.id;
    probes_total += rel.relaxation_probes;
    probes_max = std::max(probes_max, rel.relaxation_probes);
    bisected += rel.relaxation_bisected ? 1 : 0;
  }
  std::printf("qp oracle: %d feasible (max |dv| %.2e), %d infeasible (max |dt| %.2e, max |dv| %.2e), %d borderline, "
              "%d decided by the enumeration fallback\n",
              feasible, max_err_feasible, infeasible, max_err_t, max_err_relaxed, borderline, enumerated);
  std::printf("relaxation t*: %.2f probes per infeasible problem on average, at most %d (Farkas cuts); "
              "%d finished by the bisection fallback\n", infeasible ? double(probes_total) / infeasible : 0.0, probes_max,
              bisected);
  EXPECT_GT(feasible, 500);
  EXPECT_GT(infeasible, 300);
}

}  // namespace
}  // namespace pf_tracker
