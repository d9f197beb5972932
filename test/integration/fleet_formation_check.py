#!/usr/bin/env python3
"""rostest node of fleet_formation.test: three drones in a formation follow the walking person at
120 deg (config/fleet_formation.yaml), judged by ground truth (/sim/<name>/truth): each drone's
distance to its slot, the ring's spacing, the drones' separation and their distance to the person on
every sample; then drone3 leaves (it lands, the other two re-space to 180 deg) and joins again (takes off,
120 deg). Figures go to the log and to ~report (JSON) when set."""
import json
import math
import os
import sys
import threading
import time
import unittest

import rospy
from nav_msgs.msg import Odometry
from pf_tracker.msg import ControllerState, FleetState
from pf_tracker.srv import FleetMembership, SetMode

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import junit_unittest  # noqa: E402

DRONES = ("drone1", "drone2", "drone3")
TARGET = "person"
RADIUS_M = 1.5
# Separation: the safety filter keeps peers peer_horizontal_m (0.6) + peer_margin_m (0.2) apart
MIN_SEPARATION_M = 0.8
# The person: keep-out 0.7 m (controller target_keepout_m)
MIN_TARGET_DISTANCE_M = 0.7


def bearing(p, c):
    return math.degrees(math.atan2(p[1] - c[1], p[0] - c[0]))


def spacing_error_deg(points, centre):
    b = sorted(bearing(p, centre) for p in points)
    ideal = 360.0 / len(b)
    gaps = [b[k + 1] - b[k] for k in range(len(b) - 1)] + [b[0] + 360.0 - b[-1]]
    return max(abs(g - ideal) for g in gaps)


class Window:
    """Figures over the samples of one phase."""

    def __init__(self):
        self.slot_sq, self.slot_n, self.slot_max = 0.0, 0, 0.0
        self.radius_max, self.spacing_max = 0.0, 0.0
        self.spacing = []
        self.samples = 0

    def as_dict(self):
        return {"slot_error_rms_m": math.sqrt(self.slot_sq / self.slot_n) if self.slot_n else None,
                "slot_error_max_m": self.slot_max, "radius_error_max_m": self.radius_max,
                "spacing_error_max_deg": self.spacing_max,
                "spacing_error_median_deg": sorted(self.spacing)[len(self.spacing) // 2] if self.spacing else None,
                "samples": self.samples}


class FormationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("formation_check")
        cls.lock = threading.Lock()
        cls.truth, cls.slots, cls.modes = {}, {}, {}
        cls.identifying, cls.speed = {}, {}
        cls.window, cls.members = None, list(DRONES)
        cls.min_separation, cls.min_target_distance = float("inf"), float("inf")
        cls.separation_samples, cls.person_path, cls.last_person = 0, 0.0, None
        cls.judging_safety = False
        cls.started, cls.phase, cls.min_target_where = time.time(), "start", ""
        cls.fleet_state = None
        rospy.Subscriber("/fleet/state", FleetState, cls.on_fleet, queue_size=5)
        for name in DRONES + (TARGET,):
            rospy.Subscriber("/sim/%s/truth" % name, Odometry, cls.on_truth, callback_args=name, queue_size=200)
        for name in DRONES:
            rospy.Subscriber("/%s/formation/slot" % name, Odometry, cls.on_slot, callback_args=name, queue_size=20)
            rospy.Subscriber("/%s/controller/state" % name, ControllerState, cls.on_state, callback_args=name)
        rospy.wait_for_service("/fleet/set_mode", timeout=60.0)
        rospy.wait_for_service("/fleet/leave", timeout=30.0)
        cls.set_mode = rospy.ServiceProxy("/fleet/set_mode", SetMode)
        cls.leave = rospy.ServiceProxy("/fleet/leave", FleetMembership)
        cls.join = rospy.ServiceProxy("/fleet/join", FleetMembership)

    @classmethod
    def on_fleet(cls, msg):
        with cls.lock:
            cls.fleet_state = msg

    @classmethod
    def on_state(cls, msg, name):
        with cls.lock:
            cls.modes[name] = msg.mode_name
            cls.identifying[name] = msg.identifying

    @classmethod
    def on_slot(cls, msg, name):
        p = msg.pose.pose.position
        with cls.lock:
            cls.slots[name] = None if msg.child_frame_id == "left" else (p.x, p.y, p.z)

    @classmethod
    def on_truth(cls, msg, name):
        p = msg.pose.pose.position
        v = msg.twist.twist.linear
        with cls.lock:
            cls.truth[name] = (p.x, p.y, p.z)
            cls.speed[name] = math.hypot(v.x, v.y)
            if name == TARGET:
                if cls.last_person is not None and cls.judging_safety:
                    cls.person_path += math.hypot(p.x - cls.last_person[0], p.y - cls.last_person[1])
                cls.last_person = (p.x, p.y)
                return
            if not cls.judging_safety or TARGET not in cls.truth or any(d not in cls.truth for d in DRONES):
                return
            # every drone sample: separation to every other drone, distance to the person
            me = cls.truth[name]
            for other in DRONES:
                if other != name:
                    cls.min_separation = min(cls.min_separation, math.dist(me, cls.truth[other]))
            person = cls.truth[TARGET]
            if cls.modes.get(name) == "TRACK":  # a landed leaver is walked past on the floor: not a flight
                d = math.hypot(me[0] - person[0], me[1] - person[1])
                if d < cls.min_target_distance:
                    cls.min_target_distance = d
                    cls.min_target_where = "%s at z %.2f m, %.1f s into the check, phase %s" % (
                        name, me[2], time.time() - cls.started, cls.phase)
            cls.separation_samples += 1
            w = cls.window
            if w is None or name not in cls.members:
                return
            slot = cls.slots.get(name)
            if slot is not None:
                e = math.dist(me, slot)
                w.slot_sq += e * e
                w.slot_n += 1
                w.slot_max = max(w.slot_max, e)
            w.radius_max = max(w.radius_max, abs(math.hypot(me[0] - person[0], me[1] - person[1]) - RADIUS_M))
            e = spacing_error_deg([cls.truth[m] for m in cls.members], person)
            w.spacing_max = max(w.spacing_max, e)
            w.spacing.append(e)
            w.samples += 1

    def wait(self, predicate, timeout_s):
        end = time.time() + timeout_s
        while time.time() < end:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.05)
        with self.lock:
            return predicate()

    def judge(self, seconds):
        with self.lock:
            type(self).window = Window()
        time.sleep(seconds)
        with self.lock:
            w, type(self).window = self.window, None
        return w

    def test_formation_follows_the_person_with_leave_and_join(self):
        self.assertTrue(self.wait(lambda: all(d in self.truth for d in DRONES + (TARGET,)), 30.0), "no truth")
        self.assertTrue(self.wait(lambda: self.fleet_state is not None and len(self.fleet_state.drones) == 3 and all(
            m.present and m.link_state == "OK" for m in self.fleet_state.drones), 40.0), str(self.fleet_state))
        r = self.set_mode("TAKEOFF")
        self.assertTrue(r.success, r.message)
        self.assertTrue(self.wait(lambda: all(self.modes.get(d) == "HOVER" for d in DRONES), 25.0), str(self.modes))
        # As an operator starts it (and the experiments do, scripts/metrics_node.py): after every drone's
        # identification flight, with the drones back at rest. TRACK straight after HOVER cut the flights
        # short, the identified constants then took over mid-formation, and a CI run's slot error peaked
        # at 0.62 m (0.6 asked).
        time.sleep(0.5)
        self.assertTrue(self.wait(lambda: not any(self.identifying.get(d, True) for d in DRONES), 25.0),
                        "identification flights: %s" % self.identifying)
        self.wait(lambda: all(self.speed.get(d, 1.0) < 0.1 for d in DRONES), 8.0)
        time.sleep(1.0)
        r = self.set_mode("TRACK")
        self.assertTrue(r.success, r.message)
        with self.lock:
            type(self).judging_safety = True
        report = {}
        time.sleep(12.0)  # the drones fly to their slots
        w = self.judge(15.0)
        report["three"] = w.as_dict()
        rospy.loginfo("formation of three: %s", report["three"])
        self.assertGreater(w.samples, 500)
        self.assertLess(w.as_dict()["slot_error_rms_m"], 0.25, report)
        self.assertLess(w.slot_max, 0.6, report)
        self.assertLess(w.spacing_max, 30.0, report)
        self.assertLess(w.radius_max, 0.6, report)

        type(self).phase = "leave"
        r = self.leave("drone3", "")
        self.assertTrue(r.success, r.message)
        with self.lock:
            type(self).members = ["drone1", "drone2"]
        self.assertTrue(self.wait(lambda: self.modes.get("drone3") in ("LANDING", "LANDED"), 3.0), str(self.modes))
        time.sleep(12.0)
        w = self.judge(5.0)
        report["two_after_leave"] = w.as_dict()
        with self.lock:  # the re-assignment itself: the two published slots are 180 deg apart
            slot_gap = abs(bearing(self.slots["drone1"], self.truth[TARGET]) - bearing(self.slots["drone2"], self.truth[TARGET]))
        report["two_after_leave"]["slot_bearing_gap_deg"] = slot_gap
        rospy.loginfo("after drone3 left: %s", report["two_after_leave"])
        self.assertLess(abs(slot_gap % 360.0 - 180.0), 5.0, report)
        # the flight: drone3 on the floor is still a drone for the map, so the field pushes the ring off
        # it when the person walks past (max reported, median asserted)
        self.assertLess(w.as_dict()["spacing_error_median_deg"], 20.0, report)
        self.assertEqual(self.modes.get("drone3"), "LANDED")

        type(self).phase = "join"
        r = self.join("drone3", "")  # takes off, gets a slot, TRACK (the call returns once it tracks)
        self.assertTrue(r.success, r.message)
        with self.lock:
            type(self).members = list(DRONES)
        self.assertTrue(self.wait(lambda: self.modes.get("drone3") == "TRACK", 3.0), str(self.modes))
        time.sleep(12.0)
        w = self.judge(5.0)
        report["three_after_join"] = w.as_dict()
        rospy.loginfo("after drone3 joined: %s", report["three_after_join"])
        self.assertLess(w.as_dict()["spacing_error_median_deg"], 20.0, report)
        self.assertLess(w.spacing_max, 30.0, report)
        self.assertLess(w.as_dict()["slot_error_rms_m"], 0.3, report)

        with self.lock:
            type(self).judging_safety = False
            report.update(min_separation_m=self.min_separation, min_target_distance_m=self.min_target_distance,
                          min_target_where=self.min_target_where,
                          safety_samples=self.separation_samples, person_path_m=self.person_path)
        rospy.loginfo("formation safety: %s", report)
        out = rospy.get_param("~report", "")
        if out:
            with open(out, "w") as f:
                json.dump(report, f, indent=2)
        self.set_mode("LAND")
        self.assertGreater(self.person_path, 15.0, "the person must walk for the test to mean anything")
        self.assertGreater(self.separation_samples, 5000)
        self.assertGreaterEqual(self.min_separation, MIN_SEPARATION_M, report)
        self.assertGreaterEqual(self.min_target_distance, MIN_TARGET_DISTANCE_M, report)


if __name__ == "__main__":
    junit_unittest.rosrun("pf_tracker", "fleet_formation", FormationTest, sys.argv)
