#!/usr/bin/env python3
"""`make sweep`: the paper's experiments 1-4 on a plant that is not the controller's model.

    sweep.py [--report DIR] [--jobs N] [--no-full-stack] [--core-only-grid small]

Core closed loop (pf_sweep_core: identified-model dynamics with the mismatch, the potential field and
the command mapping, no ROS) for the whole grid, both mappings:
    drag and thrust gain x0.7 / x1.0 / x1.3, tilt lag 0.1 / 0.2 / 0.3 s, command latency 0.05 / 0.1 /
    0.15 / 0.2 / 0.25 s with uniform jitter of +-25 % (each grid point its own seed), flat-trim bias
    0 / 1 / 2 deg (roll and pitch), wind gusts 0 / 0.5 m/s^2; plus the matched plant (identified model, 0.1 s latency without jitter),
then the full stack (emulator with the same plant through full_stack.launch's `plant`, mocap_sim,
real UDP) for a handful of corners (FULL_STACK_CORNERS), through the experiments' rostests.
Writes DIR/sweep.json (one record per run: layer, experiment, mapping, parameters, settle,
overshoot, obstacle distance, tracking RMS, yaw RMS, reached), DIR/sweep.md (tables) and
DIR/sweep.png (each metric against each parameter). Prints progress and ends with the table.
"""
import argparse
import functools
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

NOMINAL = {"drag_scale": 1.0, "gain_scale": 1.0, "tilt_lag_s": 0.1, "latency_s": 0.1, "trim_deg": 0.0, "gust_mps2": 0.0}
GRID = {
    "drag_scale": [0.7, 1.0, 1.3],
    "gain_scale": [0.7, 1.0, 1.3],
    "tilt_lag_s": [0.1, 0.2, 0.3],
    "latency_s": [0.05, 0.1, 0.15, 0.2, 0.25],
    "trim_deg": [0.0, 1.0, 2.0],
    "gust_mps2": [0.0, 0.5],
}
PARAMS = list(GRID)
JITTER_FRACTION = 0.25  # uniform +-25 % of the latency
# model = identification flight + identification + trim estimate + ring restoring + latency-aware heading + the
# tilt limit raised from the identified model after the flight (auto_tilt_limit; the defaults, the heading one turned on);
# model_fixed = today's fixed constants without any of it; paper = the paper's law; paper_trim = the
# paper's law with the trim estimate and the ring term (issue 12).
MAPPINGS = ["model", "model_fixed", "paper", "paper_trim"]
# model_fixed_tilt = `model` with auto_tilt_limit off: the tilt limit stays 0.21 rad whatever the airframe
# (the goal domain only, the same seeds as `model`).
TILT_VARIANT = "model_fixed_tilt"
EXPERIMENTS = [1, 2, 3, 4]
# Experiment 5: experiment 1's scene for 36 s, the drift along the standoff ring over the last 30 s,
# on a smaller grid (no gusts, tilt lag <= 0.2 s).
RING_GRID = {"drag_scale": [0.7, 1.0, 1.3], "gain_scale": [0.7, 1.0, 1.3], "tilt_lag_s": [0.1, 0.2],
             "latency_s": [0.05, 0.1, 0.15, 0.2, 0.25], "trim_deg": [0.0, 1.0, 2.0], "gust_mps2": [0.0]}
# The issue-12 goal domain: drag and gain +-30 %, tilt lag <= 0.2 s, latency 0.05-0.2 s with jitter,
# trim <= 2 deg (no gusts: a gust moves a static drone out of the 5 cm band whatever the mapping).
def in_goal_domain(r):
    return r["tilt_lag_s"] <= 0.2 + 1e-9 and r["latency_s"] <= 0.2 + 1e-9 and r["gust_mps2"] == 0.0
# Each grid point gets its own seed (SEED + its index in the grid, the same for every mapping and
# experiment): the jitter, mocap noise and gust realisations differ from point to point, so that a
# goal met "in every run" is not one lucky draw of the link.
SEED = 7
EXP_NAMES = {1: "exp1_static", 2: "exp2_obstacle", 3: "exp3_person", 4: "exp4_rectangle"}
EXP_TESTS = {1: "experiment_1_static.test", 2: "experiment_2_obstacle.test", 3: "experiment_3_person.test",
             4: "experiment_4_rectangle.test"}

# The full-stack corners (both mappings fly at once in each run). The first is the example
# (drag -30 %); the second stacks every mismatch at its worst.
FULL_STACK_CORNERS = [
    ("drag-30", {"drag_scale": 0.7}, [1, 3]),
    ("worst", {"drag_scale": 0.7, "gain_scale": 0.7, "tilt_lag_s": 0.3, "latency_s": 0.25, "trim_deg": 2.0,
               "gust_mps2": 0.5}, [1, 3]),
]

# The goals (issue 11) of the model mapping, for the "meets" columns.
GOALS = {
    1: [("settling_time_s", "<=", 3.2), ("overshoot_m", "<=", 0.05)],
    2: [("min_obstacle_distance_m", ">=", 1.0), ("reached", "==", True)],
    3: [("tracking_rms_m", "<=", 0.15), ("yaw_rms_deg", "<=", 10.0)],
    4: [("tracking_rms_m", "<=", 0.15)],
    5: [("ring_drift_m", "<=", 0.1)],
}


def meets(rec):
    for key, op, bound in GOALS[rec["experiment"]]:
        v = rec.get(key)
        if v is None:
            return False
        if key == "settling_time_s" and v < 0:
            return False
        if op == "<=" and not v <= bound or op == ">=" and not v >= bound or op == "==" and v != bound:
            return False
    return True


# Experiment 1's travel (drone 4.2 m from the target, standoff 1 m) and the airframe's tilt limit
# (control:euler_angle_max 0.21 rad): what the physics allows, whatever the controller.
EXP1_TRAVEL_M = 3.2
EXP1_BAND_M = 0.05
EULER_ANGLE_MAX_RAD = 0.21
NOMINAL_DRAG_PER_S = 0.58
NOMINAL_THRUST_SPEED_MPS = 17.8


@functools.lru_cache(maxsize=None)
def exp1_min_settle_s(drag_scale, gain_scale, tilt_lag_s, latency_s, euler_angle_max_rad=EULER_ANGLE_MAX_RAD, dt=0.001):
    """A lower bound on experiment 1's settling time on this plant: full tilt toward the target, then
    full tilt back, switched so that the drone stops exactly at the band's far edge (bang-bang, the
    time-optimal control under the tilt limit), after the command latency and through the tilt lag;
    the time it first enters the band. dv/dt = c1 (c2 f - v), df/dt = (u - f) / tau (DESIGN.md 5)."""
    c1 = NOMINAL_DRAG_PER_S * drag_scale
    c2 = NOMINAL_THRUST_SPEED_MPS * gain_scale
    full = math.sin(euler_angle_max_rad)
    lag = 1.0 - math.exp(-dt / tilt_lag_s)

    def fly(switch_s):
        x = v = f = t = 0.0
        entered = None
        while t < 30.0:
            u = 0.0 if t < latency_s else (full if t - latency_s < switch_s else -full)
            f += (u - f) * lag
            v += dt * c1 * (c2 * f - v)
            x += dt * v
            t += dt
            if entered is None and x >= EXP1_TRAVEL_M - EXP1_BAND_M:
                entered = t
            if t > latency_s + switch_s and v <= 0.0:
                break
        return x, entered

    lo, hi = 0.0, 10.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if fly(mid)[0] < EXP1_TRAVEL_M + EXP1_BAND_M:
            lo = mid
        else:
            hi = mid
    entered = fly(lo)[1]
    return entered if entered is not None else float("inf")


def exp1_bound_table(lines, core):
    """Experiment 1 against physics: the runs whose bang-bang bound alone exceeds the 3.2 s goal, and
    the goal among the others (jitter can only shorten a latency by 25 %: the bound uses 0.75 x it)."""
    bound = GOALS[1][0][2]
    lines += ["## Experiment 1 against physics (`model`, core closed loop, goal domain)", "",
              "Bound = the time-optimal (full tilt, then full tilt back) entry into the 5 cm band on the run's",
              "true plant, after 0.75 x its latency (the shortest the +-25 %% jitter allows) and through its tilt lag."
              " A run whose bound exceeds %.1f s cannot meet the goal under any controller." % bound, "",
              "| mapping | runs | bound > %.1f s (cannot) | reachable | goal met among reachable | achieved / bound, median (matched plant) |" % bound,
              "|---|---|---|---|---|---|"]
    for mapping in ("model", "model_fixed", TILT_VARIANT):
        rs = [r for r in core if r["mapping"] == mapping and r["experiment"] == 1 and not r["matched"] and in_goal_domain(r)]
        if not rs:
            continue
        # (each run on the tilt limit it ended with: `model` may have raised it)
        b = {r["id"]: exp1_min_settle_s(r["drag_scale"], r["gain_scale"], r["tilt_lag_s"], 0.75 * r["latency_s"],
                                        r.get("euler_angle_max_rad") or EULER_ANGLE_MAX_RAD) for r in rs}
        cannot = [r for r in rs if b[r["id"]] > bound]
        reach = [r for r in rs if b[r["id"]] <= bound]
        met = sum(meets(r) for r in reach)
        ratios = [r["settling_time_s"] / b[r["id"]] for r in rs if r["settling_time_s"] is not None and r["settling_time_s"] > 0]
        matched = [r for r in core if r["mapping"] == mapping and r["experiment"] == 1 and r["matched"]]
        m = ""
        if matched and matched[0]["settling_time_s"] is not None and matched[0]["settling_time_s"] > 0:
            m = " (%.2f)" % (matched[0]["settling_time_s"] / exp1_min_settle_s(1.0, 1.0, 0.1, 0.1))
        lines.append("| %s | %d | %d | %d | %d (%.0f %%) | %.2f%s |" % (
            mapping, len(rs), len(cannot), len(reach), met, 100.0 * met / max(1, len(reach)),
            pct(ratios, 0.5) if ratios else float("nan"), m))
    lines.append("")


def core_runs(small=False):
    grid = {k: ([NOMINAL[k]] + [v for v in vals if v != NOMINAL[k]][-1:] if small else vals) for k, vals in GRID.items()}
    runs = []
    for exp in EXPERIMENTS:
        for mapping in MAPPINGS:
            for k, values in enumerate(itertools.product(*(grid[p] for p in PARAMS))):
                runs.append(dict(zip(PARAMS, values), experiment=exp, mapping=mapping, seed=SEED + k))
    ring = {k: ([NOMINAL[k]] + [v for v in vals if v != NOMINAL[k]][-1:] if small else vals) for k, vals in RING_GRID.items()}
    for mapping in MAPPINGS:
        for k, values in enumerate(itertools.product(*(ring[p] for p in PARAMS))):
            runs.append(dict(zip(PARAMS, values), experiment=5, mapping=mapping, seed=SEED + k))
    # The raised tilt limit, on the goal domain (the same seeds as `model` at the same points).
    for exp in EXPERIMENTS:
        for k, values in enumerate(itertools.product(*(grid[p] for p in PARAMS))):
            r = dict(zip(PARAMS, values), experiment=exp, mapping=TILT_VARIANT, seed=SEED + k)
            if in_goal_domain(r):
                runs.append(r)
    for k, values in enumerate(itertools.product(*(ring[p] for p in PARAMS))):
        r = dict(zip(PARAMS, values), experiment=5, mapping=TILT_VARIANT, seed=SEED + k)
        if in_goal_domain(r):
            runs.append(r)
    # The matched plant: exactly the model the `model` mapping inverts, over a link without jitter.
    for exp in EXPERIMENTS + [5]:
        for mapping in MAPPINGS:
            runs.append(dict(NOMINAL, experiment=exp, mapping=mapping, jitter_fraction=0.0, matched=True))
    for i, r in enumerate(runs):
        r["id"] = i
        r.setdefault("jitter_fraction", JITTER_FRACTION)
        r.setdefault("matched", False)
        r.setdefault("seed", SEED)
    return runs


def run_line(r):
    return "%d %d %s %g %g %g %g %g %g %g %d\n" % (
        r["id"], r["experiment"], r["mapping"], r["drag_scale"], r["gain_scale"], r["tilt_lag_s"], r["latency_s"],
        r["jitter_fraction"] * r["latency_s"], r["trim_deg"], r["gust_mps2"], r["seed"])


class Progress:
    def __init__(self, total, what):
        self.total, self.what, self.done, self.t0 = total, what, 0, time.time()
        self.lock = threading.Lock()
        self.last = 0.0

    def step(self, n=1, force=False):
        with self.lock:
            self.done += n
            now = time.time()
            if force or now - self.last > 2.0 or self.done == self.total:
                self.last = now
                el = now - self.t0
                left = el / self.done * (self.total - self.done) if self.done else float("nan")
                print("  %s: %d of %d runs done, %.0f s elapsed, ~%.0f s left" % (self.what, self.done, self.total, el, left),
                      flush=True)


def run_core(binary, runs, jobs):
    """Splits the runs over `jobs` pf_sweep_core processes; returns the records."""
    prog = Progress(len(runs), "core closed loop")
    records, errors = [], []
    lock = threading.Lock()
    chunks = [runs[i::jobs] for i in range(jobs)]
    by_id = {r["id"]: r for r in runs}

    def worker(chunk):
        p = subprocess.Popen([binary, os.path.join(ROOT, "config", "scenarios")], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        feeder = threading.Thread(target=lambda: (p.stdin.write("".join(run_line(r) for r in chunk)), p.stdin.close()))
        feeder.start()
        for line in p.stdout:
            rec = json.loads(line)
            rec["matched"] = by_id[rec["id"]]["matched"]
            with lock:
                records.append(rec)
            prog.step()
        feeder.join()
        if p.wait() != 0:
            errors.append(p.stderr.read())

    threads = [threading.Thread(target=worker, args=(c,)) for c in chunks if c]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise RuntimeError("pf_sweep_core failed:\n" + "\n".join(errors))
    records.sort(key=lambda r: r["id"])
    return records


def plant_dict(params):
    p = dict(NOMINAL, **params)
    return {"drag_per_s": round(0.58 * p["drag_scale"], 4), "thrust_speed_mps": round(17.8 * p["gain_scale"], 4),
            "tilt_time_constant_s": p["tilt_lag_s"], "command_latency_s": p["latency_s"],
            "latency_jitter_s": round(JITTER_FRACTION * p["latency_s"], 4), "jitter_distribution": "uniform",
            "trim_roll_deg": p["trim_deg"], "trim_pitch_deg": p["trim_deg"], "wind_gust_mps2": p["gust_mps2"]}


def plant_arg(params):
    return "{" + ", ".join("%s: %s" % (k, v) for k, v in plant_dict(params).items()) + "}"


def run_full_stack(report, ws):
    """Each corner's experiments through their rostests; returns records (one per drone = mapping)."""
    total = sum(len(exps) for _, _, exps in FULL_STACK_CORNERS)
    prog = Progress(total, "full stack")
    records = []
    for name, params, exps in FULL_STACK_CORNERS:
        for exp in exps:
            out = os.path.join(report, "sweep_full_stack", name)
            os.makedirs(out, exist_ok=True)
            cmd = ["/usr/bin/python3", os.path.join(HERE, "rostest_isolated.py"), "pf_tracker", EXP_TESTS[exp],
                   "report_dir:=" + out, "plant:=" + plant_arg(params)]
            log = os.path.join(out, EXP_NAMES[exp] + ".log")
            with open(log, "w") as f:
                rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
            path = os.path.join(out, EXP_NAMES[exp] + ".json")
            if not os.path.exists(path):
                print("  full stack %s exp %d: no result (rc %d, log %s)" % (name, exp, rc, log), flush=True)
                prog.step()
                continue
            with open(path) as f:
                result = json.load(f)
            for d in result.get("drones", []):
                rec = dict(NOMINAL, **params)
                rec.update({"layer": "full_stack", "corner": name, "experiment": exp, "mapping": d["mapping"],
                            "jitter_s": JITTER_FRACTION * rec["latency_s"], "seed": None, "rostest_passed": rc == 0})
                for key in ("settling_time_s", "overshoot_m", "closest_approach_m", "min_obstacle_distance_m", "reached",
                            "final_error_m", "tracking_rms_m", "tracking_max_m", "yaw_rms_deg", "target_path_m",
                            "estimate_position_rms_m", "estimate_velocity_rms_mps"):
                    rec[key] = d.get(key)
                records.append(rec)
            prog.step()
    return records


def fmt(v, f="%.3f"):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    return f % v


def cell(rec, exp):
    if rec is None:
        return "-"
    if exp == 1:
        s = rec["settling_time_s"]
        return "%s s / %s m" % ("never" if s is None or s < 0 else "%.2f" % s, fmt(rec["overshoot_m"]))
    if exp == 2:
        return "%s m%s" % (fmt(rec["min_obstacle_distance_m"], "%.2f"), "" if rec["reached"] else " NOT reached")
    if exp == 3:
        return "%s m / %s deg" % (fmt(rec["tracking_rms_m"]), fmt(rec["yaw_rms_deg"], "%.1f"))
    if exp == 5:
        return "%s m" % fmt(rec.get("ring_drift_m"))
    return "%s m" % fmt(rec["tracking_rms_m"])


EXP_HEAD = {1: "exp1 settle / overshoot", 2: "exp2 obstacle dist", 3: "exp3 RMS / yaw RMS", 4: "exp4 RMS",
            5: "ring drift 30 s"}


def find(records, mapping, exp, params, layer="core", matched=False):
    want = dict(NOMINAL, **params)
    for r in records:
        if r["layer"] == layer and r["mapping"] == mapping and r["experiment"] == exp and \
                r.get("matched", False) == matched and \
                all(abs(r[k] - want[k]) < 1e-9 for k in PARAMS):
            return r
    return None


ALL_EXPS = EXPERIMENTS + [5]


def worst_of(rs, e):
    key = GOALS[e][0][0]
    if GOALS[e][0][1] == "<=":
        return max(rs, key=lambda r: (r[key] if r[key] is not None and not (key == "settling_time_s" and r[key] < 0) else 1e9))
    return min(rs, key=lambda r: r[key] if r[key] is not None else -1e9)


def grid_table(lines, core, select, mappings=MAPPINGS):
    lines += ["| mapping | experiment | runs | goal met | worst |", "|---|---|---|---|---|"]
    for mapping in mappings:
        for e in ALL_EXPS:
            rs = [r for r in core if r["mapping"] == mapping and r["experiment"] == e and not r["matched"] and select(r)]
            if not rs:
                continue
            worst = worst_of(rs, e)
            n = sum(meets(r) for r in rs)
            lines.append("| %s | %d | %d | %d (%.0f %%) | %s at %s |" % (
                mapping, e, len(rs), n, 100.0 * n / len(rs), cell(worst, e),
                ", ".join("%s=%g" % (p, worst[p]) for p in PARAMS if worst[p] != NOMINAL[p]) or "nominal"))
    lines.append("")


def authority(r):
    return r["drag_scale"] * r["gain_scale"]


def tilt_table(lines, core):
    """The goal domain by airframe authority (c1 c2 over the nominal): `model_fixed_tilt` at the 0.21 rad
    tilt limit against `model`, which raises it after the identification flight (auto_tilt_limit)."""
    rs = [r for r in core if r["mapping"] in ("model", TILT_VARIANT) and not r["matched"] and in_goal_domain(r)]
    if not any(r["mapping"] == TILT_VARIANT for r in rs):
        return
    classes = sorted({round(authority(r), 2) for r in rs})
    lines += ["## A weak airframe: the tilt limit raised in flight (`model_fixed_tilt` vs `model`, core, goal domain)", "",
              "Authority = c1 c2 over the nominal airframe's (drag scale x gain scale). `model` raises the firmware's",
              "tilt limit after the identification flight to tiltLimitForNominalAuthority of the identified model",
              "(asin(sin(0.21) / authority), when that gives more than 7 % more full-tilt acceleration: from 0.21 rad, 0.015 rad), so full tilt accelerates like the",
              "nominal airframe at 0.21 rad; `model_fixed_tilt` flies the same runs (same seeds) at 0.21 rad. Walking",
              "speed and acceleration of the person (exp3): up to 1 m/s and 1 m/s^2.", "",
              "| authority | tilt limit flown by `model` [rad, min-max] | full-tilt accel. at 0.21 rad [m/s^2] | " +
              " | ".join("exp%d at 0.21 / raised" % e for e in ALL_EXPS) + " |",
              "|---|---|---|" + "---|" * len(ALL_EXPS)]
    for a in classes:
        cells = []
        for e in ALL_EXPS:
            f = [r for r in rs if r["mapping"] == TILT_VARIANT and r["experiment"] == e and round(authority(r), 2) == a]
            m = [r for r in rs if r["mapping"] == "model" and r["experiment"] == e and round(authority(r), 2) == a]
            cells.append("%d / %d of %d" % (sum(map(meets, f)), sum(map(meets, m)), len(m)))
        limits = [r.get("euler_angle_max_rad") for r in rs if r["mapping"] == "model" and round(authority(r), 2) == a
                  and r.get("euler_angle_max_rad") is not None]
        span = "%.3f-%.3f" % (min(limits), max(limits)) if limits else "-"
        accel = a * NOMINAL_DRAG_PER_S * NOMINAL_THRUST_SPEED_MPS * math.sin(EULER_ANGLE_MAX_RAD)
        lines.append("| %.2f | %s | %.2f | %s |" % (a, span, accel, " | ".join(cells)))
    lines.append("")


def pct(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * (len(values) - 1) + 0.5))] if values else float("nan")


def ident_table(lines, core):
    lines += ["## Identification against the plant's true constants (`model`, core closed loop)", "",
              "Error = |used / true - 1| at the end of the run (the constants the mapping flew with: identified",
              "once confident, else the nominal ones). Converged = within 10 % for both c1 and c2 from then to the end.",
              "", "| experiment | runs | identified at the end | within 10 % | c1 error median / max | c2 error median / max |"
              " c1 c2 error median / max | converged by (median / max) | latency chosen = true +-0.05 s |",
              "|---|---|---|---|---|---|---|---|---|"]
    for e in ALL_EXPS:
        for label, sel in (("all", lambda r: True), ("goal domain", in_goal_domain)):
            rs = [r for r in core if r["mapping"] == "model" and r["experiment"] == e and not r["matched"] and sel(r)]
            if not rs:
                continue
            e1 = [abs(r["used_drag_per_s"] / r["true_drag_per_s"] - 1) for r in rs]
            e2 = [abs(r["used_thrust_speed_mps"] / r["true_thrust_speed_mps"] - 1) for r in rs]
            conv = [r["within_10pct_from_s"] for r in rs if r["within_10pct_from_s"] is not None and r["within_10pct_from_s"] >= 0]
            ident = sum(1 for r in rs if r["identified_from_s"] is not None and r["identified_from_s"] >= 0
                        and r["used_latency_s"] is not None)
            lat = sum(1 for r in rs if r["used_latency_s"] is not None and abs(r["used_latency_s"] - r["latency_s"]) <= 0.05 + 1e-9)
            # The authority c1 c2 (what the approach profile and the inner loop's gain rest on).
            e12 = [abs(r["used_drag_per_s"] * r["used_thrust_speed_mps"] / (r["true_drag_per_s"] * r["true_thrust_speed_mps"]) - 1)
                   for r in rs]
            lines.append("| %d (%s) | %d | %d | %d (%.0f %%) | %.1f / %.1f %% | %.1f / %.1f %% | %.1f / %.1f %% | %.1f / %.1f s | %d |" % (
                e, label, len(rs), ident, len(conv), 100.0 * len(conv) / len(rs), 100 * pct(e1, 0.5), 100 * max(e1),
                100 * pct(e2, 0.5), 100 * max(e2), 100 * pct(e12, 0.5), 100 * max(e12), pct(conv, 0.5) if conv else float("nan"),
                max(conv) if conv else float("nan"), lat))
    lines.append("")
    # The identification flight before TRACK (pf_sweep_core: maneuver_s = its duration, null if it had
    # not ended by TRACK).
    rs = [r for r in core if r["mapping"] == "model" and not r["matched"] and in_goal_domain(r) and "maneuver_s" in r]
    if rs:
        flown = [r["maneuver_s"] for r in rs if r.get("maneuver_s") is not None]
        ok = sum(1 for r in rs if r.get("maneuver_identified"))
        lines += ["Identification flight before TRACK (`model`, goal domain, every experiment): %d runs, confident in %d"
                  " (%.0f %%), duration median %.1f s, max %.1f s." % (
                      len(rs), ok, 100.0 * ok / len(rs), pct(flown, 0.5) if flown else float("nan"),
                      max(flown) if flown else float("nan")), ""]


def markdown(records):
    core = [r for r in records if r["layer"] == "core"]
    lines = ["# Mismatch sweep (`make sweep`)", "",
             "Goals of the `model` mapping (issue 12): exp1 settle (5 cm band) <= 3.2 s and overshoot <= 0.05 m; exp2",
             "drone centre to obstacle surface >= 1.0 m and reached; exp3 tracking RMS <= 0.15 m and yaw RMS <= 10 deg;",
             "exp4 RMS <= 0.15 m; exp5 (exp1's scene for 36 s) drift along the standoff ring over the last 30 s <= 0.1 m.",
             "Goal domain: drag and gain +-30 %, tilt lag <= 0.2 s, latency 0.05-0.2 s of the grid with jitter, trim <= 2",
             "deg, no gusts. Latency jitter: uniform +-%d %% of the latency. Core = closed loop without ROS" % (JITTER_FRACTION * 100),
             "(field + mapping, no keep-out/geofence/safety filter); full stack = emulator, mocap_sim, UDP, ControllerCore.",
             "Mappings: `model` = the identification flight after takeoff, then identification + trim estimate + ring",
             "restoring + latency-aware heading (the defaults); `model_fixed` = the fixed constants without any of it;",
             "both with the field acting on the predicted state and the approach scaled by the authority in use",
             "(1 for the fixed constants); `paper`; `paper_trim` = the paper's law + trim estimate + ring term;",
             "`model` also raises the tilt limit after the identification flight on a weak airframe (auto_tilt_limit);",
             "`model_fixed_tilt` (goal domain only) = `model` with that off (the tilt limit stays 0.21 rad).", "",
             "## With and without identification (core, one parameter at a time, the others nominal)", "",
             "| mismatch | exp1 model | exp1 model_fixed | exp3 model | exp3 model_fixed | ring drift model | ring drift model_fixed | ring drift paper_trim | ring drift paper |",
             "|---|---|---|---|---|---|---|---|---|"]
    rows = [("matched: identified model, 0.1 s latency, no jitter", None), ("latency jitter +-25 % only", {})]
    for p in PARAMS:
        for v in GRID[p]:
            if v != NOMINAL[p]:
                rows.append(("%s = %g" % (p, v), {p: v}))
    for label, params in rows:
        c = []
        for e, m in ((1, "model"), (1, "model_fixed"), (3, "model"), (3, "model_fixed"), (5, "model"), (5, "model_fixed"),
                     (5, "paper_trim"), (5, "paper")):
            c.append(cell(find(core, m, e, params or {}, matched=params is None), e))
        lines.append("| %s | %s |" % (label, " | ".join(c)))
    lines += ["", "## Goal domain (core closed loop, every run inside the issue-12 ranges)", ""]
    grid_table(lines, core, in_goal_domain, MAPPINGS + [TILT_VARIANT])
    exp1_bound_table(lines, core)
    tilt_table(lines, core)
    ident_table(lines, core)
    lines += ["## One parameter at a time per mapping (core closed loop, the others nominal)", ""]
    for mapping in MAPPINGS:
        lines += ["### %s mapping" % mapping, "",
                  "| mismatch | " + " | ".join(EXP_HEAD[e] for e in ALL_EXPS) + " | goals met |",
                  "|---" * (len(ALL_EXPS) + 2) + "|"]
        for label, params in rows:
            recs = [find(core, mapping, e, params or {}, matched=params is None) for e in ALL_EXPS]
            met = sum(1 for r in recs if r is not None and meets(r))
            have = sum(1 for r in recs if r is not None)
            lines.append("| %s | %s | %d/%d |" % (label, " | ".join(cell(r, e) for r, e in zip(recs, ALL_EXPS)), met, have))
        lines.append("")
    lines += ["## Whole grid (core closed loop)", ""]
    grid_table(lines, core, lambda r: True)
    full = [r for r in records if r["layer"] == "full_stack"]
    if full:
        lines += ["## Full stack corners (emulator + mocap_sim + UDP, judged by ground truth)", "",
                  "| corner | mapping | experiment | result (truth) | model goals met | estimate pos. RMS | scenario rostest (both mappings) |",
                  "|---|---|---|---|---|---|---|"]
        for r in full:
            lines.append("| %s | %s | %d | %s | %s | %s m | %s |" % (
                r["corner"], r["mapping"], r["experiment"], cell(r, r["experiment"]), "yes" if meets(r) else "no",
                fmt(r.get("estimate_position_rms_m"), "%.4f"), "passed" if r["rostest_passed"] else "failed"))
        lines += ["", "Corners: " + "; ".join("%s = %s" % (n, plant_arg(p)) for n, p, _ in FULL_STACK_CORNERS)]
    return "\n".join(lines) + "\n"


METRICS = [(1, "settling_time_s", "exp1 settle [s]"), (1, "overshoot_m", "exp1 overshoot [m]"),
           (2, "min_obstacle_distance_m", "exp2 obstacle dist [m]"), (3, "tracking_rms_m", "exp3 RMS [m]"),
           (3, "yaw_rms_deg", "exp3 yaw RMS [deg]"), (4, "tracking_rms_m", "exp4 RMS [m]")]


def plot(records, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    core = [r for r in records if r["layer"] == "core" and not r["matched"]]
    fig, axes = plt.subplots(len(METRICS), len(PARAMS), figsize=(3.0 * len(PARAMS), 2.3 * len(METRICS)), squeeze=False)
    colors = {"model": "tab:blue", "model_fixed": "tab:cyan", "paper": "tab:orange", "paper_trim": "tab:red"}
    for i, (exp, key, label) in enumerate(METRICS):
        goal = next((b for k, _, b in GOALS[exp] if k == key), None)
        for j, p in enumerate(PARAMS):
            ax = axes[i][j]
            for mapping in MAPPINGS:
                xs, med, worst, single = [], [], [], []
                for v in GRID[p]:
                    vals = [r[key] for r in core if r["mapping"] == mapping and r["experiment"] == exp and abs(r[p] - v) < 1e-9
                            and r[key] is not None and not (key == "settling_time_s" and r[key] < 0)]
                    if not vals:
                        continue
                    vals.sort()
                    xs.append(v)
                    med.append(vals[len(vals) // 2])
                    worst.append(vals[0] if key == "min_obstacle_distance_m" else vals[-1])
                    one = find(core, mapping, exp, {p: v})
                    ok = one and one[key] is not None and not (key == "settling_time_s" and one[key] < 0)
                    single.append(one[key] if ok else float("nan"))  # never settled: a gap
                ax.plot(xs, single, "o-", color=colors[mapping], label="%s, others nominal" % mapping)
                ax.plot(xs, med, "--", color=colors[mapping], alpha=0.6, label="%s, median of grid" % mapping)
                ax.plot(xs, worst, ":", color=colors[mapping], alpha=0.6, label="%s, worst of grid" % mapping)
            if goal is not None:
                ax.axhline(goal, color="g", lw=0.8)
            if i == len(METRICS) - 1:
                ax.set_xlabel(p)
            if j == 0:
                ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=6)
    fig.suptitle("Experiments 1-4 on a mismatched plant (core closed loop; green: the model mapping's goal; "
                 "a gap in exp1 settle = never settled)")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--report", default=os.path.join(ROOT, "report"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--binary", default="", help="pf_sweep_core (default: from the catkin workspace)")
    ap.add_argument("--no-full-stack", action="store_true", help="core closed loop only")
    ap.add_argument("--small", action="store_true", help="two values per parameter (a quick look)")
    args = ap.parse_args()
    report = os.path.abspath(args.report)
    os.makedirs(report, exist_ok=True)
    binary = args.binary or os.path.join(ROOT, ".ws", "devel", "lib", "pf_tracker", "pf_sweep_core")
    if not os.path.exists(binary):
        sys.exit("sweep: %s not found (make build first)" % binary)
    t0 = time.time()
    runs = core_runs(args.small)
    n_full = 0 if args.no_full_stack else sum(len(e) for _, _, e in FULL_STACK_CORNERS)
    print("sweep: %d core closed-loop runs on %d processes, then %d full-stack runs (both mappings each)"
          % (len(runs), args.jobs, n_full), flush=True)
    records = run_core(binary, runs, args.jobs)
    if not args.no_full_stack:
        records += run_full_stack(report, os.path.join(ROOT, ".ws"))
    with open(os.path.join(report, "sweep.json"), "w") as f:
        json.dump({"grid": GRID, "nominal": NOMINAL, "jitter_fraction": JITTER_FRACTION, "seed": SEED,
                   "full_stack_corners": [{"name": n, "plant": plant_dict(p), "experiments": e} for n, p, e in FULL_STACK_CORNERS]
                   if not args.no_full_stack else [], "records": records}, f, indent=1)
    text = markdown(records)
    with open(os.path.join(report, "sweep.md"), "w") as f:
        f.write(text)
    try:
        plot(records, os.path.join(report, "sweep.png"))
    except Exception as e:  # the numbers matter more than the picture
        print("sweep: plot failed: %s" % e, file=sys.stderr)
    print("\n" + text)
    print("sweep: wrote %s/sweep.{json,md,png} in %.0f s" % (report, time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
