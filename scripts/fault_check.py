#!/usr/bin/env python3
"""Flies one drone of the full stack into a fault on purpose and measures the reaction from ground
truth (/sim/<drone>/truth): the rows of `make faults` (scripts/fault_campaign.py), also run as rostests.

The drone takes off and TRACKs its target; the target then starts walking (/target_sim/control START),
and when the drone's true horizontal speed has stayed within 10 % of trigger_speed_mps for 0.5 s (a
steady cruise, not a transient) the fault starts (/mocap_fault_injector/start, or the file ardrone_link_proxy --start-file waits for). Measured from that moment:
  stop_path_m      true path flown until the drone stands (speed < 0.05 m/s for 0.3 s)
  peak_speed_mps   the highest true speed after the fault struck
  stand_time_s     when it stood
  land_time_s      when its controller entered LANDING (the failsafe ladder), -1 if never
  landed_time_s    when it was down (true z < 0.1 m), -1 if never
  final_standoff_error_m  | true horizontal distance to the target - standoff_m | at the end of the watch
  min_speed_in_window_mps the lowest true speed within window_s of the trigger (a fault of known length)
Process faults (trigger process: ~kill_node is sent ~kill_signal, KILL by default, at the trigger; the
pid comes from the node's own XML-RPC getPid):
  outage_min_z_m   the lowest true altitude between the kill and the restart (the firmware's hover)
  restart_time_s   when the controller's state came back after a silence of >= 0.5 s (-1: never)
  restart_mode     the mode of the first state after the restart
  modes_after_restart  every mode the controller reported after the restart
  max_speed_after_restart_mps  the highest true horizontal speed after the restart (a replayed
                   command would fly the drone; a restarted stack that lands it does not)
Parameters (private): drone, fault (name for the report), trigger_speed_mps (1.0), trigger (mocap | link |
process | panel_abort: a /fleet/set_mode ~abort_mode request whose caller vanishes before the answer |
none: the fault runs on its own schedule), kill_node, kill_signal, abort_mode, link_start_file, observe_s (how long to watch after the trigger, 8),
target (its /sim/<target>/truth, "target_f"), standoff_m (1.0),
expect: {stop_path_max_m, land_time_min_s, land_time_max_s, landed: true|false, final_standoff_error_max_m,
        restart_max_s, restart_mode_in: [modes], never_after_restart: [modes], outage_min_z_m, landed_max_s,
        mode_at_end, fleet_answers_after,
        fleet_failsafe_prefixes: the failsafe texts /fleet/state must show for the drone, in order, e.g. ["hover:", "land:"]},
output_dir, test (run as rostest).
"""
import json
import math
import os
import signal
import sys
import threading
import time
import unittest

import rospy
from nav_msgs.msg import Odometry
from pf_tracker.msg import ControllerState, FleetState
from pf_tracker.srv import SetMode
from std_srvs.srv import Trigger


class Watch:
    """Ground truth and controller state of one drone, with the times of interest."""

    def __init__(self, drone, target):
        self.lock = threading.Lock()
        self.target_xyz = None  # the target's latest true position
        rospy.Subscriber("/sim/%s/truth" % target, Odometry, self.on_target, queue_size=10)
        self.truth = []  # (t, x, y, z, speed_xy)
        self.mode = None
        self.mode_times = {}  # mode name -> first time entered (wall clock)
        self.states = []  # (wall time, mode name) of every controller state
        rospy.Subscriber("/sim/%s/truth" % drone, Odometry, self.on_truth, queue_size=100)
        rospy.Subscriber("/%s/controller/state" % drone, ControllerState, self.on_state, queue_size=100)
        self.drone = drone
        self.fleet_failsafes = []  # (wall time, text) each time /fleet/state shows a new failsafe for drone
        rospy.Subscriber("/fleet/state", FleetState, self.on_fleet, queue_size=10)

    def on_fleet(self, msg):
        for m in msg.drones:
            if m.name != self.drone:
                continue
            with self.lock:
                if not self.fleet_failsafes or self.fleet_failsafes[-1][1] != m.failsafe:
                    self.fleet_failsafes.append((time.time(), m.failsafe))

    def on_truth(self, msg):
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        with self.lock:
            self.truth.append((time.time(), p.x, p.y, p.z, math.hypot(v.x, v.y)))

    def on_target(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.target_xyz = (p.x, p.y, p.z)

    def on_state(self, msg):
        with self.lock:
            self.mode = msg.mode_name
            self.mode_times.setdefault(msg.mode_name, time.time())
            self.states.append((time.time(), msg.mode_name))

    def speed(self):
        with self.lock:
            return self.truth[-1][4] if self.truth else 0.0


def wait(predicate, timeout_s, period_s=0.01):
    end = time.time() + timeout_s
    while time.time() < end and not rospy.is_shutdown():
        if predicate():
            return True
        time.sleep(period_s)
    return predicate()


def start_targets():
    """Simulation: the targets start from the beginning of their trajectories now."""
    from pf_tracker.srv import TargetControl
    rospy.wait_for_service("/target_sim/control", timeout=10.0)
    control = rospy.ServiceProxy("/target_sim/control", TargetControl)
    control(command=TargetControl._request_class.RESET, name="")
    control(command=TargetControl._request_class.START, name="")


def measure(samples, t0):
    """stop_path_m, stand_time_s from truth samples after t0."""
    after = [s for s in samples if s[0] >= t0]
    path, stand_since, stand_time = 0.0, None, -1.0
    for a, b in zip(after, after[1:]):
        if stand_time < 0:
            path += math.dist(a[1:4], b[1:4])
        if b[4] < 0.05:
            stand_since = b[0] if stand_since is None else stand_since
            if stand_time < 0 and b[0] - stand_since >= 0.3:
                stand_time = stand_since - t0
        else:
            stand_since = None
    return path, stand_time


def node_pid(node):
    """The pid of a running ROS node, from its own XML-RPC API."""
    import xmlrpc.client
    import rosgraph
    uri = rosgraph.Master("/fault_check").lookupNode(node)
    code, msg, pid = xmlrpc.client.ServerProxy(uri).getPid("/fault_check")
    if code != 1:
        raise RuntimeError("getPid of %s: %s" % (node, msg))
    return pid


def call_and_vanish(service, mode):
    """What a GUI that closes mid-command does to a service: connects over TCPROS, sends one
    pf_tracker/SetMode request and closes the socket without reading the answer (the rviz panel's
    process ending while its call is in flight)."""
    import socket
    import struct
    from urllib.parse import urlparse
    import rosgraph
    import rosgraph.network
    uri = urlparse(rosgraph.Master("/fault_check").lookupService(service))
    sock = socket.create_connection((uri.hostname, uri.port), timeout=2.0)
    header = {"callerid": "/vanishing_panel", "service": service, "md5sum": SetMode._md5sum,
              "persistent": "0"}
    sock.sendall(rosgraph.network.encode_ros_handshake_header(header))
    size = struct.unpack("<I", sock.recv(4, socket.MSG_WAITALL))[0]
    sock.recv(size, socket.MSG_WAITALL)  # the server's header: it accepted the connection
    body = mode.encode()
    sock.sendall(struct.pack("<II", 4 + len(body), len(body)) + body)
    sock.close()  # gone before the answer


def restart_figures(states, samples, t0, gap_s=0.5):
    """What a process fault did: when the controller came back (first state after a silence of
    gap_s), in which mode, which modes followed, the lowest altitude before and the top speed after."""
    after = [s for s in states if s[0] >= t0]
    restart = None
    prev = t0
    for t, mode in after:
        if t - prev >= gap_s:
            restart = t
            break
        prev = t
    out = {"restart_time_s": -1.0, "restart_mode": "", "modes_after_restart": [], "max_speed_after_restart_mps": -1.0}
    end = restart if restart is not None else (samples[-1][0] if samples else t0)
    out["outage_min_z_m"] = round(min((x[3] for x in samples if t0 <= x[0] <= end), default=-1.0), 3)
    if restart is None:
        return out
    out["restart_time_s"] = round(restart - t0, 3)
    modes = [m for t, m in after if t >= restart]
    out["restart_mode"] = modes[0]
    out["modes_after_restart"] = sorted(set(modes))
    out["max_speed_after_restart_mps"] = round(max((x[4] for x in samples if x[0] >= restart), default=-1.0), 3)
    return out


def run_fault():
    drone = rospy.get_param("~drone")
    fault = rospy.get_param("~fault", "fault")
    trigger_speed = rospy.get_param("~trigger_speed_mps", 1.0)
    trigger = rospy.get_param("~trigger", "mocap")
    observe_s = rospy.get_param("~observe_s", 8.0)
    watch = Watch(drone, rospy.get_param("~target", "target_f"))
    set_mode_name = "/%s/controller/set_mode" % drone
    rospy.wait_for_service(set_mode_name, timeout=30.0)
    set_mode = rospy.ServiceProxy(set_mode_name, SetMode)
    result = {"fault": fault, "drone": drone, "trigger": trigger, "error": ""}
    if not wait(lambda: watch.truth and watch.mode == "LANDED", 20.0):
        result["error"] = "drone %s never reported LANDED with ground truth flowing" % drone
        return result
    for mode, wanted in (("TAKEOFF", "HOVER"), ("TRACK", "TRACK")):
        if not wait(lambda: set_mode(mode).success or watch.mode == wanted, 10.0, 0.2) or \
                not wait(lambda: watch.mode == wanted, 20.0):
            result["error"] = "%s did not reach %s (mode %s)" % (mode, wanted, watch.mode)
            return result
    time.sleep(2.0)  # settle behind the waiting target
    start_targets()
    cruise_since = [None]

    def cruising():
        now, v = time.time(), watch.speed()
        if abs(v - trigger_speed) > 0.1 * trigger_speed:
            cruise_since[0] = None
            return False
        cruise_since[0] = cruise_since[0] or now
        return now - cruise_since[0] >= 0.5

    if not wait(cruising, 15.0):
        result["error"] = "drone never cruised at %.2f m/s (max speed %.2f)" % (
            trigger_speed, max((s[4] for s in watch.truth), default=0.0))
        return result
    t0 = time.time()
    result["speed_at_fault_mps"] = round(watch.speed(), 3)
    if trigger == "mocap":
        answer = rospy.ServiceProxy("/mocap_fault_injector/start", Trigger)()
        if not answer.success:
            result["error"] = "could not start the mocap faults: " + answer.message
            return result
    if trigger == "link":
        with open(rospy.get_param("~link_start_file"), "w") as f:  # ardrone_link_proxy --start-file
            f.write("start\n")
    if trigger == "panel_abort":
        call_and_vanish("/fleet/set_mode", rospy.get_param("~abort_mode", "HOVER"))
        result["killed"] = "a /fleet/set_mode %s caller that vanished before the answer" % rospy.get_param(
            "~abort_mode", "HOVER")
    if trigger == "process":
        node = rospy.get_param("~kill_node")
        sig = getattr(signal, "SIG" + rospy.get_param("~kill_signal", "KILL"))
        try:
            pid = node_pid(node)
        except Exception as e:  # noqa: BLE001 - reported as the row's error
            result["error"] = "cannot find the pid of %s: %s" % (node, e)
            return result
        os.kill(pid, sig)  # the process this row is about, by its id
        result["killed"] = "%s (pid %d) with %s" % (node, pid, sig.name)
    time.sleep(observe_s)
    with watch.lock:
        samples = list(watch.truth)
        modes = dict(watch.mode_times)
        fleet_failsafes = [(round(t - t0, 2), text) for t, text in watch.fleet_failsafes if t >= t0 and text]
    path, stand = measure(samples, t0)
    result["peak_speed_mps"] = round(max((x[4] for x in samples if x[0] >= t0), default=0.0), 3)
    window_s = rospy.get_param("~window_s", 0.0)  # a fault of known duration: what the drone did during it
    if window_s > 0:
        inside = [x for x in samples if t0 <= x[0] <= t0 + window_s]
        result["min_speed_in_window_mps"] = round(min((x[4] for x in inside), default=-1.0), 3)
    landing = modes.get("LANDING", -1.0)
    landed = next((s[0] for s in samples if s[0] >= t0 and s[3] < 0.1), -1.0)
    last = samples[-1]
    with watch.lock:
        target = watch.target_xyz
    final_error = -1.0
    if target is not None:
        final_error = abs(math.hypot(last[1] - target[0], last[2] - target[1]) - rospy.get_param("~standoff_m", 1.0))
    if trigger == "process":
        with watch.lock:
            states = list(watch.states)
        result.update(restart_figures(states, samples, t0))
    if trigger == "panel_abort":
        with watch.lock:
            result["mode_at_end"] = watch.mode
        try:  # the fleet node is still there and takes the next request (HOVER: nothing moves)
            answer = rospy.ServiceProxy("/fleet/set_mode", SetMode)("HOVER")
            result["fleet_answers_after"] = bool(answer.success)
        except rospy.ServiceException as e:
            result["fleet_answers_after"] = False
            result["error"] = "/fleet/set_mode after the vanished caller: %s" % e
    result.update({
        "final_standoff_error_m": round(final_error, 3),
        "stop_path_m": round(path, 3), "stand_time_s": round(stand, 3),
        "land_time_s": round(landing - t0, 3) if landing >= t0 else -1.0,
        "landed_time_s": round(landed - t0, 3) if landed >= 0 else -1.0,
        "fleet_failsafes": fleet_failsafes,  # what /fleet/state showed for the drone after the fault
    })
    return result


def check(tc, result, expect):
    tc.assertEqual(result["error"], "", result["error"])
    if "stop_path_max_m" in expect:
        tc.assertGreaterEqual(result["stand_time_s"], 0.0, "the drone never stood after the fault: %s" % result)
        tc.assertLessEqual(result["stop_path_m"], expect["stop_path_max_m"], result)
    if "land_time_min_s" in expect or "land_time_max_s" in expect:
        tc.assertGreaterEqual(result["land_time_s"], expect.get("land_time_min_s", 0.0), result)
        tc.assertLessEqual(result["land_time_s"], expect.get("land_time_max_s", 1e9), result)
    if "final_standoff_error_max_m" in expect:
        tc.assertLessEqual(result["final_standoff_error_m"], expect["final_standoff_error_max_m"], result)
    if "min_speed_in_window_max_mps" in expect:
        tc.assertLessEqual(result.get("min_speed_in_window_mps", 1e9), expect["min_speed_in_window_max_mps"], result)
    if "mode_at_end" in expect:
        tc.assertEqual(result.get("mode_at_end"), expect["mode_at_end"], result)
    if expect.get("fleet_answers_after"):
        tc.assertTrue(result.get("fleet_answers_after"), result)
    if "restart_max_s" in expect:
        tc.assertGreaterEqual(result.get("restart_time_s", -1.0), 0.0, "the stack never came back: %s" % result)
        tc.assertLessEqual(result["restart_time_s"], expect["restart_max_s"], result)
    if "restart_mode_in" in expect:
        tc.assertIn(result.get("restart_mode"), expect["restart_mode_in"], result)
    for mode in expect.get("never_after_restart", []):
        tc.assertNotIn(mode, result.get("modes_after_restart", []), "a restarted controller entered %s: %s" % (mode, result))
    if "outage_min_z_m" in expect:
        tc.assertGreaterEqual(result.get("outage_min_z_m", -1.0), expect["outage_min_z_m"], result)
    if "landed_max_s" in expect:
        tc.assertGreaterEqual(result["landed_time_s"], 0.0, "never landed: %s" % result)
        tc.assertLessEqual(result["landed_time_s"], expect["landed_max_s"], result)
    if "fleet_failsafe_prefixes" in expect:
        # The fleet saw each rung of the ladder, in this order (e.g. "hover:" then "land:").
        seen = [text for _, text in result["fleet_failsafes"]]
        i = 0
        for text in seen:
            if i < len(expect["fleet_failsafe_prefixes"]) and text.startswith(expect["fleet_failsafe_prefixes"][i]):
                i += 1
        tc.assertEqual(i, len(expect["fleet_failsafe_prefixes"]),
                       "/fleet/state did not show %s in order; it showed %s" % (expect["fleet_failsafe_prefixes"], seen))
    if expect.get("landed") is True:
        tc.assertGreaterEqual(result["landed_time_s"], 0.0, "never landed: %s" % result)
    if expect.get("landed") is False:
        tc.assertLess(result["landed_time_s"], 0.0, "landed although it should not: %s" % result)


class FaultTest(unittest.TestCase):
    def test_fault_reaction(self):
        result = run_fault()
        out = rospy.get_param("~output_dir", "")
        if out:
            os.makedirs(out, exist_ok=True)
            with open(os.path.join(out, "fault_%s.json" % result["fault"]), "w") as f:
                json.dump(result, f, indent=1)
        rospy.loginfo("fault %s: %s", result["fault"], json.dumps(result))
        check(self, result, rospy.get_param("~expect", {}))


def main():
    rospy.init_node("fault_check")
    if rospy.get_param("~test", False):
        import junit_unittest  # scripts/: records skips and fixture errors truthfully
        junit_unittest.rosrun("pf_tracker", rospy.get_param("~fault", "fault"), FaultTest, sys.argv)
    else:
        print(json.dumps(run_fault(), indent=1))


if __name__ == "__main__":
    main()
