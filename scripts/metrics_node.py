#!/usr/bin/env python3
"""Runs one of the paper's experiments on a running stack and measures it.

Sequence: wait for every drone's controller, TAKEOFF, wait for HOVER, TRACK, record for duration_s,
LAND; then compute the metrics of every drone, write <output_dir>/<name>.json and <name>.png and,
as a rostest (~test:=true), assert the scenario's safety checks and that the goal was reached.

Parameters: the whole scenario YAML loaded into this node's namespace, i.e.
  ~drones          the fleet list (name, target, mapping used here)
  ~experiment/name          experiment name (file names), e.g. exp1_static
  ~experiment/kind          static | obstacle | tracking (informational)
  ~experiment/duration_s    recording time after TRACK [s]
  ~experiment/standoff_m    standoff radius r_s [m] (1.0)
  ~experiment/settle_band_m settling band around r_s [m] (0.05)
  ~experiment/reached_band_m  final |d - r_s| that counts as goal reached [m] (0.1)
  ~experiment/skip_s        tracking metrics ignore the first skip_s after TRACK (the approach) [s]
  ~experiment/obstacles     {drone name: obstacle body name} for obstacle distances
  ~experiment/obstacle_radius_m  radius of those obstacle bodies [m]
  ~experiment/checks        {min_target_distance_m, min_obstacle_distance_m, reached, max_tracking_rms_m,
                            geofence: {min: [x,y,z], max: [x,y,z]}} -- asserted when ~test is true
  ~output_dir      where JSON and PNG go ($ROS_HOME/pf_tracker_report by default)
  ~test            run as a rostest (default false)

Metrics (horizontal distances; d = drone centre to target centre):
  settling_time_s     time after TRACK from which |d - r_s| stays inside the band (-1: never)
  overshoot_m         max(0, r_s - min d) after the first arrival inside the band
  closest_approach_m  min d over the run
  time_to_goal_s      first time |d - r_s| <= 0.1 m
  min_obstacle_distance_m  min drone-centre to obstacle-centre distance minus the obstacle radius
  min_clearance_m     smallest nearest_clearance_m the controller saw (hull to surface, from the map)
  tracking_rms_m / tracking_max_m   |d - r_s| after skip_s
  yaw_rms_rad         heading error toward the target after skip_s (from ControllerState)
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

MODE_NAMES = ["LANDED", "TAKING_OFF", "HOVER", "TRACK", "LANDING", "EMERGENCY"]


def hdist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


class DroneRecorder:
    """Latest states and the recorded series of one drone."""

    def __init__(self, spec):
        self.spec = spec
        self.name = spec["drone"]
        self.lock = threading.Lock()
        self.target = None
        self.obstacle = None
        self.state = None
        self.recording = False
        self.t0 = None
        self.samples = []  # (t, x, y, z, tx, ty, tz, ox, oy, yaw_err, clearance, mode)
        rospy.Subscriber("/%s/odom" % self.name, Odometry, self.on_odom, queue_size=50)
        rospy.Subscriber("/%s/odom" % spec["target"], Odometry, self.on_target, queue_size=50)
        if spec.get("obstacle"):
            rospy.Subscriber("/%s/odom" % spec["obstacle"], Odometry, self.on_obstacle, queue_size=50)
        rospy.Subscriber("/%s/controller/state" % self.name, ControllerState, self.on_state, queue_size=50)

    @staticmethod
    def xyz(msg):
        p = msg.pose.pose.position
        return (p.x, p.y, p.z)

    def on_target(self, msg):
        with self.lock:
            self.target = self.xyz(msg)

    def on_obstacle(self, msg):
        with self.lock:
            self.obstacle = self.xyz(msg)

    def on_state(self, msg):
        with self.lock:
            self.state = msg

    def on_odom(self, msg):
        with self.lock:
            if not self.recording or self.target is None:
                return
            t = msg.header.stamp.to_sec() - self.t0
            p = self.xyz(msg)
            o = self.obstacle if self.obstacle is not None else (float("nan"),) * 3
            st = self.state
            self.samples.append((t, p[0], p[1], p[2], self.target[0], self.target[1], self.target[2], o[0], o[1],
                                 st.yaw_error_rad if st else float("nan"),
                                 st.nearest_clearance_m if st else float("inf"),
                                 st.mode if st else 0))

    def mode(self):
        with self.lock:
            return self.state.mode if self.state is not None else None


def compute_metrics(samples, spec, cfg):
    r_s = cfg["standoff_m"]
    band = cfg["settle_band_m"]
    skip = cfg["skip_s"]
    m = {"drone": spec["drone"], "mapping": spec.get("mapping", ""), "samples": len(samples)}
    if not samples:
        m["error"] = "no samples recorded"
        return m
    t = [s[0] for s in samples]
    d = [hdist(s[1:3], s[4:6]) for s in samples]
    err = [abs(x - r_s) for x in d]
    m["closest_approach_m"] = min(d)
    m["final_error_m"] = err[-1]
    m["start_distance_m"] = d[0]
    # settling: last time outside the band
    last_out = None
    for ti, e in zip(t, err):
        if e > band:
            last_out = ti
    m["settling_time_s"] = (last_out if last_out is not None else 0.0) if err[-1] <= band else -1.0
    arrival = next((i for i, e in enumerate(err) if e <= 0.1), None)
    m["time_to_goal_s"] = t[arrival] if arrival is not None else -1.0
    first_band = next((i for i, e in enumerate(err) if e <= band), None)
    m["overshoot_m"] = max(0.0, r_s - min(d[first_band:])) if first_band is not None else max(0.0, r_s - min(d))
    m["reached"] = err[-1] <= cfg.get("reached_band_m", 0.1)
    if spec.get("obstacle"):
        radius = spec.get("obstacle_radius_m", 0.0)
        od = [hdist(s[1:3], s[7:9]) - radius for s in samples if not math.isnan(s[7])]
        m["min_obstacle_distance_m"] = min(od) if od else float("nan")
    cl = [s[10] for s in samples if math.isfinite(s[10])]
    m["min_clearance_m"] = min(cl) if cl else None
    tail = [(e, s[9]) for s, e in zip(samples, err) if s[0] >= skip]
    if tail:
        m["tracking_rms_m"] = math.sqrt(sum(e * e for e, _ in tail) / len(tail))
        m["tracking_max_m"] = max(e for e, _ in tail)
        yaws = [y for _, y in tail if math.isfinite(y)]
        m["yaw_rms_rad"] = math.sqrt(sum(y * y for y in yaws) / len(yaws)) if yaws else None
    m["modes_seen"] = sorted({MODE_NAMES[s[11]] for s in samples if 0 <= s[11] < len(MODE_NAMES)})
    m["min_xyz"] = [min(s[i] for s in samples) for i in (1, 2, 3)]
    m["max_xyz"] = [max(s[i] for s in samples) for i in (1, 2, 3)]
    return m


def plot(path, cfg, recorders):
    """One PNG: distance to the target and yaw error over time (all drones), then one x-y path plot
    per drone (drone, target, obstacle; like the paper's Fig. 8)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(recorders)
    fig, axes = plt.subplots(1, 2 + n, figsize=(5.2 * (2 + n), 4.8))
    r_s = cfg["standoff_m"]
    for k, rec in enumerate(recorders):
        s = rec.samples
        if not s:
            continue
        label = "%s (%s)" % (rec.name, rec.spec.get("mapping", ""))
        t = [x[0] for x in s]
        axes[0].plot(t, [hdist(x[1:3], x[4:6]) for x in s], label=label)
        axes[1].plot(t, [math.degrees(x[9]) for x in s], label=label)
        ax = axes[2 + k]
        ax.plot([x[4] for x in s], [x[5] for x in s], "--", color="tab:red", label=rec.spec["target"] + " (target)")
        ax.plot([x[1] for x in s], [x[2] for x in s], color="tab:blue", label=rec.name + " (drone)")
        ax.plot(s[0][1], s[0][2], "o", color="tab:blue")
        ax.plot(s[-1][4], s[-1][5], "x", color="tab:red", ms=10, mew=2)
        if rec.spec.get("obstacle") and not math.isnan(s[0][7]):
            ax.add_patch(plt.Circle((s[0][7], s[0][8]), rec.spec.get("obstacle_radius_m", 0.1), color="k", alpha=0.5))
        ax.set_title("path, %s mapping" % rec.spec.get("mapping", ""))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].axhline(r_s, color="k", lw=0.8, ls=":")
    axes[0].axhspan(r_s - cfg["settle_band_m"], r_s + cfg["settle_band_m"], color="g", alpha=0.15)
    axes[0].set_xlabel("time since TRACK [s]")
    axes[0].set_ylabel("horizontal distance to target [m]")
    axes[1].set_xlabel("time since TRACK [s]")
    axes[1].set_ylabel("yaw error toward target [deg]")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(cfg["name"])
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


class Experiment:
    def __init__(self):
        e = rospy.get_param("~experiment")
        self.cfg = {
            "name": e.get("name", "experiment"),
            "kind": e.get("kind", "static"),
            "duration_s": float(e.get("duration_s", 15.0)),
            "standoff_m": float(e.get("standoff_m", 1.0)),
            "settle_band_m": float(e.get("settle_band_m", 0.05)),
            "reached_band_m": float(e.get("reached_band_m", 0.1)),
            "skip_s": float(e.get("skip_s", 0.0)),
            "startup_timeout_s": float(e.get("startup_timeout_s", 60.0)),
        }
        self.checks = e.get("checks", {})
        obstacles = e.get("obstacles", {})
        self.specs = []
        for i, d in enumerate(rospy.get_param("~drones")):
            for key in ("name", "target"):
                if key not in d:
                    raise ValueError("~drones[%d].%s missing" % (i, key))
            spec = {"drone": d["name"], "target": d["target"], "mapping": d.get("mapping", "model")}
            if d["name"] in obstacles:
                spec["obstacle"] = obstacles[d["name"]]
                spec["obstacle_radius_m"] = float(e.get("obstacle_radius_m", 0.0))
            self.specs.append(spec)
        out = rospy.get_param("~output_dir", "")
        self.output_dir = out or os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")),
                                              "pf_tracker_report")
        self.recorders = [DroneRecorder(s) for s in self.specs]
        self.events = []

    def set_mode_all(self, mode, only=None):
        """Requests mode from every drone (or those in `only`); returns {drone: (success, message)}."""
        results = {}
        for rec in self.recorders:
            if only is not None and rec.name not in only:
                continue
            srv = "/%s/controller/set_mode" % rec.name
            rospy.wait_for_service(srv, timeout=self.cfg["startup_timeout_s"])
            r = rospy.ServiceProxy(srv, SetMode)(mode)
            results[rec.name] = (r.success, r.message)
        self.events.append({"t": rospy.get_time(), "request": mode,
                            "answers": {k: list(v) for k, v in results.items()}})
        return results

    def wait_modes(self, wanted, timeout_s):
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown() and rospy.get_time() < deadline:
            if all(r.mode() == wanted for r in self.recorders):
                return True
            rospy.sleep(0.1)
        return False

    def retry_until(self, mode, wanted, timeout_s):
        """Requests mode from the drones not yet in `wanted` until all are (a request may be refused
        while the stack is still starting, e.g. no navdata or no fresh mocap yet; the reason is kept)."""
        deadline = rospy.get_time() + timeout_s
        last = {}
        while not rospy.is_shutdown() and rospy.get_time() < deadline:
            pending = [r.name for r in self.recorders if r.mode() != wanted]
            if not pending:
                return True, last
            last.update(self.set_mode_all(mode, only=pending))
            if self.wait_modes(wanted, 3.0 if mode == "TAKEOFF" else 1.0):
                return True, last
            rospy.sleep(0.5)
        return False, last

    def start_targets(self):
        """Simulation: targets start (from the beginning of their trajectories) when tracking starts,
        so every run sees the same target motion. Absent service (real targets): nothing to do."""
        try:
            from pf_tracker.srv import TargetControl
        except ImportError:
            return
        try:
            rospy.wait_for_service("/target_sim/control", timeout=1.0)
        except rospy.ROSException:
            return
        control = rospy.ServiceProxy("/target_sim/control", TargetControl)
        control(command=TargetControl._request_class.RESET, name="")
        control(command=TargetControl._request_class.START, name="")
        self.events.append({"t": rospy.get_time(), "request": "targets started"})

    def run(self):
        rospy.loginfo("%s: waiting for the stack", self.cfg["name"])
        ok, answers = self.retry_until("TAKEOFF", MODE_NAMES.index("HOVER"), self.cfg["startup_timeout_s"])
        if not ok:
            return {"error": "takeoff failed: %s" % answers}
        rospy.sleep(1.0)  # settle in hover
        t0 = rospy.Time.now().to_sec()
        for rec in self.recorders:
            with rec.lock:
                rec.t0 = t0
                rec.recording = True
        ok, answers = self.retry_until("TRACK", MODE_NAMES.index("TRACK"), 10.0)
        if not ok:
            return {"error": "TRACK refused: %s" % answers}
        self.start_targets()
        rospy.loginfo("%s: tracking for %.0f s", self.cfg["name"], self.cfg["duration_s"])
        rospy.sleep(self.cfg["duration_s"])
        for rec in self.recorders:
            with rec.lock:
                rec.recording = False
        self.set_mode_all("LAND")
        result = {"experiment": self.cfg, "events": self.events,
                  "drones": [compute_metrics(r.samples, r.spec, self.cfg) for r in self.recorders]}
        os.makedirs(self.output_dir, exist_ok=True)
        base = os.path.join(self.output_dir, self.cfg["name"])
        with open(base + ".json", "w") as f:
            json.dump(result, f, indent=2)
        try:
            plot(base + ".png", self.cfg, self.recorders)
        except Exception as e:  # a plot problem must not hide the numbers
            rospy.logerr("%s: plot failed: %s", self.cfg["name"], e)
        rospy.loginfo("%s: wrote %s.json", self.cfg["name"], base)
        return result


def check_result(tc, result, checks):
    """Assertions of the scenario's checks (safety first, then goal reached)."""
    tc.assertNotIn("error", result, result.get("error"))
    for m in result["drones"]:
        who = "%s (%s)" % (m["drone"], m["mapping"])
        tc.assertNotIn("error", m, "%s: %s" % (who, m.get("error")))
        tc.assertGreater(m["samples"], 50, who + ": too few samples")
        tc.assertNotIn("EMERGENCY", m["modes_seen"], who + ": went into EMERGENCY")
        if "min_target_distance_m" in checks:
            tc.assertGreaterEqual(m["closest_approach_m"], checks["min_target_distance_m"],
                                  who + ": came too close to the target")
        if "min_obstacle_distance_m" in checks and "min_obstacle_distance_m" in m:
            tc.assertGreaterEqual(m["min_obstacle_distance_m"], checks["min_obstacle_distance_m"],
                                  who + ": came too close to the obstacle")
        if "geofence" in checks:
            lo, hi = checks["geofence"]["min"], checks["geofence"]["max"]
            for i in range(3):
                tc.assertGreaterEqual(m["min_xyz"][i], lo[i], who + ": left the geofence (min)")
                tc.assertLessEqual(m["max_xyz"][i], hi[i], who + ": left the geofence (max)")
        if checks.get("reached"):
            tc.assertTrue(m["reached"], who + ": goal not reached (final error %.3f m)" % m["final_error_m"])
        if "max_tracking_rms_m" in checks:
            tc.assertLessEqual(m["tracking_rms_m"], checks["max_tracking_rms_m"], who + ": tracking RMS")


class ExperimentTest(unittest.TestCase):
    def test_experiment(self):
        exp = Experiment()
        result = exp.run()
        check_result(self, result, exp.checks)


def main():
    rospy.init_node("metrics")
    if rospy.get_param("~test", False):
        import junit_unittest  # scripts/: records skips and fixture errors truthfully
        junit_unittest.rosrun("pf_tracker", rospy.get_param("~experiment/name", "experiment"), ExperimentTest, sys.argv)
    else:
        result = Experiment().run()
        if "error" in result:
            rospy.logerr(result["error"])
            sys.exit(1)


if __name__ == "__main__":
    main()
