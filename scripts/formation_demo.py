#!/usr/bin/env python3
"""Flies the formation demo on a running stack (full_stack.launch fleet:=config/fleet_formation.yaml)
and plots it from ground truth: TAKEOFF, TRACK, settle, then records /sim/<name>/truth of the drones
and the person and each drone's /<drone>/formation/slot; drone3 leaves half-way and joins again
(--no-leave-join: not); LAND. Writes <report>/formation.png (paths, slot error, ring spacing,
separation over time) and formation.json.

    scripts/formation_demo.py --report report [--duration 60] [--settle 12]
"""
import argparse
import json
import math
import os
import sys
import threading
import time

import rospy
from nav_msgs.msg import Odometry
from pf_tracker.msg import ControllerState
from pf_tracker.srv import FleetMembership, SetMode

DRONES = ("drone1", "drone2", "drone3")
TARGET = "person"


class Recorder:
    def __init__(self):
        self.lock = threading.Lock()
        self.truth, self.slots, self.modes = {}, {}, {}
        self.recording = False
        self.t0 = None
        self.rows = []  # (t, {name: (x, y, z)}, {drone: slot or None}, members)
        self.members = list(DRONES)
        for n in DRONES + (TARGET,):
            rospy.Subscriber("/sim/%s/truth" % n, Odometry, self.on_truth, callback_args=n, queue_size=200)
        for n in DRONES:
            rospy.Subscriber("/%s/formation/slot" % n, Odometry, self.on_slot, callback_args=n, queue_size=20)
            rospy.Subscriber("/%s/controller/state" % n, ControllerState, self.on_state, callback_args=n)

    def on_state(self, msg, n):
        with self.lock:
            self.modes[n] = msg.mode_name

    def on_slot(self, msg, n):
        p = msg.pose.pose.position
        with self.lock:
            self.slots[n] = None if msg.child_frame_id == "left" else (p.x, p.y, p.z)

    def on_truth(self, msg, n):
        p = msg.pose.pose.position
        with self.lock:
            self.truth[n] = (p.x, p.y, p.z)
            if self.recording and n == TARGET and all(d in self.truth for d in DRONES):
                t = msg.header.stamp.to_sec()
                self.t0 = self.t0 if self.t0 is not None else t
                self.rows.append((t - self.t0, dict(self.truth), dict(self.slots), list(self.members)))


def wait_for(rec, predicate, timeout_s):
    end = time.time() + timeout_s
    while time.time() < end:
        with rec.lock:
            if predicate():
                return True
        time.sleep(0.1)
    return False


def figures(rows):
    out = {"t": [], "slot_error": {d: [] for d in DRONES}, "spacing_error": [], "min_separation": [],
           "members": []}
    for t, truth, slots, members in rows:
        person = truth[TARGET]
        out["t"].append(t)
        for d in DRONES:
            s = slots.get(d) if d in members else None
            out["slot_error"][d].append(math.dist(truth[d], s) if s else float("nan"))
        b = sorted(math.degrees(math.atan2(truth[m][1] - person[1], truth[m][0] - person[0])) for m in members)
        gaps = [b[k + 1] - b[k] for k in range(len(b) - 1)] + [b[0] + 360.0 - b[-1]]
        out["spacing_error"].append(max(abs(g - 360.0 / len(b)) for g in gaps))
        out["min_separation"].append(min(math.dist(truth[a], truth[c]) for i, a in enumerate(DRONES)
                                         for c in DRONES[i + 1:]))
        out["members"].append(len(members))
    return out


def plot(rows, fig_data, events, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(13, 8))
    ax = fig.add_subplot(1, 2, 1)
    colours = {"drone1": "tab:blue", "drone2": "tab:orange", "drone3": "tab:purple"}
    ax.plot([r[1][TARGET][0] for r in rows], [r[1][TARGET][1] for r in rows], color="tab:green", lw=2, label="person")
    for d in DRONES:
        ax.plot([r[1][d][0] for r in rows], [r[1][d][1] for r in rows], color=colours[d], lw=1, label=d)
    for k in range(0, len(rows), max(1, len(rows) // 8)):  # snapshots of the ring
        t, truth, _, members = rows[k]
        xs = [truth[m][0] for m in members] + [truth[members[0]][0]]
        ys = [truth[m][1] for m in members] + [truth[members[0]][1]]
        ax.plot(xs, ys, color="grey", lw=0.6, alpha=0.6)
        ax.plot(truth[TARGET][0], truth[TARGET][1], "o", color="tab:green", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("ground truth paths (grey: the ring at 8 instants)")
    ax.legend(loc="upper right", fontsize=8)
    t = fig_data["t"]
    a1 = fig.add_subplot(3, 2, 2)
    for d in DRONES:
        a1.plot(t, fig_data["slot_error"][d], color=colours[d], lw=1, label=d)
    a1.set_ylabel("distance to slot [m]")
    a1.legend(fontsize=8)
    a2 = fig.add_subplot(3, 2, 4)
    a2.plot(t, fig_data["spacing_error"], color="k", lw=1)
    a2.set_ylabel("ring spacing error [deg]")
    a3 = fig.add_subplot(3, 2, 6)
    a3.plot(t, fig_data["min_separation"], color="k", lw=1, label="closest two drones")
    a3.axhline(0.8, color="r", ls="--", lw=1, label="bound 0.8 m")
    a3.set_ylabel("separation [m]")
    a3.set_xlabel("t [s]")
    a3.legend(fontsize=8)
    for a in (a1, a2, a3):
        for te, label in events:
            a.axvline(te, color="grey", ls=":")
            a.text(te, a.get_ylim()[1], label, fontsize=7, va="top")
    fig.suptitle("formation of 3 around the walking person (120 deg; drone3 leaves and joins)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--report", default="report")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--settle", type=float, default=12.0)
    ap.add_argument("--no-leave-join", action="store_true")
    args = ap.parse_args(rospy.myargv()[1:])
    rospy.init_node("formation_demo", anonymous=True)
    rec = Recorder()
    rospy.wait_for_service("/fleet/set_mode", timeout=60.0)
    set_mode = rospy.ServiceProxy("/fleet/set_mode", SetMode)
    leave = rospy.ServiceProxy("/fleet/leave", FleetMembership)
    join = rospy.ServiceProxy("/fleet/join", FleetMembership)
    if not wait_for(rec, lambda: all(d in rec.truth for d in DRONES + (TARGET,)), 30.0):
        sys.exit("formation_demo: no ground truth")
    for _ in range(5):
        if set_mode("TAKEOFF").success:
            break
        time.sleep(2.0)
    if not wait_for(rec, lambda: all(rec.modes.get(d) == "HOVER" for d in DRONES), 30.0):
        sys.exit("formation_demo: not every drone hovers: %s" % rec.modes)
    r = set_mode("TRACK")
    if not r.success:
        sys.exit("formation_demo: TRACK refused: %s" % r.message)
    time.sleep(args.settle)
    with rec.lock:
        rec.recording = True
    events = []
    start = time.time()
    if not args.no_leave_join:
        time.sleep(args.duration * 0.4)
        print("formation_demo: %s" % leave("drone3", "").message)
        with rec.lock:
            rec.members = ["drone1", "drone2"]
            events.append((rec.rows[-1][0] if rec.rows else 0.0, "drone3 leaves"))
        time.sleep(args.duration * 0.3)
        print("formation_demo: %s" % join("drone3", "").message)
        with rec.lock:
            rec.members = list(DRONES)
            events.append((rec.rows[-1][0] if rec.rows else 0.0, "drone3 joins"))
    time.sleep(max(0.0, args.duration - (time.time() - start)))
    with rec.lock:
        rec.recording = False
        rows = list(rec.rows)
    set_mode("LAND")
    data = figures(rows)
    os.makedirs(args.report, exist_ok=True)
    summary = {
        "samples": len(rows), "duration_s": rows[-1][0] if rows else 0.0,
        "min_separation_m": min(data["min_separation"]),
        "slot_error_rms_m": {d: math.sqrt(sum(e * e for e in v if e == e) / max(1, sum(1 for e in v if e == e)))
                             for d, v in data["slot_error"].items()},
        "spacing_error_max_deg_three": max((e for e, m in zip(data["spacing_error"], data["members"]) if m == 3),
                                           default=None),
        "events": events, "judged_by": "ground truth (/sim/<name>/truth)",
    }
    with open(os.path.join(args.report, "formation.json"), "w") as f:
        json.dump(summary, f, indent=2)
    plot(rows, data, events, os.path.join(args.report, "formation.png"))
    print("formation_demo: %s" % json.dumps(summary))
    print("formation_demo: wrote %s" % os.path.join(args.report, "formation.png"))


if __name__ == "__main__":
    main()
