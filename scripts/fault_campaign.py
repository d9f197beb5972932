#!/usr/bin/env python3
"""`make faults`: the fault campaign on the full stack. Each row flies test/integration/fault_row.launch
with one fault (mocap faults through mocap_fault_injector, link faults through ardrone_link_proxy),
measures the reaction from ground truth (scripts/fault_check.py) and checks it against the row's
expectation, whose numbers come from physics (README, "Faults and failsafes"):

  stop path <= v (detection + command latency + tilt lag) + v / k_hover   at v = 1 m/s

Prints progress (rows done of total, time left), writes report/faults.json and report/faults.md (a
table: fault, expected reaction, deadline, measured, pass), exits 1 when a row failed.

    scripts/fault_campaign.py [--report report] [--only name,name] [--repeat N]
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.dirname(HERE)
ROW_LAUNCH = os.path.join(PKG, "test", "integration", "fault_row.launch")
CFG = os.path.join(PKG, "config", "faults")

# Physics of the deadlines (emulator defaults): detection after 3 missed 120 Hz frames + 10 ms mocap
# latency allowance + one 240 Hz watchdog tick = 0.039 s; command latency 0.1 s; tilt lag ~0.1 s; then
# the controller's navdata brake at full tilt (g tan 0.21 rad = 2.1 m/s^2: 0.24 m from 1 m/s) down to
# 0.15 m/s, and the firmware hover (dv/dt = -2 v) for the rest (0.04 m). At 1 m/s: 0.52 m, bounded by
# the goal of 0.6 m (stand threshold 0.05 m/s, cruise 1.0 +- 0.1 m/s at the trigger).
STOP_PATH_KNOWN_RATE_M = 0.60
# A frozen stream: 9 repeats accepted before the 10th is rejected (75 ms), then the 3-frame budget:
# detection ~0.12 s instead of 0.039 s: + 0.08 m.
STOP_PATH_FROZEN_M = 0.70
# Rate unknown: detection 0.2 s + a 20 Hz watchdog tick (0.05 s): + 0.21 m.
STOP_PATH_UNKNOWN_RATE_M = 0.80
# A stale target is a hold that still avoids (no brake: the field holds the last goal): the field's own
# deceleration from 1 m/s after the 0.3 s target timeout.
STOP_PATH_TARGET_HOLD_M = 1.06
# No AT at all (a killed manager): the 0.25 s com watchdog instead of the detection (see the rows).
STOP_PATH_MANAGER_KILL_M = 1.06

ROWS = [
    dict(name="mocap_loss", fleet="fleet_fault_one.yaml", mocap="mocap_off_drone.yaml",
         reaction="after 3 missed frames: brake on the navdata velocity, then own hover; LANDING after 3 s; down",
         deadline="stop path <= %.2f m; LANDING at 3.0-3.5 s" % STOP_PATH_KNOWN_RATE_M,
         expect=dict(stop_path_max_m=STOP_PATH_KNOWN_RATE_M, land_time_min_s=3.0, land_time_max_s=3.5, landed=True,
                     fleet_failsafe_prefixes=["hover:", "land:"])),
    dict(name="mocap_loss_rate_unknown", fleet="fleet_fault_rate_unknown.yaml", mocap="mocap_off_drone.yaml",
         reaction="after 0.2 s (rate unknown): navdata brake, own hover; LANDING after 3 s",
         deadline="stop path <= %.2f m; LANDING at 3.2-3.7 s" % STOP_PATH_UNKNOWN_RATE_M,
         expect=dict(stop_path_max_m=STOP_PATH_UNKNOWN_RATE_M, land_time_min_s=3.2, land_time_max_s=3.7, landed=True,
                     fleet_failsafe_prefixes=["hover:", "land:"])),
    dict(name="mocap_garbage", fleet="fleet_fault_one.yaml", mocap="mocap_garbage_drone.yaml",
         reaction="NaN rejected at the mocap boundary = loss: own hover, LANDING after 3 s",
         deadline="stop path <= %.2f m; LANDING at 3.0-3.5 s" % STOP_PATH_KNOWN_RATE_M,
         expect=dict(stop_path_max_m=STOP_PATH_KNOWN_RATE_M, land_time_min_s=3.0, land_time_max_s=3.5, landed=True,
                     fleet_failsafe_prefixes=["hover:", "land:"])),
    dict(name="mocap_delayed_0.1s", fleet="fleet_fault_one.yaml", mocap="mocap_delayed_drone.yaml",
         reaction="older samples than the 3-frame budget: own hover, LANDING after 3 s",
         deadline="LANDING at 3.0-3.5 s",
         expect=dict(land_time_min_s=3.0, land_time_max_s=3.5, landed=True,
                     fleet_failsafe_prefixes=["hover:", "land:"])),
    dict(name="mocap_target_off", fleet="fleet_fault_one.yaml", mocap="mocap_target_off.yaml",
         reaction="target stale: hold (no chase of a stale target), no landing",
         deadline="stands; stop path <= %.2f m; not landed in 9 s" % STOP_PATH_TARGET_HOLD_M,
         expect=dict(stop_path_max_m=STOP_PATH_TARGET_HOLD_M, landed=False, fleet_failsafe_prefixes=["hold:"])),
    dict(name="link_lossy_20pct", fleet="fleet_fault_proxied.yaml", link="link_lossy.yaml",
         reaction="flies on: resent CONFIGs, PCMD every 20 ms outlasts the loss",
         deadline="standoff error <= 0.15 m at the end",
         expect=dict(final_standoff_error_max_m=0.15, landed=False)),
    dict(name="link_blackout_1.5s", fleet="fleet_fault_proxied.yaml", link="link_blackout.yaml",
         reaction="firmware hover while cut (no AT reaches it): brakes from 1 m/s; tracking resumes after",
         deadline="speed <= 0.3 m/s within the 1.5 s cut; standoff error <= 0.15 m at the end; not landed",
         expect=dict(min_speed_in_window_max_mps=0.3, final_standoff_error_max_m=0.15, landed=False),
         observe_s=12.0, window_s=1.5),
    # A fresh but wrong pose: the frozen-stream test in the mocap filter and the controller's
    # cross-check against the navdata velocity (core/control/odometry_crosscheck.hpp).
    dict(name="mocap_stuck_2.5s", fleet="fleet_fault_one.yaml", mocap="mocap_stuck_drone.yaml",
         reaction="frozen pose rejected from the 10th identical frame = loss: own hover; tracks again when it thaws",
         deadline="stop path <= %.2f m; not landed" % STOP_PATH_FROZEN_M,
         expect=dict(stop_path_max_m=STOP_PATH_FROZEN_M, landed=False, fleet_failsafe_prefixes=["hover:"])),
    # Process faults (doc/readme/faults.md, "Process faults"): the drone's driver and controller in a manager
    # of their own (respawned). Killing it stops every AT command: the emulated firmware keeps the last
    # PCMD for its 0.25 s com watchdog, then hovers (dv/dt = -2 v): 1.0 x (0.25 + 0.1 latency + 0.1 tilt)
    # + 0.5 = 0.95 m, 1.06 m with the stand threshold and the trigger speed. Respawn after 1 s; the new
    # driver's first REF says "land" (the drone was not taken off by it) and the new controller starts
    # LANDED (or LANDING when it first sees the drone airborne): it lands, and never TRACKs or HOVERs.
    dict(name="process_manager_kill", fleet="fleet_fault_own_manager.yaml", kill_node="/drone_f/manager",
         reaction="firmware hover at once (no AT); manager respawned; the new stack lands the drone, never resumes",
         deadline="stop path <= %.2f m; altitude kept >= 0.6 m; back <= 10 s in LANDED/LANDING, never TRACK/HOVER; down <= 15 s"
                  % STOP_PATH_MANAGER_KILL_M,
         expect=dict(stop_path_max_m=STOP_PATH_MANAGER_KILL_M, outage_min_z_m=0.6, restart_max_s=10.0,
                     restart_mode_in=["LANDED", "LANDING"], never_after_restart=["TRACK", "HOVER", "TAKING_OFF"],
                     landed_max_s=15.0),
         observe_s=16.0),
    # std::terminate (an exception no nodelet callback caught) aborts the manager: SIGABRT, the same for the drone.
    dict(name="process_manager_abort", fleet="fleet_fault_own_manager.yaml", kill_node="/drone_f/manager",
         kill_signal="ABRT",
         reaction="as a kill: the manager aborts (what an uncaught nodelet exception does), respawned, lands",
         deadline="stop path <= %.2f m; back <= 10 s in LANDED/LANDING, never TRACK/HOVER; down <= 15 s"
                  % STOP_PATH_MANAGER_KILL_M,
         expect=dict(stop_path_max_m=STOP_PATH_MANAGER_KILL_M, outage_min_z_m=0.6, restart_max_s=10.0,
                     restart_mode_in=["LANDED", "LANDING"], never_after_restart=["TRACK", "HOVER", "TAKING_OFF"],
                     landed_max_s=15.0),
         observe_s=16.0),
    # Only the controller's loader dies: the manager unloads the controller when its bond times out, the
    # driver (alive, still "taken off") hovers the drone 0.3 s after the last cmd_vel; the respawned
    # controller sees the drone airborne first: LANDING.
    dict(name="process_controller_loader_kill", fleet="fleet_fault_own_manager.yaml", kill_node="/drone_f/controller",
         reaction="controller unloaded (bond), driver hovers the drone; respawned controller lands it",
         deadline="back <= 15 s in LANDED/LANDING, never TRACK/HOVER; down <= 20 s",
         expect=dict(restart_max_s=15.0, restart_mode_in=["LANDED", "LANDING"], outage_min_z_m=0.6,
                     never_after_restart=["TRACK", "HOVER", "TAKING_OFF"], landed_max_s=20.0),
         observe_s=21.0),
    # The map's loader dies (the map nodelet in the shared /pf_manager is unloaded when the bond times
    # out): the controller, which requires obstacles, holds once they are older than 0.3 s (its hover
    # after 0.8 s); the respawned map serves fresh ones and TRACK goes on (the mode never left TRACK;
    # every command is computed from fresh obstacles).
    dict(name="process_map_loader_kill", fleet="fleet_fault_one.yaml", kill_node="/obstacle_map",
         reaction="map unloaded when its bond times out, respawned: tracking goes on from fresh obstacles (a gap > 0.3 s gives the controller's avoiding hold); no landing",
         deadline="not landed; standoff error <= 0.15 m at the end",
         expect=dict(landed=False, final_standoff_error_max_m=0.15), observe_s=20.0),
    # The shared manager (mocap, map, this drone's controller and driver) dies: the same for the drone as
    # its own manager dying, and everything in it comes back (respawn) and lands the drone.
    dict(name="process_pf_manager_kill", fleet="fleet_fault_one.yaml", kill_node="/pf_manager",
         reaction="firmware hover at once; /pf_manager respawned with mocap, map, controller, driver; lands",
         deadline="stop path <= %.2f m; back <= 12 s in LANDED/LANDING, never TRACK/HOVER; down <= 18 s"
                  % STOP_PATH_MANAGER_KILL_M,
         expect=dict(stop_path_max_m=STOP_PATH_MANAGER_KILL_M, outage_min_z_m=0.6, restart_max_s=12.0,
                     restart_mode_in=["LANDED", "LANDING"], never_after_restart=["TRACK", "HOVER", "TAKING_OFF"],
                     landed_max_s=18.0),
         observe_s=19.0),
    # The fleet node dies: respawned, it launches the drones' part again; the new nodes replace the old
    # ones (same names): the drone's stack restarts and lands it.
    dict(name="process_fleet_kill", fleet="fleet_fault_one.yaml", kill_node="/fleet",
         reaction="fleet node respawned; it relaunches the drone's part, whose new controller and driver land it",
         deadline="back <= 15 s in LANDED/LANDING, never TRACK/HOVER; down <= 20 s",
         expect=dict(restart_max_s=15.0, restart_mode_in=["LANDED", "LANDING"],
                     never_after_restart=["TRACK", "HOVER", "TAKING_OFF"], landed_max_s=20.0),
         observe_s=21.0),
    # The rviz panel closes mid-command: a HOVER request reaches the fleet node and its caller is gone
    # before the answer. The request runs to its end (HOVER for the whole fleet, the panel holds no
    # flight state), the answer is lost, the fleet node serves the next request.
    dict(name="panel_closes_mid_hover", fleet="fleet_fault_one.yaml", abort_mode="HOVER",
         reaction="the request runs to its end (HOVER: holds where it was); the lost answer changes nothing; fleet serves on",
         deadline="stands; stop path <= %.2f m; HOVER at the end; not landed; next request answered" % STOP_PATH_TARGET_HOLD_M,
         expect=dict(stop_path_max_m=STOP_PATH_TARGET_HOLD_M, mode_at_end="HOVER", landed=False,
                     fleet_answers_after=True)),
    dict(name="mocap_jump_0.5m", fleet="fleet_fault_one.yaml", mocap="mocap_jump_drone.yaml",
         reaction="jump gate, then the navdata cross-check declares the offset pose wrong: own hover, LANDING after 3 s",
         deadline="stop path <= %.2f m; LANDING at 3.0-3.5 s" % STOP_PATH_KNOWN_RATE_M,
         expect=dict(stop_path_max_m=STOP_PATH_KNOWN_RATE_M, land_time_min_s=3.0, land_time_max_s=3.5, landed=True,
                     fleet_failsafe_prefixes=["hover:", "land:"])),
]


def yaml_flow(d):
    return "{" + ", ".join("%s: %s" % (k, json.dumps(v) if not isinstance(v, bool) else str(v).lower())
                           for k, v in d.items()) + "}"


def run_row(row, report_dir, log_dir):
    args = ["fault:=%s" % row["name"], "fleet:=%s" % os.path.join(CFG, row["fleet"]),
            "expect:=%s" % yaml_flow(row["expect"]), "report_dir:=%s" % report_dir,
            "observe_s:=%s" % row.get("observe_s", 9.0), "window_s:=%s" % row.get("window_s", 0.0)]
    if row.get("mocap"):
        args.append("mocap_faults:=%s" % os.path.join(CFG, row["mocap"]))
    if row.get("link"):
        args.append("link_faults:=%s" % os.path.join(CFG, row["link"]))
    if row.get("kill_node"):
        args += ["kill_node:=%s" % row["kill_node"], "kill_signal:=%s" % row.get("kill_signal", "KILL")]
    if row.get("abort_mode"):
        args.append("abort_mode:=%s" % row["abort_mode"])
    # fault_row.launch is a launch file with a <test>: rostest runs it like a .test file
    cmd = [sys.executable, os.path.join(HERE, "rostest_isolated.py"), ROW_LAUNCH] + args
    log = os.path.join(log_dir, "fault_%s.log" % row["name"])
    with open(log, "w") as f:
        code = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    path = os.path.join(report_dir, "fault_%s.json" % row["name"])
    measured = {}
    if os.path.exists(path):
        with open(path) as f:
            measured = json.load(f)
    passed = code == 0 and bool(measured) and not measured.get("error")
    return dict(row=row["name"], reaction=row["reaction"], deadline=row["deadline"],
                reported_only=row.get("reported_only", False), measured=measured,
                passed=passed, log=log)


def measured_text(m, expect):
    if not m:
        return "no result (see log)"
    if m.get("error"):
        return "error: " + m["error"]
    parts = []
    if "stop_path_max_m" not in expect and expect:
        pass  # the row is about something else than stopping
    elif m.get("stand_time_s", -1) >= 0:
        parts.append("stop path %.2f m (at %.2f m/s), stood at %.2f s" % (
            m["stop_path_m"], m.get("speed_at_fault_mps", 0), m["stand_time_s"]))
    else:
        parts.append("path %.2f m, never stood" % m.get("stop_path_m", 0))
    parts.append("LANDING at %.2f s" % m["land_time_s"] if m.get("land_time_s", -1) >= 0 else "no LANDING")
    if m.get("landed_time_s", -1) >= 0:
        parts.append("down at %.2f s" % m["landed_time_s"])
    if "min_speed_in_window_mps" in m:
        parts.append("min speed in the fault %.2f m/s" % m["min_speed_in_window_mps"])
    if m.get("killed") and "restart_max_s" in expect:
        parts.append("altitude >= %.2f m while down" % m.get("outage_min_z_m", -1))
        if m.get("restart_time_s", -1) >= 0:
            parts.append("back at %.2f s in %s (then %s), top speed after %.2f m/s" % (
                m["restart_time_s"], m["restart_mode"], "/".join(m["modes_after_restart"]),
                m["max_speed_after_restart_mps"]))
        else:
            parts.append("never came back")
    if "mode_at_end" in m:
        parts.append("%s at the end; fleet answered the next request: %s" % (m["mode_at_end"],
                                                                          "yes" if m.get("fleet_answers_after") else "no"))
    if "final_standoff_error_max_m" in expect:  # only where the drone is meant to be tracking at the end
        parts.append("standoff error %.2f m at the end" % m.get("final_standoff_error_m", -1))
    if "fleet_failsafe_prefixes" in expect:
        rungs = []
        for t, text in m.get("fleet_failsafes", []):  # the first time each rung showed
            if text.split(":")[0] not in [r for _, r in rungs]:
                rungs.append((t, text.split(":")[0]))
        parts.append("/fleet/state: " + (", ".join("%s at %.2f s" % (r, t) for t, r in rungs) or "nothing"))
    return "; ".join(parts)


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--report", default=os.path.join(PKG, "report"))
    parser.add_argument("--only", default="")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--table-only", action="store_true", help="rewrite faults.md from faults.json")
    args = parser.parse_args(argv)
    if args.table_only:
        with open(os.path.join(args.report, "faults.json")) as f:
            return write_table(json.load(f), args.report)
    rows = [r for r in ROWS if not args.only or r["name"] in args.only.split(",")] * args.repeat
    os.makedirs(args.report, exist_ok=True)
    log_dir = os.path.join(args.report, "fault_logs")
    os.makedirs(log_dir, exist_ok=True)
    results, started = [], time.time()
    for i, row in enumerate(rows):
        results.append(run_row(row, args.report, log_dir))
        elapsed = time.time() - started
        left = elapsed / (i + 1) * (len(rows) - i - 1)
        r = results[-1]
        verdict = "reported" if r["reported_only"] else ("pass" if r["passed"] else "FAIL")
        print("[%d/%d] %-24s %-8s %s   (%.0f s elapsed, ~%.0f s left)" % (
            i + 1, len(rows), row["name"], verdict, measured_text(r["measured"], row["expect"]), elapsed, left),
            flush=True)
    with open(os.path.join(args.report, "faults.json"), "w") as f:
        json.dump(results, f, indent=1)
    return write_table(results, args.report)


def write_table(results, report_dir):
    expects = {r["name"]: r["expect"] for r in ROWS}
    lines = ["| fault | expected reaction | deadline | measured (ground truth) | pass |", "|---|---|---|---|---|"]
    for r in results:
        verdict = "reported" if r["reported_only"] else ("yes" if r["passed"] else "**no**")
        lines.append("| %s | %s | %s | %s | %s |" % (r["row"], r["reaction"], r["deadline"],
                                                     measured_text(r["measured"], expects.get(r["row"], {})),
                                                     verdict))
    table = "\n".join(lines)
    with open(os.path.join(report_dir, "faults.md"), "w") as f:
        f.write(table + "\n")
    print("\n" + table)
    failed = [r["row"] for r in results if not r["reported_only"] and not r["passed"]]
    print("\n%d rows, %d failed%s" % (len(results), len(failed), (": " + ", ".join(failed)) if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
