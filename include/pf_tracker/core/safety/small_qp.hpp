// An exact solver for the safety filter's quadratic program (SAFETY.md section 3):
//
//     minimise ||v - v_des||^2   subject to   a_i . v >= b_i   (i = 1..m),   v in R^3
//
// i.e. the Euclidean projection of v_des onto a polyhedron given by tens of half-spaces. Pure C++ +
// Eigen, no ROS, no allocation beyond the row vector the caller passes.
//
// Method: Goldfarb-Idnani's dual active-set algorithm specialised to H = I (Math. Programming 27, 1983).
// It starts from the unconstrained minimum v_des, needs no feasible start, adds the most violated row
// each outer step and keeps the active normals linearly independent, so at most 3 are active in 3-D.
// Degenerate problems are handled as the algorithm prescribes: a row that depends linearly on the
// active ones (parallel or duplicate rows, more than 3 rows through one vertex) takes a pure dual step
// that drops an active row; when no active row can be dropped the problem is infeasible. Should the
// iteration cap ever be hit (it has not been in the random tests), the exact enumeration below decides.
//
// Infeasible problems (a body faster than the drone can flee) are relaxed by tier (solveRelaxed):
// rows of tier Hard are never relaxed (the speed polygon: v = 0 always satisfies it), rows of tier
// Firm (map, geofence) only when the Firm and Hard rows alone are infeasible; before that, Soft rows
// (other drones) alone, then Soft and Body rows (people, moving bodies). The relaxation minimises the largest violation t >= 0 of the relaxed
// rows (a linear program in (v, t), solved exactly by Farkas cuts from the same solver's
// infeasibility certificates, see solveRelaxed), then returns the exact projection of v_des onto
// {a_i . v >= b_i - t*} so the command is unique and continuous.
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

namespace pf_tracker {

/// One half-space a . v >= b of the QP. The normal must be non-zero; the solver normalises rows.
struct QpRow {
  /// Relaxation order, last first: Soft, then Soft + Body, then everything but Hard.
  enum class Tier {
    Hard,  ///< never relaxed (speed polygon)
    Firm,  ///< relaxed only when the Firm and Hard rows alone are infeasible (map, geofence)
    Body,  ///< relaxed after Soft (people and moving bodies: they do not cooperate)
    Soft,  ///< relaxed first (other drones: both sides steer)
  };
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  ///< a (any length > 1e-9)
  double offset = 0.0;                                ///< b [same unit as v]
  Tier tier = Tier::Soft;
};

enum class QpStatus {
  Optimal,     ///< every row holds (within tolerance)
  Relaxed,     ///< infeasible: rows were relaxed by `relaxation` (solveRelaxed only)
  Infeasible,  ///< no v satisfies the rows (solve only)
};

struct QpResult {
  QpStatus status = QpStatus::Optimal;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< the minimiser (for Infeasible: the last iterate)
  /// Indices of the active rows at the solution (at most 3) and their multipliers (>= 0).
  std::array<int, 3> active{{-1, -1, -1}};
  std::array<double, 3> multiplier{{0.0, 0.0, 0.0}};
  int active_count = 0;
  int iterations = 0;            ///< Goldfarb-Idnani steps (primal + dual)
  bool used_enumeration = false;  ///< the iteration cap was hit and the enumeration decided
  double relaxation = 0.0;        ///< t* of solveRelaxed (0 when Optimal) [same unit as b]
  int relaxation_probes = 0;        ///< solveRelaxed: QP solves after the first to find t* (Farkas cuts)
  bool relaxation_bisected = false;  ///< a probe gave no certificate and bisection finished t*
  /// The lowest tier relaxed: every row of this tier and above (in relaxation order) was relaxed.
  QpRow::Tier relaxed_tier = QpRow::Tier::Soft;
};

/// Primal feasibility tolerance on unit rows: a row holds when a . v >= b - kQpTolerance.
constexpr double kQpTolerance = 1e-9;

/// Goldfarb-Idnani on the rows. Throws std::invalid_argument naming the row for a non-finite value or
/// a normal shorter than 1e-9.
QpResult solveProjectionQp(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows);

/// The same problem by exhaustive KKT enumeration over every subset of at most 3 linearly independent
/// rows (exact in 3-D by Caratheodory). O(m^4): a fallback and a reference, not the control path.
QpResult solveProjectionQpByEnumeration(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows);

/// solveProjectionQp, and when infeasible the tiered relaxation described at the top of this file.
/// t* by Farkas cuts: each infeasible probe's certificate (<= 4 rows, sum y_i a_i = 0) bounds t* from
/// below by sum y_i b_i / sum_relaxed y_i; the next probe is at that bound, and the first feasible
/// bound is t* (typically 1-3 probes; a cut shorter than kRelaxationTolerance is rounded up to it).
/// Only if a probe hits the iteration cap (no certificate) does bisection finish the bracket (a probe
/// at the cap counts as infeasible, which only moves t* up). The returned v is the exact projection
/// at t*.
QpResult solveRelaxed(const Eigen::Vector3d& v_des, const std::vector<QpRow>& rows);

constexpr double kRelaxationTolerance = 1e-9;  ///< [unit of b]

}  // namespace pf_tracker
