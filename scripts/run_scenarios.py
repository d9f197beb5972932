#!/usr/bin/env python3
"""The safety scenario suite (`make scenarios`): every scenario flown twice and judged on ground truth.

- Full stack (the verdict): each scenario of the suite built from its one definition
  (`pf_scenarios --describe`) by scripts/full_stack_scenario.py into a fleet YAML, a map and a .test
  (full_stack.launch: the AR.Drone emulator over UDP, target_sim, mocap_sim, the mocap, obstacle map
  with the navigation function, controller and driver nodelets), flown in real time one at a time
  through scripts/rostest_isolated.py and judged by scripts/scenario_check.py on /sim/<name>/truth at
  every sample; it also measures each controller's rate and the age of its states.
- Core only (the other column): pf_scenarios, N ControllerCores with the emulator's dynamics, 100 ms
  command latency, 20 ms measurement age, judged at every physics step; and the same without the
  safety layer (filter and navigation function) for comparison.

Writes <report>/scenarios.json (one record per scenario: "full_stack", "core", "core_without_layer"),
<report>/scenarios.md (the table) and <report>/scenarios.png (x-y paths: full stack solid, core dashed).
Exit status 1 when a physically feasible scenario had a contact or entered a margin, or an arrival
was not as expected, on either layer (the verdict line says which). Progress: runs done of total, time
left. Infeasible scenarios (a body faster than the drone can flee) are reported with their clearance.

  scripts/run_scenarios.py [--report DIR] [--only NAME[,NAME...]] [--bin PATH] [--core-only]
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import full_stack_scenario  # noqa: E402  (scripts/)

# a full-stack run costs its flight plus launching, takeoff to hover, landing: measured ~12 s + 2.5 s/drone
FULL_STACK_OVERHEAD_S = 12.0
FULL_STACK_PER_DRONE_S = 2.5


def find_binary(explicit):
    if explicit:
        return explicit
    for cand in (os.path.join(ROOT, ".ws", "devel", "lib", "pf_tracker", "pf_scenarios"),):
        if os.path.exists(cand):
            return cand
    sys.exit("run_scenarios: pf_scenarios not built (make build)")


def fmt(v, digits=2):
    return "-" if v is None else ("%.*f" % (digits, v))


def verdict(r):
    """Problems of one core-only record (the full stack's come from scenario_check.py, same rules)."""
    problems = []
    if r["feasible"]:
        if r["contact"]:
            problems.append("contact")
        elif not r["margin_kept"]:
            problems.append("margin entered")
    if r["expect_reached"] and not r["reached"]:
        problems.append("not reached")
    if not r["expect_reached"] and r["reached"]:
        problems.append("reached though it is not expected to")
    return problems


def full_verdict(f):
    if f is None:
        return ["not flown"]
    if "error" in f:
        return [f["error"]]
    v = list(f.get("verdict", []))
    if not v and not f.get("passed", True):
        v.append("rostest failed (see its rostest.log)")
    return v


def worst_timing(f):
    """Over the drones of a full-stack run: lowest controller rate, longest gap, highest p99 state age."""
    t = (f or {}).get("controller") or {}
    rates = [v["rate_hz"] for v in t.values()]
    gaps = [v["max_gap_s"] for v in t.values() if v["max_gap_s"] is not None]
    ages = [v["age_p99_s"] for v in t.values() if v["age_p99_s"] is not None]
    return (min(rates) if rates else None, max(gaps) if gaps else None, max(ages) if ages else None)


def sep(r):
    if r is None or r.get("min_peer_ellipsoid_m") is None:
        return "-"
    return "%.2f (%.2f)" % (r["min_peer_ellipsoid_m"], r["min_peer_center_m"])


def table(rows):
    lines = ["| scenario | drones | feasible | **full stack**: min hull clearance map / people [m] | min drone separation, "
             "ellipsoid (centres) [m] | contact | margin kept | reached | time [s] | infeasible steps | controller "
             "rate min [Hz] / longest gap [ms] / p99 state age [ms] | verdict | **core only**: clearance map / people / "
             "drones [m], reached, verdict | core without the layer: map / people / drones [m], reached |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        c, f, b = row["core"], row.get("full_stack"), row.get("core_without_layer")
        fv = full_verdict(f)
        if f and "error" not in f:
            rate, gap, age = worst_timing(f)
            full = [fmt(f.get("min_static_clearance_m")) + " / " + fmt(f.get("min_person_clearance_m")), sep(f),
                    "**yes**" if f.get("contact") else "no", "yes" if f.get("margin_kept") else "**no**",
                    ("yes" if f.get("all_reached") else "no") + ("" if c["expect_reached"] else " (expected: no)"),
                    fmt(f.get("reach_time_s"), 1), str(f.get("infeasible_steps", 0)),
                    "%s / %s / %s" % (fmt(rate, 0), fmt(None if gap is None else 1e3 * gap, 0),
                                      fmt(None if age is None else 1e3 * age, 0))]
        else:
            full = ["-"] * 8
        cv = verdict(c)
        core = "%s / %s / %s, %s, %s" % (fmt(c["min_static_clearance_m"]), fmt(c["min_body_clearance_m"]),
                                         fmt(c["min_peer_ellipsoid_m"]), "yes" if c["reached"] else "no",
                                         "ok" if not cv else "**" + ", ".join(cv) + "**")
        base = "-" if not b else "%s / %s / %s, %s" % (fmt(b["min_static_clearance_m"]), fmt(b["min_body_clearance_m"]),
                                                      fmt(b["min_peer_ellipsoid_m"]), "yes" if b["reached"] else "no")
        lines.append("| " + " | ".join([c["name"], str(c["drones"]),
                                         "yes" if c["feasible"] else "**no** (beyond the guarantee)"] + full +
                                        ["-" if f is None else "ok" if not fv else "**" + "; ".join(fv) + "**",
                                         core, base]) + " |")
    return "\n".join(lines)


def plot(rows, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Circle, Rectangle
    except ImportError:
        print("run_scenarios: matplotlib missing, no plot", file=sys.stderr)
        return
    n = len(rows)
    cols = 6
    rows_n = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(3.2 * cols, 3.0 * rows_n), squeeze=False)
    for ax in axes.flat:
        ax.set_visible(False)
    for ax, row in zip(axes.flat, rows):
        r, f = row["core"], row.get("full_stack") or {}
        ax.set_visible(True)
        for b in r["boxes"]:
            ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], color="0.4"))
        for c in r["poles"]:
            ax.add_patch(Circle((c[0], c[1]), c[2], color="0.4"))
        for p in r["body_paths"]:
            if p:
                xs, ys = zip(*p)
                ax.plot(xs, ys, "r:", lw=1)
        for k, p in enumerate(r["paths"]):
            if p:
                xs, ys = zip(*p)
                ax.plot(xs, ys, "--", lw=0.8, color="C%d" % (k % 10), alpha=0.6)
        for k, p in enumerate(f.get("paths", [])):
            if p:
                xs, ys = zip(*p)
                ax.plot(xs, ys, "-", lw=1.2, color="C%d" % (k % 10))
                ax.plot(xs[0], ys[0], "k.", ms=4)
        ax.set_aspect("equal")
        ax.set_xlim(-6, 6)
        ax.set_ylim(-5, 5)
        bad = verdict(r) or (f and full_verdict(f))
        ax.set_title(r["name"] + (" [!]" if bad else ""), fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle("x-y paths: full stack solid (ground truth), core only dashed, bodies red dotted", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def run_core(binary, names):
    out = {}
    t0 = time.time()
    for k, name in enumerate(names):
        tmp = os.path.join("/tmp", ".pf_scenario_%d_%s.json" % (os.getpid(), name))
        subprocess.check_call([binary, "--run", name, "--out", tmp])
        with open(tmp) as f:
            rec = json.load(f)
        # the same scenario without the filter and the navigation function, for comparison
        subprocess.check_call([binary, "--run", name, "--baseline", "--out", tmp])
        with open(tmp) as f:
            b = json.load(f)
        os.remove(tmp)
        base = {k2: b[k2] for k2 in ("min_static_clearance_m", "min_body_clearance_m", "min_peer_ellipsoid_m",
                                     "min_peer_center_m", "contact", "margin_kept", "reached", "reach_time_s")}
        out[name] = (rec, base)
        elapsed = time.time() - t0
        print("[core %d/%d] %-24s %s  (elapsed %.0f s, about %.0f s left)"
              % (k + 1, len(names), name, "ok" if not verdict(rec) else "PROBLEM: " + ", ".join(verdict(rec)),
                 elapsed, elapsed / (k + 1) * (len(names) - k - 1)), flush=True)
    return out


def run_full(binary, names, report):
    """Every scenario on the full stack, one at a time in real time; returns name -> record."""
    work = os.path.join(report, "full_stack")
    descs = {n: full_stack_scenario.describe(binary, n) for n in names}
    cost = {n: descs[n]["duration_s"] + FULL_STACK_OVERHEAD_S + FULL_STACK_PER_DRONE_S * len(descs[n]["drones"])
            for n in names}
    total = sum(cost.values())
    print("[full stack] %d scenarios, about %.0f min in real time" % (len(names), total / 60.0), flush=True)
    out = {}
    t0 = time.time()
    done_cost = 0.0
    for k, name in enumerate(names):
        d = os.path.join(work, name)
        test = full_stack_scenario.write(descs[name], d, work)
        result = os.path.join(work, name + ".json")
        if os.path.exists(result):
            os.remove(result)
        t_run = time.time()
        rc = full_stack_scenario.fly(test, os.path.join(d, "rostest.log"))
        # the machine's load right after the run (2 cores shared with other work): the context of the rates
        rec = {"passed": rc == 0, "wall_time_s": time.time() - t_run, "loadavg_1min": os.getloadavg()[0]}
        if os.path.exists(result):
            with open(result) as f:
                rec.update(json.load(f))
        else:
            rec["error"] = "no result (rostest rc %d, log %s)" % (rc, os.path.join(d, "rostest.log"))
        out[name] = rec
        done_cost += cost[name]
        elapsed = time.time() - t0
        left = elapsed / done_cost * (total - done_cost)
        v = full_verdict(rec)
        rate, gap, age = worst_timing(rec)
        print("[full stack %d/%d] %-24s %s  clearance map %s people %s drones %s, rate >= %s Hz, p99 age %s ms"
              "  (elapsed %.0f s, about %.0f s left)"
              % (k + 1, len(names), name, "ok" if not v else "PROBLEM: " + "; ".join(v),
                 fmt(rec.get("min_static_clearance_m")), fmt(rec.get("min_person_clearance_m")),
                 fmt(rec.get("min_peer_ellipsoid_m")), fmt(rate, 0), fmt(None if age is None else 1e3 * age, 0),
                 elapsed, left), flush=True)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report", default=os.path.join(ROOT, "report"))
    ap.add_argument("--only", default="")
    ap.add_argument("--bin", default="")
    ap.add_argument("--core-only", action="store_true", help="skip the full stack (seconds instead of ~15 min)")
    args = ap.parse_args()
    binary = find_binary(args.bin)
    names = subprocess.check_output([binary, "--list"], text=True).split()
    if args.only:
        wanted = args.only.split(",")
        unknown = [w for w in wanted if w not in names]
        if unknown:
            sys.exit("run_scenarios: unknown scenario(s) %s; known: %s" % (", ".join(unknown), ", ".join(names)))
        names = [n for n in names if n in wanted]
    report = os.path.abspath(args.report)
    os.makedirs(report, exist_ok=True)
    core = run_core(binary, names)
    full = {} if args.core_only else run_full(binary, names, report)
    rows = []
    for n in names:
        rec, base = core[n]
        rows.append({"name": n, "core": rec, "core_without_layer": base, "full_stack": full.get(n)})
    strip = ("paths", "body_paths", "boxes", "poles")
    with open(os.path.join(report, "scenarios.json"), "w") as f:
        json.dump([{"name": r["name"], "description": r["core"]["description"], "feasible": r["core"]["feasible"],
                    "full_stack": None if r["full_stack"] is None else
                    {k: v for k, v in r["full_stack"].items() if k not in strip},
                    "core": {k: v for k, v in r["core"].items() if k not in strip},
                    "core_without_layer": r["core_without_layer"]} for r in rows], f, indent=1)
    text = table(rows)
    with open(os.path.join(report, "scenarios.md"), "w") as f:
        f.write("# Safety scenarios, judged on ground truth (full stack%s; core-only simulation as a column)\n\n"
                % (" not flown: --core-only" if args.core_only else "") + text + "\n")
    plot(rows, os.path.join(report, "scenarios.png"))
    print(text)
    bad = sorted(set([r["name"] for r in rows if verdict(r["core"])] +
                     [r["name"] for r in rows if not args.core_only and full_verdict(r["full_stack"])]))
    print("scenarios: %d run%s, %d ok, %d with a problem%s"
          % (len(rows), "" if args.core_only else " on the full stack and the core", len(rows) - len(bad), len(bad),
             (": " + ", ".join(bad)) if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
