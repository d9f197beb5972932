#!/usr/bin/env python3
"""Independent reference solutions for the safety filter's QP (test/unit/safety/test_qp_oracle.cpp).

Writes random problems  min ||v - v_des||^2  s.t.  a_i . v >= b_i  (3 unknowns, 3-40 rows, with
duplicate, parallel, opposite rows and vertices where more than 3 rows meet) and the answers of
solvers that share no code with ours (SAFETY.md section 3, "oracle for the tests"):
  - the feasibility verdict and, for infeasible problems, the tiered relaxation t* from scipy's
    linprog (HiGHS): max slack s with a_i . v - b_i >= s; min t with the relaxed rows shifted by t;
  - the minimiser by brute-force KKT enumeration over every subset of <= 3 linearly independent rows
    (numpy; exact in 3-D), at t* for the relaxed problems.
Cases whose slack lies within 1e-7 of zero are marked borderline (their verdict is not compared).

Output, one problem per line, whitespace separated:
  id m vx vy vz  (ax ay az b tier)*m  verdict  ox oy oz  t_star relax_tier
verdict: F feasible, I infeasible, B borderline; tier: 0 Hard, 1 Firm, 2 Soft; relax_tier 2 = Soft
rows relaxed, 1 = Firm and Soft rows relaxed, -1 = not relaxed.
"""
import argparse
import itertools
import multiprocessing
import os
import sys

import numpy as np
from scipy.optimize import linprog

HARD, FIRM, SOFT = 0, 1, 2
BORDER = 1e-7


def unit(v):
    return v / np.linalg.norm(v)


def random_problem(rng):
    kind = rng.integers(0, 6)
    m = int(rng.integers(3, 30))
    x0 = rng.normal(0.0, 1.0, 3)
    rows = []
    for _ in range(m):
        a = unit(rng.normal(size=3))
        b = a @ x0 - rng.uniform(0.0, 2.0)
        rows.append([a, b, int(rng.choice([FIRM, SOFT]))])
    if kind == 1:  # some rows pushed past x0: often infeasible
        for r in rows[: int(rng.integers(1, 6))]:
            r[1] = r[0] @ x0 + rng.uniform(0.1, 1.5)
    if kind == 2:  # a vertex where 4-6 rows meet (degenerate)
        vertex = rng.normal(0.0, 1.0, 3)
        for _ in range(int(rng.integers(4, 7))):
            a = unit(rng.normal(size=3))
            rows.append([a, float(a @ vertex), int(rng.choice([FIRM, SOFT]))])
    if kind == 3:  # duplicates and parallel rows
        for r in list(rows[: int(rng.integers(1, 4))]):
            rows.append([r[0].copy(), r[1], r[2]])
            rows.append([r[0] * rng.uniform(0.5, 3.0), r[1] * 1.0, r[2]])  # same half-space, other scale
            rows.append([r[0].copy(), r[1] - rng.uniform(0.0, 0.5), r[2]])  # parallel, looser
    if kind == 4:  # opposite rows: a slab, sometimes empty
        a = unit(rng.normal(size=3))
        lo = rng.uniform(-1.0, 1.0)
        rows.append([a, lo, SOFT])
        rows.append([-a, -(lo + rng.uniform(-0.5, 1.0)), FIRM])
    # the speed polygon (Hard), as the filter adds it
    vmax = 2.5
    for k in range(12):
        th = 2 * np.pi * k / 12
        rows.append([-np.array([np.cos(th), np.sin(th), 0.0]), -vmax, HARD])
    rows.append([np.array([0.0, 0.0, -1.0]), -0.7, HARD])
    rows.append([np.array([0.0, 0.0, 1.0]), -0.7, HARD])
    if kind == 5:  # a v_des far outside
        v_des = rng.uniform(-8.0, 8.0, 3)
    else:
        v_des = rng.uniform(-4.0, 4.0, 3)
    order = rng.permutation(len(rows))
    return v_des, [rows[i] for i in order]


def normalised(rows):
    A = np.array([r[0] / np.linalg.norm(r[0]) for r in rows])
    b = np.array([r[1] / np.linalg.norm(r[0]) for r in rows])
    return A, b


def max_slack(A, b):
    """max s s.t. A v - b >= s, s <= 1 (HiGHS)."""
    m = A.shape[0]
    c = np.array([0.0, 0.0, 0.0, -1.0])
    A_ub = np.hstack([-A, np.ones((m, 1))])
    res = linprog(c, A_ub=A_ub, b_ub=-b, bounds=[(None, None)] * 3 + [(None, 1.0)], method="highs")
    if res.status != 0:
        raise RuntimeError("linprog failed: " + res.message)
    return -res.fun


def min_relaxation(A, b, relaxed):
    """min t >= 0 s.t. A v >= b - t * relaxed."""
    m = A.shape[0]
    c = np.array([0.0, 0.0, 0.0, 1.0])
    A_ub = np.hstack([-A, -relaxed.reshape(m, 1).astype(float)])
    res = linprog(c, A_ub=A_ub, b_ub=-b, bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    if res.status != 0:
        return None
    return res.fun


def kkt_enumeration(v_des, A, b, tol=1e-8):
    """Every subset of <= 3 rows at once (batched numpy): equality-constrained projection, keep the KKT
    points (multipliers >= 0, every row holds), return the one nearest v_des."""
    m = A.shape[0]
    candidates = [v_des.reshape(1, 3)]
    for s in range(1, 4):
        idx = np.array(list(itertools.combinations(range(m), s)))
        if idx.size == 0:
            continue
        N = A[idx].transpose(0, 2, 1)  # (k, 3, s)
        G = np.einsum("kis,kit->kst", N, N)
        ok = np.abs(np.linalg.det(G)) > 1e-12
        N, G, idx = N[ok], G[ok], idx[ok]
        rhs = b[idx] - np.einsum("kis,i->ks", N, v_des)
        lam = np.linalg.solve(G, rhs[..., None])[..., 0]
        keep = np.all(lam >= -1e-10, axis=1)
        candidates.append(v_des + np.einsum("kis,ks->ki", N[keep], lam[keep]))
    V = np.vstack(candidates)
    feasible = np.all(V @ A.T - b >= -tol, axis=1)
    if not np.any(feasible):
        return None
    V = V[feasible]
    return V[np.argmin(np.sum((V - v_des) ** 2, axis=1))]


def solve(v_des, rows):
    A, b = normalised(rows)
    tiers = np.array([r[2] for r in rows])
    slack = max_slack(A, b)
    if abs(slack) < BORDER:
        return "B", np.zeros(3), 0.0, -1
    if slack > 0:
        v = kkt_enumeration(v_des, A, b)
        if v is None:
            raise RuntimeError("enumeration found no KKT point of a feasible problem")
        return "F", v, 0.0, -1
    # infeasible: relax Soft rows first, then Firm and Soft (Hard rows are always kept)
    for relax_tier, relaxed in ((SOFT, tiers == SOFT), (FIRM, tiers != HARD)):
        fixed = ~relaxed
        if max_slack(A[fixed], b[fixed]) < -BORDER:
            continue  # the fixed rows alone are infeasible: relax more
        t = min_relaxation(A, b, relaxed)
        if t is None:
            continue
        shifted = b - (t + 1e-9) * relaxed  # a hair past t*: the LP's vertex is then a point of the set
        v = kkt_enumeration(v_des, A, shifted, tol=1e-7)
        if v is None:
            raise RuntimeError("enumeration found no KKT point at t*")
        return "I", v, t, relax_tier
    raise RuntimeError("Hard rows infeasible (generator bug)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    # Drawn in order from one generator (the file depends only on the seed), solved on every core.
    problems = [random_problem(rng) for _ in range(args.count)]
    with multiprocessing.Pool(max(1, len(os.sched_getaffinity(0)))) as pool:
        answers = pool.starmap(solve, problems, chunksize=50)
    counts = {"F": 0, "I": 0, "B": 0}
    with open(args.out, "w") as f:
        for i, ((v_des, rows), (verdict, v, t, relax_tier)) in enumerate(zip(problems, answers)):
            counts[verdict] += 1
            fields = [str(i), str(len(rows))] + ["%.17g" % x for x in v_des]
            for a, bb, tier in rows:
                fields += ["%.17g" % x for x in a] + ["%.17g" % bb, str(tier)]
            fields += [verdict] + ["%.17g" % x for x in v] + ["%.17g" % t, str(relax_tier)]
            f.write(" ".join(fields) + "\n")
    print("qp_oracle: %d problems: %d feasible, %d infeasible, %d borderline"
          % (args.count, counts["F"], counts["I"], counts["B"]), file=sys.stderr)


if __name__ == "__main__":
    main()
