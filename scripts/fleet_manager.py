#!/usr/bin/env python3
"""The fleet node (`/fleet`): starts the per-drone part of the stack from the fleet YAML and offers the
fleet-wide mode service.

- Reads ~fleet_file (the fleet YAML, see scripts/fleet_launch.py), publishes the drone list as
  /fleet/drones (list of {name, target, mapping}) for tools such as the metrics node and rviz.
- ~spawn (default true): generates the drone.launch includes (one per drone, in its namespace) and
  runs them with roslaunch's API against the same master; they are shut down with this node.
  ~map (obstacle map config file; "" = none): the obstacle map is started for exactly these drones.
  ~sim and ~manager are passed to every drone.launch; ~mapping ("paper"/"model") overrides every
  drone's command mapping; ~require_obstacles (false when no map runs) goes to every controller.
- /fleet/set_mode (pf_tracker/SetMode): one transaction for the whole fleet.
  HOVER, LAND, EMERGENCY go to every drone at once (in parallel; they never wait for one another).
  TAKEOFF, TRACK, RESET: every present drone is asked first (/<drone>/controller/check_mode: the
  controller's own rules, nothing changes); if any refuses, none is changed and the answer lists each
  drone's reason; otherwise all are changed at once. Should one still refuse at that moment (its state
  changed in between), the drones that did change are put back (TRACK -> HOVER, TAKEOFF -> LAND).
- /fleet/state (pf_tracker/FleetState, 2 Hz): who is in the fleet, each drone's mode, link, battery,
  hold reason and safety-filter status. A drone whose controller reports no live navdata link within ~start_timeout_s (10 s)
  is reported absent and left out of TAKEOFF/TRACK/RESET; it joins when its link comes up.
"""
import os
import signal
import sys
import tempfile
import threading
import time

import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fleet_launch  # noqa: E402
from pf_tracker.msg import ControllerState, FleetMember, FleetState  # noqa: E402
from pf_tracker.srv import SetMode, SetModeResponse  # noqa: E402


# Requests that must reach every drone at once, whatever the others answer (safety first).
ALL_AT_ONCE = ("HOVER", "LAND", "EMERGENCY")
# What undoes an accepted request when the fleet transaction fails half-way.
UNDO = {"TRACK": "HOVER", "TAKEOFF": "LAND"}


class Fleet:
    def __init__(self, drones, call_timeout_s, start_timeout_s):
        self.drones = drones
        self.call_timeout_s = call_timeout_s
        self.start_timeout_s = start_timeout_s
        self.started = time.time()
        self.set_proxies = {d["name"]: rospy.ServiceProxy("/%s/controller/set_mode" % d["name"], SetMode)
                            for d in drones}
        self.check_proxies = {d["name"]: rospy.ServiceProxy("/%s/controller/check_mode" % d["name"], SetMode)
                              for d in drones}
        self.states = {}  # name -> (ControllerState, receive time)
        self.failsafes = {}  # name -> the failsafe last published (change log)
        self.state_lock = threading.Lock()
        self.publish_lock = threading.Lock()
        self.lock = threading.Lock()  # one fleet request at a time: every drone sees them in one order
        self.state_pub = rospy.Publisher("/fleet/state", FleetState, queue_size=5, latch=True)
        for d in drones:
            rospy.Subscriber("/%s/controller/state" % d["name"], ControllerState, self.on_state,
                             callback_args=d["name"], queue_size=5)

    def on_state(self, msg, name):
        with self.state_lock:
            previous = self.states.get(name)
            self.states[name] = (msg, time.time())
        # A new rung of a drone's failsafe ladder ("hover", "land", ...) is published at once, not at
        # the next 2 Hz tick: the fleet knows within one controller step.
        rung = msg.failsafe.split(":")[0]
        if previous is not None and previous[0].failsafe.split(":")[0] != rung:
            self.publish_state()

    def presence(self, name):
        """(present, reason): a drone is present while its controller reports a live link."""
        with self.state_lock:
            entry = self.states.get(name)
        if entry is None:
            if time.time() - self.started < self.start_timeout_s:
                return True, ""  # still starting: not left out yet
            return False, "no controller state within %.0f s" % self.start_timeout_s
        msg, stamp = entry
        if time.time() - stamp > 2.0:
            return False, "controller silent for %.1f s" % (time.time() - stamp)
        if msg.link_state != "OK" and time.time() - self.started >= self.start_timeout_s:
            return False, "no navdata (link %s)" % msg.link_state
        return True, ""

    def publish_state(self):
        with self.publish_lock:  # the 2 Hz loop and the controllers' callbacks both publish
            self._publish_state()

    def _publish_state(self):
        out = FleetState()
        out.header.stamp = rospy.Time.now()
        for d in self.drones:
            m = FleetMember(name=d["name"])
            m.present, m.absent_reason = self.presence(d["name"])
            with self.state_lock:
                entry = self.states.get(d["name"])
            if entry is None:
                m.mode_name, m.link_state, m.battery_percent, m.state_age_s = "UNKNOWN", "UNKNOWN", -1.0, -1.0
            else:
                msg, stamp = entry
                m.mode, m.mode_name, m.link_state = msg.mode, msg.mode_name, msg.link_state
                m.battery_percent, m.hold_reason, m.state_age_s = msg.battery_percent, msg.hold_reason, time.time() - stamp
                m.safety_status = msg.safety_status
                m.failsafe = msg.failsafe
                if msg.failsafe != self.failsafes.get(d["name"], ""):
                    # Every failsafe change is logged once, fleet-wide, with the drone's name.
                    if msg.failsafe:
                        rospy.logwarn("fleet: %s failsafe: %s", d["name"], msg.failsafe)
                    else:
                        rospy.loginfo("fleet: %s failsafe cleared", d["name"])
                    self.failsafes[d["name"]] = msg.failsafe
            out.drones.append(m)
        self.state_pub.publish(out)

    def call_all(self, proxies, names, mode):
        """Calls proxies[name](mode) for every name in parallel; {name: (ok, message)}."""
        answers = {}

        def one(name):
            try:
                proxies[name].wait_for_service(timeout=self.call_timeout_s)
                r = proxies[name](mode)
                answers[name] = (r.success, r.message)
            except (rospy.ServiceException, rospy.ROSException) as e:
                answers[name] = (False, "unreachable (%s)" % e)

        threads = [threading.Thread(target=one, args=(n,)) for n in names]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return answers

    def set_mode(self, req):
        mode = req.mode.strip().upper()
        with self.lock:
            if mode in ALL_AT_ONCE:
                answers = self.call_all(self.set_proxies, [d["name"] for d in self.drones], mode)
                ok = all(a[0] for a in answers.values())
                msg = "; ".join("%s: %s%s" % (n, "" if answers[n][0] else "REFUSED ", answers[n][1])
                                for n in sorted(answers))
                return self.answer(mode, ok, msg)
            present = [d["name"] for d in self.drones if self.presence(d["name"])[0]]
            absent = ["%s: left out (%s)" % (d["name"], self.presence(d["name"])[1])
                      for d in self.drones if d["name"] not in present]
            if not present:
                return self.answer(mode, False, "no drone present; " + "; ".join(absent))
            checks = self.call_all(self.check_proxies, present, mode)
            refused = sorted(n for n in present if not checks[n][0])
            if refused:
                msg = "nothing changed: " + "; ".join(
                    "%s: %s" % (n, "would accept" if checks[n][0] else "REFUSED " + checks[n][1]) for n in sorted(present))
                return self.answer(mode, False, "; ".join([msg] + absent))
            applied = self.call_all(self.set_proxies, present, mode)
            failed = sorted(n for n in present if not applied[n][0])
            parts = ["%s: %s%s" % (n, "" if applied[n][0] else "REFUSED ", applied[n][1]) for n in sorted(present)]
            if failed and mode in UNDO:
                undone = self.call_all(self.set_proxies, [n for n in present if applied[n][0]], UNDO[mode])
                parts.append("undone with %s on %s" % (UNDO[mode], ", ".join(sorted(undone)) or "none"))
            return self.answer(mode, not failed, "; ".join(parts + absent))

    def answer(self, mode, ok, msg):
        (rospy.loginfo if ok else rospy.logwarn)("fleet %s: %s", mode, msg)
        return SetModeResponse(success=ok, message=msg)


def main():
    rospy.init_node("fleet", disable_signals=True)
    fleet_file = rospy.get_param("~fleet_file")
    try:
        drones = fleet_launch.load_fleet(fleet_file)
    except fleet_launch.FleetError as e:
        rospy.logfatal("fleet: %s", e)
        sys.exit(1)
    override = rospy.get_param("~mapping", "")
    if override not in ("", "paper", "model"):
        rospy.logfatal("fleet: ~mapping must be '', 'paper' or 'model', got '%s'", override)
        sys.exit(1)
    for d in drones:
        if override:
            d["mapping"] = override
        if rospy.has_param("~require_obstacles"):
            d["controller"].setdefault("require_obstacles", bool(rospy.get_param("~require_obstacles")))
    rospy.set_param("/fleet/drones", [{"name": d["name"], "target": d["target"], "mapping": d["mapping"]}
                                      for d in drones])
    fleet = Fleet(drones, rospy.get_param("~call_timeout_s", 2.0), rospy.get_param("~start_timeout_s", 10.0))
    rospy.Service("/fleet/set_mode", SetMode, fleet.set_mode)

    parent = None
    if rospy.get_param("~spawn", True):
        import roslaunch
        xml = fleet_launch.generate(drones, sim=rospy.get_param("~sim", True),
                                    manager=rospy.get_param("~manager", ""),
                                    map_config=rospy.get_param("~map", ""),
                                    map_influence_m=rospy.get_param("~map_influence_m", 3.5))
        fd, path = tempfile.mkstemp(prefix="pf_fleet_", suffix=".launch")
        with os.fdopen(fd, "w") as f:
            f.write(xml)
        uuid = roslaunch.rlutil.get_or_generate_uuid(None, False)
        parent = roslaunch.parent.ROSLaunchParent(uuid, [path], is_core=False)
        parent.start()
        os.unlink(path)
        rospy.loginfo("fleet: started %d drone(s): %s", len(drones), ", ".join(d["name"] for d in drones))

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    next_state = 0.0
    while not stop.is_set() and not rospy.is_shutdown():
        if parent is not None:
            parent.spin_once()
        if time.time() >= next_state:
            fleet.publish_state()
            next_state = time.time() + 0.5
        stop.wait(0.1)
    if parent is not None:
        parent.shutdown()
    rospy.signal_shutdown("fleet stopped")


if __name__ == "__main__":
    main()
