#include "pf_tracker/core/safety/small_qp.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinNormal = 1e-9;
// A new row whose component orthogonal to the active normals is shorter than this (unit rows: the
// sine of its angle to their span) counts as linearly dependent on them: Goldfarb-Idnani then takes a
// dual step instead of a primal step of size ~1/|z|^2.
constexpr double kDependentSq = 1e-14;
constexpr double kPositiveDual = 1e-12;

struct UnitRows {
  std::vector<Eigen::Vector3d> a;
  std::vector<double> b;
};

UnitRows normalised(const std::vector<QpRow>& rows) {
  UnitRows out;
  out.a.reserve(rows.size());
  out.b.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const QpRow& r = rows[i];
    const double norm = r.normal.norm();
    if (!r.normal.allFinite() || !std::isfinite(r.offset) || !(norm > kMinNormal)) {
      std::ostringstream msg;
      msg << "QP row " << i << " must have a finite non-zero normal and a finite offset, got normal ("
          << r.normal.x() << ", " << r.normal.y() << ", " << r.normal.z() << ") offset " << r.offset;
      throw std::invalid_argument(msg.str());
    }
    out.a.push_back(r.normal / norm);
    out.b.push_back(r.offset / norm);
  }
  return out;
}

bool feasibleAt(const UnitRows& rows, const Eigen::Vector3d& v) {
  for (std::size_t i = 0; i < rows.a.size(); ++i) {
    if (rows.a[i].dot(v) < rows.b[i] - kQpTolerance) return false;
  }
  return true;
}

QpResult enumerate(const Eigen::Vector3d& v_des, const UnitRows& rows) {
  QpResult best;
  best.status = QpStatus::Infeasible;
  best.v = v_des;
  best.used_enumeration = true;
  double best_cost = kInf;
  const int m = static_cast<int>(rows.a.size());
  auto consider = [&](const int* idx, int s) {
    Eigen::Vector3d v = v_des;
    double lambda[3] = {0.0, 0.0, 0.0};
    if (s > 0) {
      Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3> N(3, s);
      Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> rhs(s);
      for (int j = 0; j < s; ++j) {
        N.col(j) = rows.a[idx[j]];
        rhs(j) = rows.b[idx[j]] - rows.a[idx[j]].dot(v_des);
      }
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> G = N.transpose() * N;
      Eigen::FullPivLU<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>> lu(G);
      lu.setThreshold(1e-10);
      if (lu.rank() < s) return;  // linearly dependent subset: another subset covers its vertex
      const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> lam = lu.solve(rhs);
      for (int j = 0; j < s; ++j) {
        if (lam(j) < -1e-10) return;  // a >= row pulling inward: not a KKT point
        lambda[j] = std::max(0.0, lam(j));
      }
      v = v_des + N * lam;
    }
    if (!feasibleAt(rows, v)) return;
    const double cost = (v - v_des).squaredNorm();
    if (cost < best_cost) {
      best_cost = cost;
      best.status = QpStatus::Optimal;
      best.v = v;
      best.active_count = s;
      for (int j = 0; j < 3; ++j) {
        best.active[j] = j < s ? idx[j] : -1;
        best.multiplier[j] = j < s ? 2.0 * lambda[j] : 0.0;  // gradient of ||v - v_des||^2 is 2(v - v_des)
      }
    }
  };
  int idx[3] = {0, 0, 0};
  consider(idx, 0);
  for (idx[0] = 0; idx[0] < m; ++idx[0]) {
    consider(idx, 1);
    for (idx[1] = idx[0] + 1; idx[1] < m; ++idx[1]) {
      consider(idx, 2);
      for (idx[2] = idx[1] + 1; idx[2] < m; ++idx[2]) consider(idx, 3);
    }
  }
  return best;
}

/// Goldfarb-Idnani's proof of infeasibility: when row p depends on the active rows with no multiplier
/// that can shrink (a_p = sum r_j a_j, every r_j <= 0), y = (1 for p, -r_j for the active) >= 0 gives
/// sum y_i a_i = 0 and sum y_i b_i > 0 (Farkas): no v satisfies those <= 4 rows.
struct FarkasCertificate {
  bool valid = false;
  int count = 0;
  std::array<int, 4> row{{-1, -1, -1, -1}};
  std::array<double, 4> y{{0.0, 0.0, 0.0, 0.0}};
};

// Goldfarb-Idnani with H = I (J = I, so the "QR of J^T N" is N's own Gram matrix, at most 3 x 3).
QpResult goldfarbIdnani(const Eigen::Vector3d& v_des, const UnitRows& rows, bool enumerate_on_cap = true,
                        FarkasCertificate* certificate = nullptr) {
  if (certificate) *certificate = FarkasCertificate();
  QpResult res;
  res.v = v_des;
  const int m = static_cast<int>(rows.a.size());
  const int max_iterations = 10 * m + 30;
  int act[3] = {-1, -1, -1};
  double u[3] = {0.0, 0.0, 0.0};  // multipliers of ||v - v_des||^2 / 2, i.e. (v - v_des) = sum u_j a_j
  int q = 0;
  Eigen::Vector3d& x = res.v;
  auto drop = [&](int k) {
    for (int j = k; j + 1 < q; ++j) {
      act[j] = act[j + 1];
      u[j] = u[j + 1];
    }
    --q;
  };
  while (true) {
    // Step 1: the most violated inactive row.
    int p = -1;
    double worst = -kQpTolerance;
    for (int i = 0; i < m; ++i) {
      if ((q > 0 && act[0] == i) || (q > 1 && act[1] == i) || (q > 2 && act[2] == i)) continue;
      const double s = rows.a[i].dot(x) - rows.b[i];
      if (s < worst) {
        worst = s;
        p = i;
      }
    }
    if (p < 0) break;  // every row holds: optimal
    double u_p = 0.0;
    const Eigen::Vector3d& n = rows.a[p];
    while (true) {
      if (++res.iterations > max_iterations) {
        if (!enumerate_on_cap) {  // a bisection probe: "infeasible" only makes t* a hair larger (conservative)
          res.status = QpStatus::Infeasible;
          res.used_enumeration = false;
          return res;
        }
        QpResult e = enumerate(v_des, rows);
        e.iterations = res.iterations;
        return e;
      }
      // Step 2(a): primal direction z (n projected off the active normals) and dual direction r.
      Eigen::Vector3d z = n;
      double r[3] = {0.0, 0.0, 0.0};
      if (q > 0) {
        Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3> N(3, q);
        for (int j = 0; j < q; ++j) N.col(j) = rows.a[act[j]];
        const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> G = N.transpose() * N;
        const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> rv = G.ldlt().solve(N.transpose() * n);
        for (int j = 0; j < q; ++j) r[j] = rv(j);
        z = n - N * rv;
      }
      // Step 2(b): the longest dual step that keeps every active multiplier >= 0 (t1), and the
      // primal step that makes row p hold with equality (t2).
      double t1 = kInf;
      int k = -1;
      for (int j = 0; j < q; ++j) {
        if (r[j] > kPositiveDual) {
          const double ratio = u[j] / r[j];
          if (ratio < t1) {
            t1 = ratio;
            k = j;
          }
        }
      }
      const double zz = z.squaredNorm();
      const double s_p = n.dot(x) - rows.b[p];
      // Three active rows span R^3: any z left is rounding, never a primal direction.
      const double t2 = (q < 3 && zz > kDependentSq) ? -s_p / zz : kInf;
      if (t1 == kInf && t2 == kInf) {
        if (certificate) {
          certificate->valid = true;
          certificate->count = q + 1;
          for (int j = 0; j < q; ++j) {
            certificate->row[j] = act[j];
            certificate->y[j] = std::max(0.0, -r[j]);
          }
          certificate->row[q] = p;
          certificate->y[q] = 1.0;
        }
        res.status = QpStatus::Infeasible;
        res.active_count = q;
        for (int j = 0; j < 3; ++j) {
          res.active[j] = j < q ? act[j] : -1;
          res.multiplier[j] = j < q ? 2.0 * u[j] : 0.0;
        }
        return res;
      }
      if (t2 == kInf) {  // dependent row: pure dual step, then drop the blocking active row
        for (int j = 0; j < q; ++j) u[j] -= t1 * r[j];
        u_p += t1;
        drop(k);
        continue;
      }
      const double t = std::min(t1, t2);
      x += t * z;
      for (int j = 0; j < q; ++j) u[j] -= t * r[j];
      u_p += t;
      if (t2 <= t1) {  // full step: p joins the active set
        act[q] = p;
        u[q] = u_p;
        ++q;
        break;
      }
      drop(k);  // partial step: an active row left the set; try p again
    }
  }
  res.status = QpStatus::Optimal;
  res.active_count = q;
  for (int j = 0; j < 3; ++j) {
    res.active[j] = j < q ? act[j] : -1;
    res.multiplier[j] = j < q ? 2.0 * std::max(0.0, u[j]) : 0.0;
  }
  return res;
}

bool isRelaxed(QpRow::Tier tier, QpRow::Tier level) {
  return tier != QpRow::Tier::Hard && static_cast<int>(tier) >= static_cast<int>(level);
}

}  // namespace

QpResult solveProjectionQp(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows) {
  if (!v_des.allFinite()) throw std::invalid_argument("QP v_des must be finite");
  return goldfarbIdnani(v_des, normalised(rows));
}

QpResult solveProjectionQpByEnumeration(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows) {
  if (!v_des.allFinite()) throw std::invalid_argument("QP v_des must be finite");
  return enumerate(v_des, normalised(rows));
}

QpResult solveRelaxed(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows) {
  if (!v_des.allFinite()) throw std::invalid_argument("QP v_des must be finite");
  const UnitRows unit = normalised(rows);
  FarkasCertificate cert;  // of the unshifted rows: the relaxation's first cut
  QpResult full = goldfarbIdnani(v_des, unit, /*enumerate_on_cap=*/true, &cert);
  if (full.status == QpStatus::Optimal) return full;

  // Which rows stay fixed: first everything but Soft, then everything but Soft and Body, then Hard only.
  auto subset = [&](QpRow::Tier relax) {
    UnitRows fixed;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!isRelaxed(rows[i].tier, relax)) {
        fixed.a.push_back(unit.a[i]);
        fixed.b.push_back(unit.b[i]);
      }
    }
    return fixed;
  };
  QpRow::Tier relax = QpRow::Tier::Soft;
  QpResult anchor;
  anchor.status = QpStatus::Infeasible;
  for (QpRow::Tier level : {QpRow::Tier::Soft, QpRow::Tier::Body, QpRow::Tier::Firm}) {
    relax = level;
    anchor = goldfarbIdnani(v_des, subset(level));
    if (anchor.status == QpStatus::Optimal) break;
  }
  if (anchor.status != QpStatus::Optimal) return anchor;  // the Hard rows contradict each other: a caller's bug
  // At the anchor (feasible for the fixed rows) a shift of the relaxed rows by t_hi makes all hold.
  double t_hi = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (isRelaxed(rows[i].tier, relax)) t_hi = std::max(t_hi, unit.b[i] - unit.a[i].dot(anchor.v));
  }
  t_hi += kQpTolerance;
  UnitRows shifted = unit;
  auto shift = [&](double t) {
    for (std::size_t i = 0; i < rows.size(); ++i) shifted.b[i] = unit.b[i] - (isRelaxed(rows[i].tier, relax) ? t : 0.0);
  };
  // t* = min t such that the relaxed rows shifted by t and the fixed rows have a common point (a linear
  // program in (v, t)), by Farkas cuts: an infeasible probe at t proves its <= 4 certificate rows
  // contradict each other, and sum y_i (b_i - t [i relaxed]) <= 0 must hold for a feasible shift, so
  // t* >= sum y_i b_i / sum_{relaxed} y_i. Probing at that bound either is feasible (then it is t*,
  // exactly: a lower bound that is feasible) or yields a certificate of a strictly larger bound; the
  // certificates are finitely many subsets, so this ends (typically after 1-3 probes). A cut that
  // moves t by less than kRelaxationTolerance is rounded up to it, so the result stays within that of
  // t*, as the bisection's did. Should a probe give no certificate (the iteration cap), bisection on
  // the bracket that is left decides (it has not happened in the random tests).
  double t_lo = 0.0;
  double t = 0.0;
  QpResult probe;
  bool exact = false;
  int probes = 0;
  const int max_cuts = 4 * static_cast<int>(rows.size()) + 8;
  for (int cut = 0; cut < max_cuts; ++cut) {
    if (cut > 0) {  // t = 0 is the unshifted problem solved above
      shift(t);
      ++probes;
      probe = goldfarbIdnani(v_des, shifted, /*enumerate_on_cap=*/false, &cert);
      if (probe.status == QpStatus::Optimal) {
        t_hi = t;
        exact = true;
        break;
      }
    }
    t_lo = t;
    if (!cert.valid) break;
    double num = 0.0, den = 0.0;
    for (int j = 0; j < cert.count; ++j) {
      const int i = cert.row[j];
      num += cert.y[j] * unit.b[i];
      if (isRelaxed(rows[i].tier, relax)) den += cert.y[j];
    }
    if (!(den > 1e-12)) break;  // the fixed rows alone contradict each other: only rounding can say so
    const double bound = num / den;
    if (!(bound < t_hi)) break;  // t_hi is feasible: rounding, let the bracket decide
    t = std::max(bound, t + kRelaxationTolerance);
  }
  if (!exact) {
    while (t_hi - t_lo > kRelaxationTolerance) {
      const double mid = 0.5 * (t_lo + t_hi);
      shift(mid);
      ++probes;
      if (goldfarbIdnani(v_des, shifted, /*enumerate_on_cap=*/false).status == QpStatus::Optimal) {
        t_hi = mid;
      } else {
        t_lo = mid;
      }
    }
  }
  QpResult out = probe;
  if (!exact) {
    shift(t_hi);
    out = goldfarbIdnani(v_des, shifted);
  }
  if (out.status != QpStatus::Optimal) out.v = anchor.v;  // rounding at the bracket's end: a feasible point
  out.status = QpStatus::Relaxed;
  out.relaxation = t_hi;
  out.relaxation_probes = probes;
  out.relaxation_bisected = !exact;
  out.relaxed_tier = relax;
  return out;
}

}  // namespace pf_tracker
