#!/usr/bin/env python3
"""Safety scenarios on the full stack, judged by ground truth (rostest node).

Flies the fleet of the scenario YAML (TAKEOFF, wait for HOVER, TRACK, `duration_s`, LAND) and records
every drone's /sim/<drone>/truth (the emulator's integrated state, not the estimate the controller
flew on). Per scenario: smallest drone separation in the downwash ellipsoid's metric
(|diag(1, 1, h/v) dp| - peer_horizontal_m), smallest hull clearance to every person (the other drones'
targets, vertical cylinders), whether each drone ends within reach_band_m of its standoff circle.
Asserts no contact, every margin kept and every drone arrived; writes <output_dir>/<name>.json.
Optional parameters of ~safety_scenario (the generated scenarios of scripts/full_stack_scenario.py):
people [{name, radius_m}] (default: every target body, person_radius_m), poles [[x, y, r]] (static
vertical cylinders), feasible (false: contact and margin are reported, not asserted), expect_reached
(false: asserts it did not arrive), tracking_altitude_m (arrival also in height, as the core suite),
body_start_s (the people start this long after every drone tracks).
Also measured, per drone, while tracking: the controller's rate (ControllerState messages per second,
longest gap) and the age of each state on arrival here (now - header.stamp, the mocap stamp it was
computed from: an upper bound of the controller's latency, including the hop to this node).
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
        people = self.cfg.get("people")
        if people is None:
            people = [{"name": b["name"], "radius_m": self.cfg["person_radius_m"]} for b in bodies
                      if b.get("role") == "target"]
        self.people = [p["name"] for p in people]
        self.person_radius = {p["name"]: p["radius_m"] for p in people}
        self.state_log = {d["name"]: [] for d in self.drones}  # (arrival, stamp) of TRACK states
        self.trace = {d["name"]: [] for d in self.drones} if os.environ.get("PF_SCENARIO_TRACE") else None
        self.output_dir = rospy.get_param("~output_dir", "/tmp/pf_tracker_report")
        self.lock = threading.Lock()
        self.truth = {n: [] for n in [d["name"] for d in self.drones] + self.people + [d["target"] for d in self.drones]}
        self.modes = {d["name"]: None for d in self.drones}
        self.identifying = {d["name"]: False for d in self.drones}
        self.identification_s = 0.0  # how long this node waited for the flights
        self.settle_s = 0.0           # and then for every drone to come to rest
        self.truth_speed = {}         # latest true horizontal speed per body [m/s]
        self.settle_speeds = []       # the drones' speeds when that wait ended [m/s]
        # each drone's identification flight from its own states: the first with `identifying`, the first after it without
        self.flight = {d["name"]: [None, None] for d in self.drones}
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
        v = msg.twist.twist.linear
        self.truth_speed[name] = math.hypot(v.x, v.y)  # horizontal: the same in any yawed frame
        if not self.recording:
            return
        p = msg.pose.pose.position
        with self.lock:
            self.truth[name].append((msg.header.stamp.to_sec(), p.x, p.y, p.z))

    def on_state(self, msg, name):
        self.modes[name] = msg.mode
        self.identifying[name] = msg.identifying
        flight = self.flight[name]
        if msg.identifying and flight[0] is None:
            flight[0] = msg.header.stamp.to_sec()
        elif not msg.identifying and flight[0] is not None and flight[1] is None:
            flight[1] = msg.header.stamp.to_sec()
        if self.recording and msg.mode == TRACK:
            with self.lock:
                self.state_log[name].append((rospy.get_time(), msg.header.stamp.to_sec()))
                if self.trace is not None:  # PF_SCENARIO_TRACE=1: every state's velocities, for a diagnosis
                    self.trace[name].append([round(msg.header.stamp.to_sec(), 3), round(msg.v_desired.x, 3),
                                             round(msg.v_desired.y, 3), round(msg.v_command.x, 3),
                                             round(msg.v_command.y, 3), msg.safety_status, msg.safety_worst,
                                             round(msg.safety_worst_distance_m, 3)])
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

    def wait_identification(self, timeout_s=25.0):
        """Until no drone flies its identification manoeuvre any more (as an operator starts TRACK)."""
        start = rospy.get_time()
        rospy.sleep(0.3)
        while not rospy.is_shutdown() and rospy.get_time() - start < timeout_s:
            if not any(self.identifying.values()):
                break
            rospy.sleep(0.1)
        self.identification_s = rospy.get_time() - start

    def wait_settled(self):
        """Until every drone is back at rest after its identification flight (scripts/rest_wait.py):
        TRACK starts from rest, as an operator would start it."""
        import rest_wait  # scripts/

        def speeds():
            return [self.truth_speed.get(d["name"], float("inf")) for d in self.drones]

        self.settle_s, self.settle_speeds = rest_wait.wait_until_at_rest(speeds)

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
        # Judged from here on: the identification flight each `model` drone makes after takeoff
        # (identify_after_takeoff) is flight too, among the same obstacles and neighbours.
        self.recording = True
        self.wait_identification()
        self.wait_settled()
        if not self.until("TRACK", TRACK, 10.0):
            return {"error": "TRACK refused: modes %s" % self.modes}
        self.track_start = rospy.get_time()
        delay = self.cfg.get("body_start_s", 0.0)
        if delay > 0.0:
            rospy.sleep(delay)
        self.start_targets()
        rospy.sleep(self.cfg["duration_s"] - delay)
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
            states = {n: list(v) for n, v in self.state_log.items()}
        res = {"name": c["name"], "layer": "full stack", "samples": {n: len(v) for n, v in truth.items()},
               "safety_status_counts": self.safety, "drones": len(names),
               "feasible": c.get("feasible", True), "expect_reached": c.get("expect_reached", True),
               "duration_s": c["duration_s"], "identification_wait_s": round(self.identification_s, 2),
               "settle_wait_s": round(self.settle_s, 2),
               "settle_speeds_mps": [round(v, 3) for v in self.settle_speeds],
               "identification_flight_s": round(max([f[1] - f[0] for f in self.flight.values()
                                                     if f[0] is not None and f[1] is not None] or [0.0]), 2)}
        res["infeasible_steps"] = sum(v.get("infeasible", 0) for v in self.safety.values())
        res["controller"] = self.controller_timing(states)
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
                    min_person = min(min_person, math.hypot(pa[1] - pb[1], pa[2] - pb[2]) - self.person_radius[person]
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
        for (px, py, pr) in c.get("poles", []):
            for d in self.drones:
                for (_, x, y, _) in truth[d["name"]]:
                    min_static = min(min_static, math.hypot(x - px, y - py) - pr - c["hull_radius_m"])
        res["min_static_clearance_m"] = min_static if math.isfinite(min_static) else None
        alt = c.get("tracking_altitude_m")

        def goal_error(p, t):
            e = abs(math.hypot(p[1] - t[1], p[2] - t[2]) - c["standoff_m"])
            return e if alt is None else math.hypot(e, p[3] - alt)

        reached, last_outside, final_error = {}, self.track_start, {}
        for d in self.drones:
            tgt = truth.get(d["target"])
            if not tgt or not truth[d["name"]]:
                reached[d["name"]] = False
                continue
            final_error[d["name"]] = [round(goal_error(truth[d["name"]][-1], tgt[-1]), 3),
                                      round(truth[d["name"]][-1][3], 3)]  # [goal error, height] [m]
            reached[d["name"]] = final_error[d["name"]][0] <= c["reach_band_m"]
            for pa, pb in pairs(truth[d["name"]], tgt):
                if goal_error(pa, pb) > c["reach_band_m"]:
                    last_outside = max(last_outside, pa[0])
        res["reached"] = reached
        res["final_goal_error_and_height_m"] = final_error
        res["all_reached"] = all(reached.values()) and bool(reached)
        res["reach_time_s"] = (last_outside - self.track_start) if res["all_reached"] else None
        res["contact"] = (min_ell < 0.0) or (min_person < 0.0) or (min_static < 0.0)
        res["margin_kept"] = (min_ell >= c["peer_margin_m"] and min_person >= c["body_margin_m"]
                              and min_static >= c.get("static_margin_m", 0.5))
        # x-y paths every ~0.1 s for the plot of `make scenarios`
        def thin(samples):
            out, last = [], -1e9
            for (t, x, y, _) in samples:
                if t - last >= 0.1:
                    out.append([round(x, 3), round(y, 3)])
                    last = t
            return out
        res["paths"] = [thin(truth[n]) for n in names]
        if self.trace is not None:
            res["trace"] = {"t0": self.track_start, "states": self.trace,
                            "truth": {n: [[round(t, 3), round(x, 3), round(y, 3)] for (t, x, y, _) in v]
                                      for n, v in truth.items()}}
        res["body_paths"] = [thin(truth[p]) for p in self.people]
        # the margins are asserted only where the scenario is physically feasible (scenario_check.py doc)
        res["verdict"] = self.problems(res)
        os.makedirs(self.output_dir, exist_ok=True)
        with open(os.path.join(self.output_dir, c["name"] + ".json"), "w") as f:
            json.dump(res, f, indent=1)
        rospy.loginfo("%s: %s", c["name"], json.dumps({k: v for k, v in res.items() if "paths" not in k}))
        return res


    @staticmethod
    def controller_timing(states):
        """Per drone: TRACK states per second, longest gap, and their age on arrival (p50, p99, max) [s]."""
        out = {}
        for n, log in states.items():
            if len(log) < 2:
                out[n] = {"rate_hz": 0.0, "max_gap_s": None, "age_p50_s": None, "age_p99_s": None, "age_max_s": None}
                continue
            arrivals = [a for a, _ in log]
            ages = sorted(a - st for a, st in log)
            gaps = [b - a for a, b in zip(arrivals, arrivals[1:])]
            out[n] = {"rate_hz": (len(log) - 1) / (arrivals[-1] - arrivals[0]), "max_gap_s": max(gaps),
                      "age_p50_s": ages[len(ages) // 2], "age_p99_s": ages[min(len(ages) - 1, int(0.99 * len(ages)))],
                      "age_max_s": ages[-1]}
        return out

    @staticmethod
    def problems(res):
        p = []
        if res["feasible"]:
            if res["contact"]:
                p.append("contact")
            elif not res["margin_kept"]:
                p.append("margin entered")
        if res["expect_reached"] and not res["all_reached"]:
            p.append("not reached: " + ", ".join(n for n, ok in sorted(res["reached"].items()) if not ok))
        if not res["expect_reached"] and res["all_reached"]:
            p.append("reached though it is not expected to")
        return p


class SafetyScenarioTest(unittest.TestCase):
    def test_scenario(self):
        res = Scenario().run()
        self.assertNotIn("error", res, res.get("error"))
        for n, count in res["samples"].items():
            self.assertGreater(count, 100, "too few ground-truth samples of %s" % n)
        if res["feasible"]:
            self.assertFalse(res["contact"], res)
            self.assertTrue(res["margin_kept"], res)
        if res["expect_reached"]:
            for n, ok in res["reached"].items():
                self.assertTrue(ok, "%s did not arrive: %s" % (n, res))
        else:
            self.assertFalse(res["all_reached"], "arrived though it is not expected to: %s" % res)


def main():
    rospy.init_node("scenario_check")
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import junit_unittest  # scripts/: records skips and fixture errors truthfully
    junit_unittest.rosrun("pf_tracker", rospy.get_param("~safety_scenario/name", "safety_scenario"),
                          SafetyScenarioTest, sys.argv)


if __name__ == "__main__":
    main()
