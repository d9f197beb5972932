#!/usr/bin/env python3
"""Safety scenarios on the full stack, judged by ground truth (rostest node).

Flies the fleet of the scenario YAML (TAKEOFF, wait for HOVER, TRACK, `duration_s`, LAND) and records
every drone's /sim/<drone>/truth (the emulator's integrated state, not the estimate the controller
flew on). Per scenario: smallest drone separation in the downwash ellipsoid's metric
(|diag(1, 1, h/v) dp| - peer_horizontal_m), smallest hull clearance to every person (the other drones'
targets, vertical cylinders), whether each drone ends within reach_band_m of its standoff circle.
Asserts no contact, every margin kept and every drone arrived; writes <output_dir>/<name>.json.
(The core-only suite is `make scenarios`; this one runs the real pipeline over UDP.)
"""
import json
import math
import os
import sys
import threading
import unittest

import rospy
from nav_msgs.msg import Odometry

from pf_tracker.msg import ControllerState
from pf_tracker.srv import SetMode

HOVER, TRACK = 2, 3


class Scenario:
    def __init__(self):
        self.cfg = rospy.get_param("~safety_scenario")
        self.drones = rospy.get_param("~drones")
        bodies = rospy.get_param("~bodies", [])
        # every target body is a person: an obstacle for every drone except the one tracking it
        self.people = [b["name"] for b in bodies if b.get("role") == "target"]
        self.output_dir = rospy.get_param("~output_dir", "/tmp/pf_tracker_report")
        self.lock = threading.Lock()
        self.truth = {n: [] for n in [d["name"] for d in self.drones] + self.people}
        self.modes = {d["name"]: None for d in self.drones}
        self.safety = {d["name"]: {} for d in self.drones}
        self.recording = False
        self.subs = []
        for n in self.truth:
            self.subs.append(rospy.Subscriber("/sim/%s/truth" % n, Odometry, self.on_truth, n, queue_size=50))
        for d in self.drones:
            n = d["name"]
            self.subs.append(rospy.Subscriber("/%s/controller/state" % n, ControllerState, self.on_state, n,
                                              queue_size=50))

    def on_truth(self, msg, name):
        if not self.recording:
            return
        p = msg.pose.pose.position
        with self.lock:
            self.truth[name].append((msg.header.stamp.to_sec(), p.x, p.y, p.z))

    def on_state(self, msg, name):
        self.modes[name] = msg.mode
        if self.recording and msg.safety_status:
            with self.lock:
                self.safety[name][msg.safety_status] = self.safety[name].get(msg.safety_status, 0) + 1

    def set_mode(self, name, mode):
        srv = "/%s/controller/set_mode" % name
        rospy.wait_for_service(srv, timeout=60.0)
        return rospy.ServiceProxy(srv, SetMode)(mode)

    def until(self, mode_name, wanted, timeout_s):
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown() and rospy.get_time() < deadline:
            pending = [d["name"] for d in self.drones if self.modes[d["name"]] != wanted]
            if not pending:
                return True
            for n in pending:
                self.set_mode(n, mode_name)
            rospy.sleep(2.0 if mode_name == "TAKEOFF" else 0.5)
        return False

    def start_targets(self):
        """The people start walking (from the beginning of their trajectories) once every drone tracks."""
        from pf_tracker.srv import TargetControl
        rospy.wait_for_service("/target_sim/control", timeout=10.0)
        control = rospy.ServiceProxy("/target_sim/control", TargetControl)
        control(command=TargetControl._request_class.RESET, name="")
        control(command=TargetControl._request_class.START, name="")

    def run(self):
        if not self.until("TAKEOFF", HOVER, 60.0):
            return {"error": "takeoff failed: modes %s" % self.modes}
        rospy.sleep(1.0)
        self.recording = True
        if not self.until("TRACK", TRACK, 10.0):
            return {"error": "TRACK refused: modes %s" % self.modes}
        self.start_targets()
        rospy.sleep(self.cfg["duration_s"])
        self.recording = False
        for d in self.drones:
            self.set_mode(d["name"], "LAND")
        return self.judge()

    def judge(self):
        c = self.cfg
        s = c["peer_horizontal_m"] / c["peer_vertical_m"]
        names = [d["name"] for d in self.drones]
        with self.lock:
            truth = {n: list(v) for n, v in self.truth.items()}
        res = {"name": c["name"], "layer": "full stack", "samples": {n: len(v) for n, v in truth.items()},
               "safety_status_counts": self.safety}
        def pairs(sa, sb):
            """(a, b) samples nearest in time (truth comes at the emulator's / target_sim's rate)."""
            k = 0
            for pa in sa:
                while k + 1 < len(sb) and abs(sb[k + 1][0] - pa[0]) <= abs(sb[k][0] - pa[0]):
                    k += 1
                if sb and abs(sb[k][0] - pa[0]) <= 0.05:
                    yield pa, sb[k]

        min_ell, min_center = float("inf"), float("inf")
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                for pa, pb in pairs(truth[a], truth[b]):
                    dx, dy, dz = pa[1] - pb[1], pa[2] - pb[2], pa[3] - pb[3]
                    min_center = min(min_center, math.sqrt(dx * dx + dy * dy + dz * dz))
                    min_ell = min(min_ell, math.sqrt(dx * dx + dy * dy + (s * dz) ** 2) - c["peer_horizontal_m"])
        res["min_peer_ellipsoid_m"] = min_ell if math.isfinite(min_ell) else None
        res["min_peer_center_m"] = min_center if math.isfinite(min_center) else None
        min_person = float("inf")
        for d in self.drones:
            for person in self.people:
                if person == d["target"]:
                    continue  # its own target: the standoff and the keep-out hold it off
                for pa, pb in pairs(truth[d["name"]], truth[person]):
                    min_person = min(min_person, math.hypot(pa[1] - pb[1], pa[2] - pb[2]) - c["person_radius_m"]
                                     - c["hull_radius_m"])
        res["min_person_clearance_m"] = min_person if math.isfinite(min_person) else None
        # the map's boxes (vertical, [x0, y0, x1, y1]): hull clearance from every ground-truth sample
        min_static = float("inf")
        for (x0, y0, x1, y1) in c.get("boxes", []):
            for d in self.drones:
                for (_, x, y, _) in truth[d["name"]]:
                    dx, dy = max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)
                    inside = dx == 0.0 and dy == 0.0
                    dist = -min(x - x0, x1 - x, y - y0, y1 - y) if inside else math.hypot(dx, dy)
                    min_static = min(min_static, dist - c["hull_radius_m"])
        res["min_static_clearance_m"] = min_static if math.isfinite(min_static) else None
        reached = {}
        for d in self.drones:
            tgt = truth.get(d["target"])
            if not tgt or not truth[d["name"]]:
                reached[d["name"]] = False
                continue
            _, x, y, _ = truth[d["name"]][-1]
            _, tx, ty, _ = tgt[-1]
            reached[d["name"]] = abs(math.hypot(x - tx, y - ty) - c["standoff_m"]) <= c["reach_band_m"]
        res["reached"] = reached
        res["contact"] = (min_ell < 0.0) or (min_person < 0.0) or (min_static < 0.0)
        res["margin_kept"] = (min_ell >= c["peer_margin_m"] and min_person >= c["body_margin_m"]
                              and min_static >= c.get("static_margin_m", 0.5))
        os.makedirs(self.output_dir, exist_ok=True)
        with open(os.path.join(self.output_dir, c["name"] + ".json"), "w") as f:
            json.dump(res, f, indent=1)
        rospy.loginfo("%s: %s", c["name"], json.dumps(res))
        return res


class SafetyScenarioTest(unittest.TestCase):
    def test_scenario(self):
        res = Scenario().run()
        self.assertNotIn("error", res, res.get("error"))
        for n, count in res["samples"].items():
            self.assertGreater(count, 100, "too few ground-truth samples of %s" % n)
        self.assertFalse(res["contact"], res)
        self.assertTrue(res["margin_kept"], res)
        for n, ok in res["reached"].items():
            self.assertTrue(ok, "%s did not arrive: %s" % (n, res))


def main():
    rospy.init_node("scenario_check")
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import junit_unittest  # scripts/: records skips and fixture errors truthfully
    junit_unittest.rosrun("pf_tracker", rospy.get_param("~safety_scenario/name", "safety_scenario"),
                          SafetyScenarioTest, sys.argv)


if __name__ == "__main__":
    main()
