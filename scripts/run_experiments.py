#!/usr/bin/env python3
"""Flies the paper's four experiments on the full stack (emulator) and prints the metrics table.

    run_experiments.py [--report DIR] [--rviz] [--only 1,3] [--table-only] [--markdown]

Each experiment is its rostest (test/integration/experiment_<n>_*.test: both command mappings at once),
run one after the other; every run writes DIR/<experiment>.json and .png. Then the table of all JSON
files in DIR is printed beside the paper's figures (and written to DIR/summary.md and summary.json).
Exit status: 0 when every experiment passed its checks.
"""
import argparse
import json
import os
import subprocess
import sys

EXPERIMENTS = [
    ("1", "experiment_1_static.test", "exp1_static"),
    ("2", "experiment_2_obstacle.test", "exp2_obstacle"),
    ("3", "experiment_3_person.test", "exp3_person"),
    ("4", "experiment_4_rectangle.test", "exp4_rectangle"),
]

# The paper's reported figures (section 5): settling ~5 s from 4.2 m, closest approach just under
# 0.75 m, obstacle kept >= 1 m away; experiments 3 and 4 are reported qualitatively only.
PAPER = {
    "exp1_static": {"settling_time_s": "~5", "closest_approach_m": "<0.75", "overshoot_m": "~0.25"},
    "exp2_obstacle": {"reached": "yes", "min_obstacle_distance_m": "~1.0"},
    "exp3_person": {"tracking_rms_m": "n/a (video)", "yaw_rms_rad": "n/a"},
    "exp4_rectangle": {"tracking_rms_m": "n/a (Fig. 8)"},
}

# Every figure is ground truth (metrics_node.py); "est. err" is the estimate's position error RMS against it.
COLUMNS = {
    "exp1_static": [("settling_time_s", "settle 5cm [s]"), ("overshoot_m", "overshoot [m]"),
                    ("closest_approach_m", "closest [m]"), ("estimate_position_rms_m", "est. err [m]")],
    "exp2_obstacle": [("reached", "reached"), ("min_obstacle_distance_m", "obstacle dist [m]"),
                      ("min_clearance_m", "hull clearance [m]"), ("time_to_goal_s", "time to goal [s]"),
                      ("closest_approach_m", "closest [m]"), ("estimate_position_rms_m", "est. err [m]")],
    "exp3_person": [("tracking_rms_m", "track RMS [m]"), ("tracking_max_m", "track max [m]"),
                    ("yaw_rms_deg", "yaw RMS [deg]"), ("closest_approach_m", "closest [m]"),
                    ("target_path_m", "target path [m]"), ("estimate_position_rms_m", "est. err [m]")],
    "exp4_rectangle": [("tracking_rms_m", "track RMS [m]"), ("tracking_max_m", "track max [m]"),
                       ("yaw_rms_deg", "yaw RMS [deg]"), ("closest_approach_m", "closest [m]"),
                       ("target_path_m", "target path [m]"), ("estimate_position_rms_m", "est. err [m]")],
    "two_drones": [("tracking_rms_m", "track RMS [m]"), ("closest_approach_m", "closest [m]"),
                   ("target_path_m", "target path [m]")],
}



def fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return "%.3f" % v if abs(v) < 10 else "%.1f" % v
    return "-" if v is None else str(v)


def table(report_dir, markdown=False):
    rows = []
    names = [e[2] for e in EXPERIMENTS] + ["two_drones"]
    for name in names:
        path = os.path.join(report_dir, name + ".json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            result = json.load(f)
        for d in result.get("drones", []):
            cells = ["%s=%s" % (label, fmt(d.get(key))) for key, label in COLUMNS.get(name, [])]
            rows.append((name, d.get("mapping", ""), cells))
        if name in PAPER:
            rows.append((name, "paper's", ["%s=%s" % (k, v) for k, v in PAPER[name].items()]))
    lines = []
    if markdown:
        lines.append("| experiment | mapping | metrics |")
        lines.append("|---|---|---|")
        lines += ["| %s | %s | %s |" % (n, m, ", ".join(c)) for n, m, c in rows]
    else:
        lines += ["%-15s %-8s %s" % (n, m, "  ".join(c)) for n, m, c in rows]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--report", default=os.path.join(os.getcwd(), "report"))
    ap.add_argument("--rviz", action="store_true", help="show each experiment in rviz")
    ap.add_argument("--only", default="", help="comma-separated experiment numbers")
    ap.add_argument("--table-only", action="store_true", help="only print the table of existing JSON")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    report = os.path.abspath(args.report)
    os.makedirs(report, exist_ok=True)
    failed = []
    if not args.table_only:
        wanted = set(args.only.split(",")) if args.only else None
        for num, test, name in EXPERIMENTS:
            if wanted and num not in wanted:
                continue
            print("=== experiment %s (%s): paper and model mappings at once ===" % (num, name), flush=True)
            cmd = ["rostest", "pf_tracker", test, "report_dir:=" + report, "rviz:=" + ("true" if args.rviz else "false")]
            log = os.path.join(report, name + ".log")
            with open(log, "w") as f:
                rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
            print("    %s (log: %s)" % ("passed" if rc == 0 else "FAILED", log), flush=True)
            if rc != 0:
                failed.append(name)
    text = table(report, markdown=args.markdown)
    print("\n" + text)
    with open(os.path.join(report, "summary.md"), "w") as f:
        f.write(table(report, markdown=True) + "\n")
    if failed:
        print("\nfailed: %s" % ", ".join(failed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
