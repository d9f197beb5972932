#!/usr/bin/env python3
"""rostest node of fleet_transaction.test: /fleet/set_mode is one transaction, /fleet/state reports
who is in the fleet. Drones fa, fb (emulated), fc (no drone answers its driver)."""
import os
import sys
import threading
import time
import unittest

import rospy
from pf_tracker.msg import ControllerState, FleetState
from pf_tracker.srv import SetMode

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import junit_unittest  # noqa: E402


class FleetTransactionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fleet_check")
        cls.lock = threading.Lock()
        cls.fleet_state = None
        cls.modes = {}
        rospy.Subscriber("/fleet/state", FleetState, cls.on_fleet, queue_size=5)
        for name in ("fa", "fb", "fc"):
            rospy.Subscriber("/%s/controller/state" % name, ControllerState, cls.on_state, callback_args=name)
        rospy.wait_for_service("/fleet/set_mode", timeout=30.0)
        cls.set_mode = rospy.ServiceProxy("/fleet/set_mode", SetMode)

    @classmethod
    def on_fleet(cls, msg):
        with cls.lock:
            cls.fleet_state = msg

    @classmethod
    def on_state(cls, msg, name):
        with cls.lock:
            cls.modes[name] = msg.mode_name

    def wait(self, predicate, timeout_s):
        end = time.time() + timeout_s
        while time.time() < end:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.05)
        with self.lock:
            return predicate()

    def members(self):
        return {m.name: m for m in self.fleet_state.drones} if self.fleet_state else {}

    def test_transactions(self):
        # 1. fc never has navdata: reported absent with the reason, fa and fb present
        self.assertTrue(self.wait(lambda: self.members().get("fc") is not None and not self.members()["fc"].present
                                  and self.members()["fa"].present and self.members()["fb"].present
                                  and self.members()["fa"].link_state == "OK", 30.0),
                        "fleet state: %s" % self.fleet_state)
        self.assertIn("navdata", self.members()["fc"].absent_reason + self.members()["fc"].link_state.lower()
                      + self.members()["fc"].absent_reason.lower())
        # 2. TRACK while landed: refused by both, nothing changes
        r = self.set_mode("TRACK")
        self.assertFalse(r.success, r.message)
        self.assertIn("nothing changed", r.message)
        self.assertIn("fc: left out", r.message)
        time.sleep(0.5)
        self.assertTrue(self.wait(lambda: self.modes.get("fa") == "LANDED" and self.modes.get("fb") == "LANDED", 2.0))
        # 3. TAKEOFF: both present drones take off, fc is left out (stays LANDED)
        r = self.set_mode("TAKEOFF")
        self.assertTrue(r.success, r.message)
        self.assertIn("fc: left out", r.message)
        self.assertTrue(self.wait(lambda: self.modes.get("fa") == "HOVER" and self.modes.get("fb") == "HOVER", 20.0),
                        str(self.modes))
        self.assertEqual(self.modes.get("fc"), "LANDED")
        # 4. TRACK: fb's target does not exist, so fb refuses; fa must NOT start tracking (all or none)
        r = self.set_mode("TRACK")
        self.assertFalse(r.success, r.message)
        self.assertIn("fb: REFUSED", r.message)
        time.sleep(1.0)
        self.assertEqual(self.modes.get("fa"), "HOVER", "a refused fleet TRACK changed fa: %s" % r.message)
        # 5. LAND goes to all at once (fc included: it is landed, the controller accepts LAND or says why)
        self.set_mode("LAND")
        self.assertTrue(self.wait(lambda: self.modes.get("fa") == "LANDED" and self.modes.get("fb") == "LANDED", 20.0),
                        str(self.modes))


if __name__ == "__main__":
    junit_unittest.rosrun("pf_tracker", "fleet_transaction", FleetTransactionTest, sys.argv)
