#include "pf_tracker/core/safety/small_qp.hpp"

#include <gtest/gtest.h>

#include <random>

namespace pf_tracker {
namespace {

QpRow row(double ax, double ay, double az, double b, QpRow::Tier tier = QpRow::Tier::Soft) {
  QpRow r;
  r.normal = Eigen::Vector3d(ax, ay, az);
  r.offset = b;
  r.tier = tier;
  return r;
}

TEST(SmallQp, NoRowsReturnsTheWish) {
  const QpResult r = solveProjectionQp(Eigen::Vector3d(1, 2, 3), {});
  EXPECT_EQ(r.status, QpStatus::Optimal);
  EXPECT_TRUE(r.v.isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_EQ(r.active_count, 0);
}

TEST(SmallQp, ProjectsOntoOneHalfSpaceWithUnnormalisedRow) {
  // 2 x >= 2  <=>  x >= 1
  const QpResult r = solveProjectionQp(Eigen::Vector3d(-1, 0.5, 0), {row(2, 0, 0, 2)});
  ASSERT_EQ(r.status, QpStatus::Optimal);
  EXPECT_NEAR(r.v.x(), 1.0, 1e-12);
  EXPECT_NEAR(r.v.y(), 0.5, 1e-12);
  ASSERT_EQ(r.active_count, 1);
  EXPECT_NEAR(r.multiplier[0], 4.0, 1e-9);  // d/dv ||v - v_des||^2 = 2 (v - v_des) = 4 e_x
}

TEST(SmallQp, DuplicateAndParallelRowsDoNotCycle) {
  std::vector<QpRow> rows = {row(1, 0, 0, 1), row(1, 0, 0, 1), row(3, 0, 0, 3), row(1, 0, 0, 0.5),
                             row(0, 1, 0, 1), row(0, 2, 0, 2)};
  const QpResult r = solveProjectionQp(Eigen::Vector3d(0, 0, 0), rows);
  ASSERT_EQ(r.status, QpStatus::Optimal);
  EXPECT_TRUE(r.v.isApprox(Eigen::Vector3d(1, 1, 0), 1e-12));
  EXPECT_LE(r.active_count, 3);
  EXPECT_FALSE(r.used_enumeration);
}

TEST(SmallQp, DegenerateVertexWithFiveRows) {
  // Five planes through (1, 1, 1), the wish outside all of them.
  const Eigen::Vector3d vertex(1, 1, 1);
  std::vector<QpRow> rows;
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1),
                                  Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1, 1, 1)}) {
    rows.push_back(row(a.x(), a.y(), a.z(), a.dot(vertex)));
  }
  const QpResult r = solveProjectionQp(Eigen::Vector3d(-2, -3, -1), rows);
  ASSERT_EQ(r.status, QpStatus::Optimal);
  EXPECT_TRUE(r.v.isApprox(vertex, 1e-12));
  const QpResult e = solveProjectionQpByEnumeration(Eigen::Vector3d(-2, -3, -1), rows);
  EXPECT_TRUE(e.v.isApprox(vertex, 1e-12));
}

TEST(SmallQp, EmptySlabIsInfeasibleAndRelaxedToItsMiddle) {
  // x >= 1 and x <= 0: both Soft -> t* = 0.5, v.x = 0.5.
  std::vector<QpRow> rows = {row(1, 0, 0, 1), row(-1, 0, 0, 0)};
  EXPECT_EQ(solveProjectionQp(Eigen::Vector3d(3, 0, 0), rows).status, QpStatus::Infeasible);
  const QpResult r = solveRelaxed(Eigen::Vector3d(3, 0.2, 0), rows);
  ASSERT_EQ(r.status, QpStatus::Relaxed);
  EXPECT_NEAR(r.relaxation, 0.5, 1e-6);
  EXPECT_NEAR(r.v.x(), 0.5, 1e-6);
  EXPECT_NEAR(r.v.y(), 0.2, 1e-6);  // the free directions stay as wished
}

TEST(SmallQp, FirmRowsStayHardWhileSoftRowsGiveWay) {
  // A wall (Firm) says x <= 0; a body (Soft) wants x >= 1: the wall wins, t* = 1.
  std::vector<QpRow> rows = {row(-1, 0, 0, 0, QpRow::Tier::Firm), row(1, 0, 0, 1, QpRow::Tier::Soft)};
  const QpResult r = solveRelaxed(Eigen::Vector3d(2, 0, 0), rows);
  ASSERT_EQ(r.status, QpStatus::Relaxed);
  EXPECT_EQ(r.relaxed_tier, QpRow::Tier::Soft);
  EXPECT_NEAR(r.relaxation, 1.0, 1e-6);
  EXPECT_LE(r.v.x(), 1e-9);
}

TEST(SmallQp, PeersGiveWayBeforePeople) {
  // A person's row (Body) wants x >= 1, a peer's (Soft) wants x <= 0: the peer row is relaxed.
  std::vector<QpRow> rows = {row(1, 0, 0, 1, QpRow::Tier::Body), row(-1, 0, 0, 0, QpRow::Tier::Soft)};
  const QpResult r = solveRelaxed(Eigen::Vector3d(0, 0, 0), rows);
  ASSERT_EQ(r.status, QpStatus::Relaxed);
  EXPECT_EQ(r.relaxed_tier, QpRow::Tier::Soft);
  EXPECT_NEAR(r.v.x(), 1.0, 1e-6);
  EXPECT_NEAR(r.relaxation, 1.0, 1e-6);
}

TEST(SmallQp, FirmRowsAreRelaxedOnlyWhenTheyContradictEachOther) {
  // Two walls that leave no room (x <= -0.5 and x >= 0.5, both Firm), speed box Hard.
  std::vector<QpRow> rows = {row(-1, 0, 0, 0.5, QpRow::Tier::Firm), row(1, 0, 0, 0.5, QpRow::Tier::Firm),
                             row(-1, 0, 0, -2.0, QpRow::Tier::Hard), row(1, 0, 0, -2.0, QpRow::Tier::Hard)};
  const QpResult r = solveRelaxed(Eigen::Vector3d(1, 0, 0), rows);
  ASSERT_EQ(r.status, QpStatus::Relaxed);
  EXPECT_EQ(r.relaxed_tier, QpRow::Tier::Firm);
  EXPECT_NEAR(r.relaxation, 0.5, 1e-6);
  EXPECT_NEAR(r.v.x(), 0.0, 1e-6);
}

TEST(SmallQp, BadRowIsRejectedByIndex) {
  try {
    solveProjectionQp(Eigen::Vector3d::Zero(), {row(1, 0, 0, 0), row(0, 0, 0, 1)});
    FAIL() << "a zero normal was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("QP row 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(solveProjectionQp(Eigen::Vector3d::Zero(), {row(1, 0, 0, std::nan(""))}), std::invalid_argument);
  EXPECT_THROW(solveProjectionQp(Eigen::Vector3d(std::nan(""), 0, 0), {}), std::invalid_argument);
}

// Goldfarb-Idnani against the exhaustive enumeration on random problems, including rows that repeat.
TEST(SmallQp, AgreesWithEnumerationOnRandomProblems) {
  std::mt19937 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int feasible = 0, infeasible = 0;
  for (int k = 0; k < 1500; ++k) {
    const int m = 1 + static_cast<int>(u(rng) * 20);
    const Eigen::Vector3d x0(g(rng), g(rng), g(rng));
    std::vector<QpRow> rows;
    for (int i = 0; i < m; ++i) {
      Eigen::Vector3d a(g(rng), g(rng), g(rng));
      a.normalize();
      const double b = a.dot(x0) + (u(rng) < 0.15 ? 0.5 : -2.0 * u(rng));
      rows.push_back(row(a.x(), a.y(), a.z(), b));
      if (u(rng) < 0.1) rows.push_back(rows.back());
    }
    const Eigen::Vector3d v_des(4 * g(rng), 4 * g(rng), 4 * g(rng));
    const QpResult gi = solveProjectionQp(v_des, rows);
    const QpResult en = solveProjectionQpByEnumeration(v_des, rows);
    ASSERT_EQ(gi.status, en.status) << "problem " << k;
    if (gi.status == QpStatus::Optimal) {
      ++feasible;
      EXPECT_LT((gi.v - en.v).norm(), 1e-7) << "problem " << k;
    } else {
      ++infeasible;
    }
  }
  EXPECT_GT(feasible, 300);
  EXPECT_GT(infeasible, 100);
}

}  // namespace
}  // namespace pf_tracker
