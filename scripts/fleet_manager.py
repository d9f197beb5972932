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
- /fleet/set_mode (pf_tracker/SetMode): forwards the request to every /<drone>/controller/set_mode,
  in fleet order; success only if every drone accepted; the message lists each drone's answer.
"""
import os
import signal
import sys
import tempfile
import threading

import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fleet_launch  # noqa: E402
from pf_tracker.srv import SetMode, SetModeResponse  # noqa: E402


class Fleet:
    def __init__(self, drones, call_timeout_s):
        self.drones = drones
        self.call_timeout_s = call_timeout_s
        self.proxies = {d["name"]: rospy.ServiceProxy("/%s/controller/set_mode" % d["name"], SetMode)
                        for d in drones}
        self.lock = threading.Lock()

    def set_mode(self, req):
        answers, ok = [], True
        with self.lock:  # one fleet request at a time, so drones see requests in the same order
            for d in self.drones:
                name = d["name"]
                try:
                    rospy.wait_for_service("/%s/controller/set_mode" % name, timeout=self.call_timeout_s)
                    r = self.proxies[name](req.mode)
                    ok = ok and r.success
                    answers.append("%s: %s%s" % (name, "" if r.success else "REFUSED ", r.message))
                except (rospy.ServiceException, rospy.ROSException) as e:
                    ok = False
                    answers.append("%s: unreachable (%s)" % (name, e))
        msg = "; ".join(answers)
        (rospy.loginfo if ok else rospy.logwarn)("fleet %s: %s", req.mode, msg)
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
    fleet = Fleet(drones, rospy.get_param("~call_timeout_s", 2.0))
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
    while not stop.is_set() and not rospy.is_shutdown():
        if parent is not None:
            parent.spin_once()
        stop.wait(0.1)
    if parent is not None:
        parent.shutdown()
    rospy.signal_shutdown("fleet stopped")


if __name__ == "__main__":
    main()
