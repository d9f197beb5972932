#!/usr/bin/env python3
"""The safety scenario suite (`make scenarios`): runs every scenario of the core-only simulation
(pf_scenarios: N drones with their ControllerCore, the emulator's dynamics, 100 ms command latency,
20 ms measurement age), judged on ground truth at every physics step, and writes

  <report>/scenarios.json   one record per scenario (clearances, separations, reached, time)
  <report>/scenarios.md     the table
  <report>/scenarios.png    x-y paths of every scenario

Exit status 1 when a physically feasible scenario had a contact or entered a margin, or a scenario
that should arrive did not (the verdict line says which). Progress: runs done of total, time left.

  scripts/run_scenarios.py [--report DIR] [--only NAME[,NAME...]] [--bin PATH] [--full-stack]

--full-stack also flies the full-stack scenarios (test/integration/safety_*.test: emulator over UDP,
mocap_sim, map, controller nodelets; judged on /sim/<name>/truth by scripts/scenario_check.py), one
at a time through scripts/rostest_isolated.py, and adds their rows to the JSON and the table.
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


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
    problems = []
    if r["feasible"]:
        if r["contact"]:
            problems.append("contact")
        elif not r["margin_kept"]:
            problems.append("margin entered")
    if r["expect_reached"] and not r["reached"]:
        problems.append("not reached")
    if not r["expect_reached"] and r["reached"]:
        problems.append("reached through a gap it cannot fit")
    return problems


def table(results):
    lines = ["| scenario | drones | feasible | min hull clearance, map [m] | min hull clearance, people [m] | "
             "min drone separation, ellipsoid [m] (centres) | contact | margin kept | reached | time [s] | "
             "filter infeasible steps | verdict | without the layer: min clearance map / people / drones [m], reached |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        p = verdict(r)
        sep = "-" if r["min_peer_ellipsoid_m"] is None else "%.2f (%.2f)" % (r["min_peer_ellipsoid_m"], r["min_peer_center_m"])
        b = r.get("baseline")
        base = "-" if not b else "%s / %s / %s, %s" % (fmt(b["min_static_clearance_m"]), fmt(b["min_body_clearance_m"]),
                                                      fmt(b["min_peer_ellipsoid_m"]), "yes" if b["reached"] else "no")
        lines.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %d | %s | %s |" % (
            r["name"], r["drones"], "yes" if r["feasible"] else "**no** (beyond the guarantee)",
            fmt(r["min_static_clearance_m"]), fmt(r["min_body_clearance_m"]), sep,
            "**yes**" if r["contact"] else "no", "yes" if r["margin_kept"] else "no",
            ("yes" if r["reached"] else "no") + ("" if r["expect_reached"] else " (expected: no)"),
            fmt(r["reach_time_s"], 1), r["infeasible_steps"], "ok" if not p else "**" + ", ".join(p) + "**", base))
    return "\n".join(lines)


def plot(results, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Circle, Rectangle
    except ImportError:
        print("run_scenarios: matplotlib missing, no plot", file=sys.stderr)
        return
    n = len(results)
    cols = 6
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.0 * rows))
    for ax in axes.flat:
        ax.set_visible(False)
    for ax, r in zip(axes.flat, results):
        ax.set_visible(True)
        for b in r["boxes"]:
            ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], color="0.4"))
        for c in r["poles"]:
            ax.add_patch(Circle((c[0], c[1]), c[2], color="0.4"))
        for p in r["body_paths"]:
            if p:
                xs, ys = zip(*p)
                ax.plot(xs, ys, "r--", lw=1)
        for p in r["paths"]:
            if p:
                xs, ys = zip(*p)
                ax.plot(xs, ys, lw=1.2)
                ax.plot(xs[0], ys[0], "k.", ms=4)
        ax.set_aspect("equal")
        ax.set_xlim(-6, 6)
        ax.set_ylim(-5, 5)
        ax.set_title(r["name"] + (" [!]" if verdict(r) else ""), fontsize=8)
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


FULL_STACK = ["safety_head_on", "safety_person_crossing", "safety_u_shape"]


def run_full_stack(report):
    """Each full-stack scenario as its rostest (real time, ~40 s each); returns their JSON records."""
    out = []
    t0 = time.time()
    env = dict(os.environ, PF_REPORT_DIR=report)
    for k, name in enumerate(FULL_STACK):
        rc = subprocess.call(["/usr/bin/python3", os.path.join(HERE, "rostest_isolated.py"), "pf_tracker",
                              name + ".test"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        path = os.path.join(report, name + ".json")
        rec = {"name": name, "layer": "full stack", "passed": rc == 0}
        if os.path.exists(path):
            with open(path) as f:
                rec.update(json.load(f))
        out.append(rec)
        elapsed = time.time() - t0
        print("[full stack %d/%d] %-24s %s  (elapsed %.0f s, about %.0f s left)"
              % (k + 1, len(FULL_STACK), name, "ok" if rc == 0 else "FAILED (rc %d)" % rc, elapsed,
                 elapsed / (k + 1) * (len(FULL_STACK) - k - 1)), flush=True)
    return out


def full_table(full):
    lines = ["| scenario | min hull clearance, map [m] | min hull clearance, people [m] | min drone separation, ellipsoid [m] (centres) | contact | "
             "margin kept | reached | rostest |", "|---|---|---|---|---|---|---|---|"]
    for r in full:
        sep = "-" if r.get("min_peer_ellipsoid_m") is None else "%.2f (%.2f)" % (r["min_peer_ellipsoid_m"],
                                                                                r["min_peer_center_m"])
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["name"], fmt(r.get("min_static_clearance_m")), fmt(r.get("min_person_clearance_m")), sep, "**yes**" if r.get("contact") else "no",
            "yes" if r.get("margin_kept") else "**no**",
            ", ".join("%s %s" % (k, "yes" if v else "**no**") for k, v in sorted(r.get("reached", {}).items())),
            "passed" if r["passed"] else "**failed**"))
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report", default=os.path.join(ROOT, "report"))
    ap.add_argument("--only", default="")
    ap.add_argument("--bin", default="")
    ap.add_argument("--full-stack", action="store_true")
    args = ap.parse_args()
    binary = find_binary(args.bin)
    names = subprocess.check_output([binary, "--list"], text=True).split()
    if args.only:
        wanted = args.only.split(",")
        unknown = [w for w in wanted if w not in names]
        if unknown:
            sys.exit("run_scenarios: unknown scenario(s) %s; known: %s" % (", ".join(unknown), ", ".join(names)))
        names = [n for n in names if n in wanted]
    os.makedirs(args.report, exist_ok=True)
    results = []
    t0 = time.time()
    for k, name in enumerate(names):
        out = os.path.join(args.report, ".scenario_%s.json" % name)
        subprocess.check_call([binary, "--run", name, "--out", out])
        with open(out) as f:
            results.append(json.load(f))
        # the same scenario without the filter and the navigation function, for comparison
        subprocess.check_call([binary, "--run", name, "--baseline", "--out", out])
        with open(out) as f:
            b = json.load(f)
        results[-1]["baseline"] = {k: b[k] for k in ("min_static_clearance_m", "min_body_clearance_m",
                                                    "min_peer_ellipsoid_m", "min_peer_center_m", "contact",
                                                    "margin_kept", "reached", "reach_time_s")}
        os.remove(out)
        done = k + 1
        elapsed = time.time() - t0
        left = elapsed / done * (len(names) - done)
        r = results[-1]
        print("[%d/%d] %-24s %s  (elapsed %.0f s, about %.0f s left)"
              % (done, len(names), name, "ok" if not verdict(r) else "PROBLEM: " + ", ".join(verdict(r)),
                 elapsed, left), flush=True)
    full = run_full_stack(args.report) if args.full_stack else []
    with open(os.path.join(args.report, "scenarios.json"), "w") as f:
        json.dump([{k: v for k, v in r.items() if k not in ("paths", "body_paths", "boxes", "poles")}
                   for r in results] + full, f, indent=1)
    text = table(results)
    if full:
        text += "\n\nFull stack (ground truth):\n\n" + full_table(full)
    with open(os.path.join(args.report, "scenarios.md"), "w") as f:
        f.write("# Safety scenarios (core-only simulation, ground truth)\n\n" + text + "\n")
    plot(results, os.path.join(args.report, "scenarios.png"))
    print(text)
    bad = [r["name"] for r in results if verdict(r)] + [r["name"] for r in full if not r.get("passed")]
    print("scenarios: %d run, %d ok, %d with a problem%s" % (len(results), len(results) - len(bad), len(bad),
                                                              (": " + ", ".join(bad)) if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
