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
- Formations (the fleet YAML's `formations:`): the FormationNodelet /formation gives every member its
  slot. /fleet/leave (pf_tracker/FleetMembership) takes a drone out while the others fly: its slot is
  given up (the others are re-assigned, /formation/leave) and it lands (LAND), out of the others' way;
  it is left out of TAKEOFF/TRACK/RESET but still gets HOVER/LAND/EMERGENCY, and stays an obstacle for
  the others as long as mocap sees it (on the floor too: it is there). /fleet/join puts it back: TAKEOFF
  if it is down (waits for HOVER), a slot (/formation/join, re-assignment), then TRACK; if any step is
  refused the join is undone and the answer says why.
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
from pf_tracker.srv import FleetMembership, FleetMembershipResponse, SetMode, SetModeResponse  # noqa: E402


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
        self.formations = []  # the fleet YAML's formations (main() sets them)
        self.left = set()  # drones taken out by /fleet/leave (still flying, HOVER)
        self.formation_join = rospy.ServiceProxy("/formation/join", FleetMembership)
        self.formation_leave = rospy.ServiceProxy("/formation/leave", FleetMembership)
        self.states = {}  # name -> (ControllerState, receive time)
        self.failsafes = {}  # name -> the failsafe last published (change log)
        self.state_lock = threading.Lock()
        self.member_lock = threading.Lock()  # one join/leave at a time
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
        if name in self.left:
            return False, "left the fleet (/fleet/leave)"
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

    def membership(self, req, joining):
        name = req.drone.strip()
        verb = "join" if joining else "leave"
        # its own lock: a join waits for a takeoff, and HOVER/LAND/EMERGENCY (self.lock) never wait for it
        with self.member_lock:
            if name not in self.set_proxies:
                return self.member_answer(False, "%s: '%s' is not a drone of this fleet" % (verb, name))
            if not joining and name in self.left:
                return self.member_answer(False, "leave: %s already left" % name)
            parts = []
            if joining:
                ok, why = self.bring_up(name)  # airborne first: the ring re-spaces only then
                if not ok:
                    return self.member_answer(False, "join: %s: %s" % (name, why))
            if self.formations:
                proxy = self.formation_join if joining else self.formation_leave
                try:
                    proxy.wait_for_service(timeout=self.call_timeout_s)
                    r = proxy(name, req.formation)
                except (rospy.ServiceException, rospy.ROSException) as e:
                    return self.member_answer(False, "%s: formation unreachable (%s)" % (verb, e))
                if not r.success and (joining or "is in no formation" not in r.message):
                    return self.member_answer(False, r.message)
                parts.append(r.message)
            if joining:
                r = self.call_all(self.set_proxies, [name], "TRACK")[name]
                if not r[0]:
                    if self.formations:
                        try:
                            self.formation_leave(name, req.formation)
                        except (rospy.ServiceException, rospy.ROSException):
                            pass
                    return self.member_answer(False, "join undone: %s: TRACK refused: %s" % (name, r[1]))
                self.left.discard(name)
                parts.append("%s: TRACK" % name)
            else:
                self.left.add(name)
                r = self.call_all(self.set_proxies, [name], "LAND")[name]
                parts.append("%s: %s" % (name, "LAND" if r[0] else "LAND REFUSED " + r[1]))
            return self.member_answer(True, "; ".join(parts))

    def bring_up(self, name, timeout_s=20.0):
        """A joining drone that is on the ground takes off first: (ok, reason) once it hovers."""
        with self.state_lock:
            entry = self.states.get(name)
        mode = entry[0].mode_name if entry else "UNKNOWN"
        if mode in ("HOVER", "TRACK"):
            return True, ""
        if mode == "LANDING":  # still coming down after a leave: let it finish, then take off again
            end = time.time() + timeout_s
            while time.time() < end and self.mode_of(name) == "LANDING":
                time.sleep(0.1)
        r = self.call_all(self.set_proxies, [name], "TAKEOFF")[name]
        if not r[0]:
            return False, "TAKEOFF refused: %s" % r[1]
        end = time.time() + timeout_s
        while time.time() < end:
            if self.mode_of(name) == "HOVER":
                return True, ""
            time.sleep(0.1)
        return False, "no HOVER within %.0f s of TAKEOFF (mode %s)" % (timeout_s, self.mode_of(name))

    def mode_of(self, name):
        with self.state_lock:
            entry = self.states.get(name)
        return entry[0].mode_name if entry else "UNKNOWN"

    def member_answer(self, ok, msg):
        (rospy.loginfo if ok else rospy.logwarn)("fleet membership: %s", msg)
        return FleetMembershipResponse(success=ok, message=msg)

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
    try:
        formations = fleet_launch.load_formations(fleet_file, drones)
    except fleet_launch.FleetError as e:
        rospy.logfatal("fleet: %s", e)
        sys.exit(1)
    fleet = Fleet(drones, rospy.get_param("~call_timeout_s", 2.0), rospy.get_param("~start_timeout_s", 10.0))
    fleet.formations = formations
    rospy.Service("/fleet/set_mode", SetMode, fleet.set_mode)
    rospy.Service("/fleet/join", FleetMembership, lambda r: fleet.membership(r, True))
    rospy.Service("/fleet/leave", FleetMembership, lambda r: fleet.membership(r, False))

    parent = None
    if rospy.get_param("~spawn", True):
        import roslaunch
        xml = fleet_launch.generate(drones, sim=rospy.get_param("~sim", True),
                                    manager=rospy.get_param("~manager", ""),
                                    map_config=rospy.get_param("~map", ""),
                                    map_influence_m=rospy.get_param("~map_influence_m", 3.5),
                                    formations=formations)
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
