#!/usr/bin/env python3
"""Runs one of the paper's experiments on a running stack and judges it by ground truth.

Sequence: wait for every drone's controller, TAKEOFF, wait for HOVER, TRACK, start the targets, record
for duration_s, LAND; then compute the metrics of every drone, write <output_dir>/<name>.json and
<name>.png and, as a rostest (~test:=true), assert the scenario's checks.

Ground truth is the judge: drones, targets and obstacles are measured from /sim/<name>/truth (the
AR.Drone emulator's and target_sim's world-frame state), never from /<name>/odom, the estimate the
controller flies on. The estimate is compared with the truth instead (estimate_*_rms): a mocap or
filter bias shows up as a number rather than moving both sides of the comparison.

Parameters: the whole scenario YAML loaded into this node's namespace, i.e.
  ~drones          the fleet list (name, target, mapping, controller/geofence used here)
  ~controller/geofence      the fleet's common geofence (a drone's own controller/geofence wins)
  ~experiment/name          experiment name (file names), e.g. exp1_static
  ~experiment/kind          static | obstacle | tracking
  ~experiment/duration_s    recording time after TRACK [s]
  ~experiment/standoff_m    standoff radius r_s [m] (1.0)
  ~experiment/settle_band_m settling band around r_s [m] (0.05)
  ~experiment/reached_band_m  final |d - r_s| that counts as goal reached [m] (0.1)
  ~experiment/skip_s        tracking metrics ignore the first skip_s after TRACK (the approach) [s]
  ~experiment/obstacles     {drone name: obstacle body name} for obstacle distances
  ~experiment/obstacle_radius_m  radius of those obstacle bodies [m]
  ~experiment/checks        checks of every drone (below)
  ~experiment/mapping_checks  {paper: {...}, model: {...}}: per-mapping checks (win over checks)
  ~experiment/drone_checks    {drone name: {...}}: per-drone checks (win over both)
  ~checks_override  {paper: {...}, model: {...}}: applied last (the mismatch corner tests)
  ~plant_truth     {drag_per_s, thrust_speed_mps}: the emulator's true constants, for the identification checks
  ~start_targets   false: leave the targets still (to see a tracking experiment fail) (default true)
  ~output_dir      where JSON and PNG go ($ROS_HOME/pf_tracker_report by default)
  ~test            run as a rostest (default false)

Checks (asserted when ~test is true; each only if present):
  min_target_distance_m, min_obstacle_distance_m, reached (bool), geofence (bool: the drone stays in its
  own controller geofence box), max_settling_time_s, max_overshoot_m, max_tracking_rms_m,
  max_yaw_rms_deg, max_estimate_position_rms_m, max_estimate_velocity_rms_mps,
  min_target_path_m (the target's truth moved at least this far while recording: a target that never
  started fails; required for kind tracking), max_target_path_m (a generous upper bound),
  max_ident_error (the controller's identified c1 and c2, last reported in TRACK, are in use and within
  this fraction of ~plant_truth), max_ident_product_error (their product c1 c2 within this fraction of
  the plant's), ident_rejected (bool: the identifier learnt but its estimate is not
  valid and not in use: out of its bounds), recommended_euler_angle_max_rad ([lo, hi]: the tilt limit the
  controller last recommended in TRACK, ControllerState.recommended_euler_angle_max, lies in it),
  euler_angle_max_rad ([lo, hi]: the tilt limit the mapping flew with in TRACK,
  ControllerState.euler_angle_max, e.g. raised by auto_tilt_limit after the identification flight).

Metrics (horizontal distances from truth; d = drone centre to target centre):
  settling_time_s     time after TRACK from which |d - r_s| stays inside the band (-1: never)
  overshoot_m         max(0, r_s - min d) after the first arrival inside the band
  closest_approach_m  min d over the run
  time_to_goal_s      first time |d - r_s| <= 0.1 m
  min_obstacle_distance_m  min drone-centre to obstacle-centre distance minus the obstacle radius
  min_clearance_m     smallest nearest_clearance_m the controller saw (hull to surface, its own view)
  tracking_rms_m / tracking_max_m   |d - r_s| after skip_s
  yaw_rms_rad / yaw_rms_deg   true heading error toward the true target after skip_s
  target_path_m       length of the target's true path while recording
  estimate_position_rms_m / estimate_velocity_rms_mps / estimate_position_max_m
                      /<drone>/odom against the truth at the odom's stamp (interpolated)
"""
import bisect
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
TRUTH_HISTORY_S = 2.0  # truth kept for matching estimates (mocap latency is ms, filters well under 1 s)

# Sample layout: (t, x, y, z, tx, ty, tz, ox, oy, yaw_err, clearance, mode)
T, X, Y, Z, TX, TY, TZ, OX, OY, YAW_ERR, CLEARANCE, MODE = range(12)


def hdist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def truth_topic(name):
    return "/sim/%s/truth" % name


class DroneRecorder:
    """Ground truth of one drone, its target and obstacle, plus its estimate and controller state."""

    def __init__(self, spec):
        self.spec = spec
        self.name = spec["drone"]
        self.lock = threading.Lock()
        self.target = None     # latest true target position
        self.target_t = None
        self.obstacle = None   # latest true obstacle position
        self.state = None
        self.ident = None         # last identification fields seen in TRACK
        self.ident_from_s = None  # first time the identified constants were in use
        self.identification_flight = None  # {duration_s, identified} of the flight before TRACK
        self.flight_start_s = None  # stamps of the first state with `identifying` set, and the first after it
        self.flight_end_s = None
        self.recording = False
        self.t0 = None
        self.samples = []
        self.target_path = []  # (t, x, y, z) of the target's truth while recording
        self.truth_hist = []   # (stamp, position, velocity) of the drone's truth, last TRUTH_HISTORY_S
        self.estimate_err = [] # (t, position error [m], velocity error [m/s]) while recording
        rospy.Subscriber(truth_topic(self.name), Odometry, self.on_truth, queue_size=100)
        rospy.Subscriber(truth_topic(spec["target"]), Odometry, self.on_target, queue_size=100)
        if spec.get("obstacle"):
            rospy.Subscriber(truth_topic(spec["obstacle"]), Odometry, self.on_obstacle, queue_size=50)
        rospy.Subscriber("/%s/odom" % self.name, Odometry, self.on_estimate, queue_size=100)
        rospy.Subscriber("/%s/controller/state" % self.name, ControllerState, self.on_state, queue_size=50)

    @staticmethod
    def xyz(msg):
        p = msg.pose.pose.position
        return (p.x, p.y, p.z)

    @staticmethod
    def vel(msg):
        v = msg.twist.twist.linear
        return (v.x, v.y, v.z)

    def on_target(self, msg):
        with self.lock:
            self.target = self.xyz(msg)
            if self.recording:
                self.target_path.append((msg.header.stamp.to_sec() - self.t0,) + self.target)

    def on_obstacle(self, msg):
        with self.lock:
            self.obstacle = self.xyz(msg)

    def on_state(self, msg):
        with self.lock:
            self.state = msg
            stamp = msg.header.stamp.to_sec()
            if msg.identifying and self.flight_start_s is None:
                self.flight_start_s = stamp
            elif not msg.identifying and self.flight_start_s is not None and self.flight_end_s is None:
                self.flight_end_s = stamp
            if self.recording and msg.mode == ControllerState.TRACK:
                # the identification as the controller last reported it in TRACK (issue 12)
                self.ident = {"enabled": msg.ident_enabled, "valid": msg.ident_valid, "in_use": msg.model_identified,
                              "drag_per_s": msg.ident_drag_per_s, "thrust_speed_mps": msg.ident_thrust_speed_mps,
                              "delay_s": msg.ident_delay_s, "confidence": msg.ident_confidence,
                              "updates": msg.ident_updates, "used_drag_per_s": msg.model_drag_per_s,
                              "used_thrust_speed_mps": msg.model_thrust_speed_mps, "used_latency_s": msg.model_latency_s,
                              "trim_bias": [msg.trim_bias.x, msg.trim_bias.y],
                              "recommended_euler_angle_max_rad": msg.recommended_euler_angle_max,
                              "euler_angle_max_rad": msg.euler_angle_max}
                if msg.model_identified and self.ident_from_s is None and self.t0 is not None:
                    self.ident_from_s = msg.header.stamp.to_sec() - self.t0

    def on_truth(self, msg):
        with self.lock:
            stamp = msg.header.stamp.to_sec()
            p = self.xyz(msg)
            self.truth_hist.append((stamp, p, self.vel(msg)))
            while self.truth_hist and self.truth_hist[0][0] < stamp - TRUTH_HISTORY_S:
                self.truth_hist.pop(0)
            if not self.recording or self.target is None:
                return
            yaw = yaw_of(msg.pose.pose.orientation)
            yaw_err = wrap(math.atan2(self.target[1] - p[1], self.target[0] - p[0]) - yaw)
            o = self.obstacle if self.obstacle is not None else (float("nan"),) * 3
            st = self.state
            self.samples.append((stamp - self.t0, p[0], p[1], p[2], self.target[0], self.target[1], self.target[2],
                                 o[0], o[1], yaw_err,
                                 st.nearest_clearance_m if st else float("inf"),
                                 st.mode if st else 0))

    def on_estimate(self, msg):
        """The estimate against the truth interpolated at the estimate's own stamp."""
        with self.lock:
            if not self.recording or len(self.truth_hist) < 2:
                return
            ts = msg.header.stamp.to_sec()
            stamps = [h[0] for h in self.truth_hist]
            i = bisect.bisect_left(stamps, ts)
            if i == 0 or i >= len(stamps):
                return  # outside the truth we hold: no fair comparison
            (t_a, p_a, v_a), (t_b, p_b, v_b) = self.truth_hist[i - 1], self.truth_hist[i]
            w = (ts - t_a) / (t_b - t_a) if t_b > t_a else 0.0
            p_true = [a + w * (b - a) for a, b in zip(p_a, p_b)]
            v_true = [a + w * (b - a) for a, b in zip(v_a, v_b)]
            p_est, v_est = self.xyz(msg), self.vel(msg)
            self.estimate_err.append((ts - self.t0, math.dist(p_est, p_true), math.dist(v_est, v_true)))

    def mode(self):
        with self.lock:
            return self.state.mode if self.state is not None else None


def path_length(points):
    return sum(math.dist(a[1:4], b[1:4]) for a, b in zip(points, points[1:]))


def rms(values):
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else None


def compute_metrics(rec, cfg):
    samples, spec = rec.samples, rec.spec
    r_s = cfg["standoff_m"]
    band = cfg["settle_band_m"]
    skip = cfg["skip_s"]
    m = {"drone": spec["drone"], "target": spec["target"], "mapping": spec.get("mapping", ""), "samples": len(samples),
         "judged_by": "ground truth (/sim/<name>/truth)"}
    if not samples:
        m["error"] = "no ground-truth samples recorded (is %s and %s published?)" % (
            truth_topic(spec["drone"]), truth_topic(spec["target"]))
        return m
    t = [s[T] for s in samples]
    d = [hdist(s[X:Z], s[TX:TZ]) for s in samples]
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
        od = [hdist(s[X:Z], s[OX:OY + 1]) - radius for s in samples if not math.isnan(s[OX])]
        m["min_obstacle_distance_m"] = min(od) if od else float("nan")
    cl = [s[CLEARANCE] for s in samples if math.isfinite(s[CLEARANCE])]
    m["min_clearance_m"] = min(cl) if cl else None
    tail = [(e, s[YAW_ERR]) for s, e in zip(samples, err) if s[T] >= skip]
    if tail:
        m["tracking_rms_m"] = rms([e for e, _ in tail])
        m["tracking_max_m"] = max(e for e, _ in tail)
        m["yaw_rms_rad"] = rms([y for _, y in tail if math.isfinite(y)])
        m["yaw_rms_deg"] = math.degrees(m["yaw_rms_rad"]) if m["yaw_rms_rad"] is not None else None
    m["target_path_m"] = path_length(rec.target_path)
    m["target_samples"] = len(rec.target_path)
    if rec.estimate_err:
        m["estimate_samples"] = len(rec.estimate_err)
        m["estimate_position_rms_m"] = rms([e[1] for e in rec.estimate_err])
        m["estimate_position_max_m"] = max(e[1] for e in rec.estimate_err)
        m["estimate_velocity_rms_mps"] = rms([e[2] for e in rec.estimate_err])
    m["modes_seen"] = sorted({MODE_NAMES[s[MODE]] for s in samples if 0 <= s[MODE] < len(MODE_NAMES)})
    m["min_xyz"] = [min(s[i] for s in samples) for i in (X, Y, Z)]
    m["max_xyz"] = [max(s[i] for s in samples) for i in (X, Y, Z)]
    if spec.get("geofence"):
        m["geofence"] = spec["geofence"]
    m["identification_flight"] = rec.identification_flight
    if rec.ident is not None:
        m["ident"] = dict(rec.ident, in_use_from_s=rec.ident_from_s)
        truth = rospy.get_param("~plant_truth", {})
        if truth:
            m["ident"]["true_drag_per_s"] = float(truth["drag_per_s"])
            m["ident"]["true_thrust_speed_mps"] = float(truth["thrust_speed_mps"])
            m["ident"]["drag_error"] = abs(rec.ident["drag_per_s"] / float(truth["drag_per_s"]) - 1.0)
            m["ident"]["thrust_error"] = abs(rec.ident["thrust_speed_mps"] / float(truth["thrust_speed_mps"]) - 1.0)
            m["ident"]["product_error"] = abs(rec.ident["drag_per_s"] * rec.ident["thrust_speed_mps"] /
                                              (float(truth["drag_per_s"]) * float(truth["thrust_speed_mps"])) - 1.0)
    m["checks"] = spec.get("checks", {})
    return m


def plot(path, cfg, recorders):
    """One PNG: true distance to the target and true yaw error over time (all drones), then one x-y
    path plot per drone (drone, target, obstacle; like the paper's Fig. 8)."""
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
        t = [x[T] for x in s]
        axes[0].plot(t, [hdist(x[X:Z], x[TX:TZ]) for x in s], label=label)
        axes[1].plot(t, [math.degrees(x[YAW_ERR]) for x in s], label=label)
        ax = axes[2 + k]
        ax.plot([x[TX] for x in s], [x[TY] for x in s], "--", color="tab:red", label=rec.spec["target"] + " (target)")
        ax.plot([x[X] for x in s], [x[Y] for x in s], color="tab:blue", label=rec.name + " (drone)")
        ax.plot(s[0][X], s[0][Y], "o", color="tab:blue")
        ax.plot(s[-1][TX], s[-1][TY], "x", color="tab:red", ms=10, mew=2)
        if rec.spec.get("obstacle") and not math.isnan(s[0][OX]):
            ax.add_patch(plt.Circle((s[0][OX], s[0][OY]), rec.spec.get("obstacle_radius_m", 0.1), color="k", alpha=0.5))
        ax.set_title("path (truth), %s mapping" % rec.spec.get("mapping", ""))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].axhline(r_s, color="k", lw=0.8, ls=":")
    axes[0].axhspan(r_s - cfg["settle_band_m"], r_s + cfg["settle_band_m"], color="g", alpha=0.15)
    axes[0].set_xlabel("time since TRACK [s]")
    axes[0].set_ylabel("true horizontal distance to target [m]")
    axes[1].set_xlabel("time since TRACK [s]")
    axes[1].set_ylabel("true yaw error toward target [deg]")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(cfg["name"] + " (ground truth)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def drone_geofence(drone, common_controller):
    """The drone's own geofence box {min, max} (its controller/geofence, else the fleet's), or None."""
    for source in (drone.get("controller") or {}, common_controller or {}):
        g = source.get("geofence")
        if g and "min" in g and "max" in g:
            return {"min": [float(v) for v in g["min"]], "max": [float(v) for v in g["max"]]}
    return None


def merged_checks(e, name, mapping, override=None):
    """Checks of one drone: experiment.checks, then mapping_checks[mapping], then drone_checks[name],
    then override[mapping] (~checks_override: a test on a mismatched plant asserts its own figures)."""
    checks = dict(e.get("checks", {}))
    checks.update((e.get("mapping_checks") or {}).get(mapping, {}))
    checks.update((e.get("drone_checks") or {}).get(name, {}))
    checks.update((override or {}).get(mapping, {}))
    return checks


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
        if self.cfg["kind"] not in ("static", "obstacle", "tracking"):
            raise ValueError("experiment.kind must be static, obstacle or tracking, got '%s'" % self.cfg["kind"])
        obstacles = e.get("obstacles", {})
        common_controller = rospy.get_param("~controller", {})
        self.specs = []
        for i, d in enumerate(rospy.get_param("~drones")):
            for key in ("name", "target"):
                if key not in d:
                    raise ValueError("~drones[%d].%s missing" % (i, key))
            mapping = d.get("mapping", "model")
            spec = {"drone": d["name"], "target": d["target"], "mapping": mapping,
                    "geofence": drone_geofence(d, common_controller),
                    "checks": merged_checks(e, d["name"], mapping, rospy.get_param("~checks_override", {}))}
            if spec["checks"].get("geofence") and spec["geofence"] is None:
                raise ValueError("drones[%d] (%s): checks.geofence is set but the drone has no controller/geofence"
                                 % (i, d["name"]))
            if self.cfg["kind"] == "tracking" and "min_target_path_m" not in spec["checks"]:
                raise ValueError("experiment %s (tracking): %s needs checks.min_target_path_m (proof the target moved)"
                                 % (self.cfg["name"], d["name"]))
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

    def wait_identification(self):
        """After takeoff a `model` controller flies its identification manoeuvre (identify_after_takeoff);
        TRACK waits until every drone is done with it (or ~identification_timeout_s), so the experiment
        starts on the airframe's identified constants, as an operator would start it."""
        timeout_s = float(rospy.get_param("~identification_timeout_s", 25.0))
        start = rospy.get_time()
        rospy.sleep(0.3)  # the first state after HOVER says whether it started
        while not rospy.is_shutdown() and rospy.get_time() - start < timeout_s:
            if not any(r.state is not None and r.state.identifying for r in self.recorders):
                break
            rospy.sleep(0.1)
        done = {r.name: bool(r.state is not None and r.state.identification_done) for r in self.recorders}
        self.events.append({"t": rospy.get_time(), "request": "identification flight over after %.1f s" %
                            (rospy.get_time() - start), "identified": done})
        for r in self.recorders:
            r.identification_flight = {"duration_s": flight_duration_s(r.flight_start_s, r.flight_end_s, rospy.get_time()),
                                       "identified": done[r.name]}

    def wait_settled(self):
        """TRACK waits until every drone's true horizontal speed has stayed below 0.1 m/s for 1 s (at
        most 8 s; scripts/rest_wait.py), so an experiment starts from rest, as an operator would start
        it. Without it experiment 1 at drag -30 % started while the drone was still flying back from
        its 1 m identification flight and settled in 3.2 s instead of ~2.8 s (the core loop hovers 21 s)."""
        import rest_wait  # scripts/

        def speeds():
            out = []
            for r in self.recorders:
                with r.lock:
                    out.append(math.hypot(r.truth_hist[-1][2][0], r.truth_hist[-1][2][1]) if r.truth_hist
                               else float("inf"))
            return out

        waited, last = rest_wait.wait_until_at_rest(speeds)
        self.events.append({"t": rospy.get_time(), "request": "at rest in hover after %.1f s" % waited,
                            "speeds_mps": [round(v, 3) for v in last]})

    def start_targets(self):
        """Simulation: targets start (from the beginning of their trajectories) when tracking starts,
        so every run sees the same target motion. Absent service (real targets): nothing to do.
        ~start_targets:=false leaves them where they are (the check that a target which never started
        fails the experiment uses it)."""
        if not rospy.get_param("~start_targets", True):
            self.events.append({"t": rospy.get_time(), "request": "targets NOT started (~start_targets false)"})
            return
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
        self.wait_identification()
        self.wait_settled()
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
                  "drones": [compute_metrics(r, self.cfg) for r in self.recorders]}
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


def failures(m, checks):
    """The failed checks of one drone's metrics, as readable sentences (empty: all passed). Tracking
    figures are only judged once the target is known to have moved."""
    out = []
    if "error" in m:
        return [m["error"]]

    def need(key):
        if m.get(key) is None:
            out.append("metric %s missing" % key)
            return False
        return True

    if m["samples"] <= 50:
        out.append("too few ground-truth samples (%d)" % m["samples"])
    if "EMERGENCY" in m["modes_seen"]:
        out.append("went into EMERGENCY")
    if "min_target_distance_m" in checks and need("closest_approach_m") and \
            m["closest_approach_m"] < checks["min_target_distance_m"]:
        out.append("came too close to the target: %.3f m < %.3f m" % (m["closest_approach_m"], checks["min_target_distance_m"]))
    if "min_obstacle_distance_m" in checks and need("min_obstacle_distance_m") and \
            not m["min_obstacle_distance_m"] >= checks["min_obstacle_distance_m"]:
        out.append("came too close to the obstacle: centre to surface %.3f m < %.3f m"
                   % (m["min_obstacle_distance_m"], checks["min_obstacle_distance_m"]))
    if checks.get("geofence"):
        g = m.get("geofence")
        if g is None:
            out.append("no geofence box to check against")
        else:
            for i, axis in enumerate("xyz"):
                if m["min_xyz"][i] < g["min"][i] or m["max_xyz"][i] > g["max"][i]:
                    out.append("left its geofence in %s: flew [%.2f, %.2f], box [%.2f, %.2f]"
                               % (axis, m["min_xyz"][i], m["max_xyz"][i], g["min"][i], g["max"][i]))
    if checks.get("reached") and not m["reached"]:
        out.append("goal not reached (final error %.3f m)" % m["final_error_m"])
    if "max_settling_time_s" in checks:
        s = m["settling_time_s"]
        if s < 0 or s > checks["max_settling_time_s"]:
            out.append("settling time %s > %.2f s" % ("never" if s < 0 else "%.2f s" % s, checks["max_settling_time_s"]))
    if "max_overshoot_m" in checks and m["overshoot_m"] > checks["max_overshoot_m"]:
        out.append("overshoot %.3f m > %.3f m" % (m["overshoot_m"], checks["max_overshoot_m"]))
    moved = True
    if "min_target_path_m" in checks:
        if m["target_path_m"] < checks["min_target_path_m"]:
            moved = False
            out.append("target %s did not move as configured: true path %.2f m < %.2f m (never started?)"
                       % (m.get("target", ""), m["target_path_m"], checks["min_target_path_m"]))
    if "max_target_path_m" in checks and m["target_path_m"] > checks["max_target_path_m"]:
        moved = False
        out.append("target path %.2f m > %.2f m: not the configured trajectory" % (m["target_path_m"], checks["max_target_path_m"]))
    if moved:
        if "max_tracking_rms_m" in checks and need("tracking_rms_m") and m["tracking_rms_m"] > checks["max_tracking_rms_m"]:
            out.append("tracking RMS %.3f m > %.3f m" % (m["tracking_rms_m"], checks["max_tracking_rms_m"]))
        if "max_yaw_rms_deg" in checks and need("yaw_rms_deg") and m["yaw_rms_deg"] > checks["max_yaw_rms_deg"]:
            out.append("yaw RMS %.1f deg > %.1f deg (not facing the target)" % (m["yaw_rms_deg"], checks["max_yaw_rms_deg"]))
    if "max_estimate_position_rms_m" in checks and need("estimate_position_rms_m") and \
            m["estimate_position_rms_m"] > checks["max_estimate_position_rms_m"]:
        out.append("estimate position error RMS %.3f m > %.3f m" % (m["estimate_position_rms_m"], checks["max_estimate_position_rms_m"]))
    if "max_estimate_velocity_rms_mps" in checks and need("estimate_velocity_rms_mps") and \
            m["estimate_velocity_rms_mps"] > checks["max_estimate_velocity_rms_mps"]:
        out.append("estimate velocity error RMS %.3f m/s > %.3f m/s" % (m["estimate_velocity_rms_mps"], checks["max_estimate_velocity_rms_mps"]))
    ident = m.get("ident")
    if "max_ident_error" in checks:  # the identified constants in use, within this fraction of the plant's
        if ident is None or "drag_error" not in ident:
            out.append("no identification reported in TRACK (or ~plant_truth missing)")
        elif not ident["in_use"]:
            out.append("identified constants not in use (valid %s, confidence %.2f)" % (ident["valid"], ident["confidence"]))
        elif max(ident["drag_error"], ident["thrust_error"]) > checks["max_ident_error"]:
            out.append("identified c1 %.3f (true %.3f), c2 %.2f (true %.2f): error > %.0f %%" % (
                ident["drag_per_s"], ident["true_drag_per_s"], ident["thrust_speed_mps"], ident["true_thrust_speed_mps"],
                100 * checks["max_ident_error"]))
    if "max_ident_product_error" in checks:  # c1 c2 (the acceleration per unit tilt), within this fraction
        if ident is None or "product_error" not in ident:
            out.append("no identification reported in TRACK (or ~plant_truth missing)")
        elif ident["product_error"] > checks["max_ident_product_error"]:
            out.append("identified c1 c2 %.2f (true %.2f): error > %.1f %%" % (
                ident["drag_per_s"] * ident["thrust_speed_mps"], ident["true_drag_per_s"] * ident["true_thrust_speed_mps"],
                100 * checks["max_ident_product_error"]))
    if checks.get("ident_rejected"):  # an estimate outside the bounds never reaches the mapping
        if ident is None:
            out.append("no identification reported in TRACK")
        elif ident["valid"] or ident["in_use"] or ident["updates"] == 0:
            out.append("estimate not rejected: valid %s, in use %s, %d windows (c1 %.3f, c2 %.2f)" % (
                ident["valid"], ident["in_use"], ident["updates"], ident["drag_per_s"], ident["thrust_speed_mps"]))
    if "recommended_euler_angle_max_rad" in checks:  # what the controller tells the operator to set
        lo, hi = checks["recommended_euler_angle_max_rad"]
        if ident is None:
            out.append("no identification reported in TRACK")
        elif not lo <= ident["recommended_euler_angle_max_rad"] <= hi:
            out.append("recommended euler_angle_max %.3f rad outside [%.3f, %.3f]" % (
                ident["recommended_euler_angle_max_rad"], lo, hi))
    if "euler_angle_max_rad" in checks:  # the limit the mapping flew with (auto_tilt_limit may raise it)
        lo, hi = checks["euler_angle_max_rad"]
        if ident is None:
            out.append("no identification reported in TRACK")
        elif not lo <= ident.get("euler_angle_max_rad", float("nan")) <= hi:
            out.append("tilt limit in TRACK %.3f rad outside [%.3f, %.3f]" % (
                ident.get("euler_angle_max_rad", float("nan")), lo, hi))
    return out


def flight_duration_s(start_s, end_s, now_s):
    """The identification flight's duration from the controller's own states (the first with
    `identifying`, the first after it without), not from when this node began to wait: a drone that
    reached HOVER before the others had flown part of it by then. 0 if it never flew; to now if it has
    not ended."""
    if start_s is None:
        return 0.0
    return (end_s if end_s is not None else now_s) - start_s


KNOWN_CHECKS = {"min_target_distance_m", "min_obstacle_distance_m", "reached", "geofence", "max_settling_time_s",
                "max_overshoot_m", "max_tracking_rms_m", "max_yaw_rms_deg", "max_estimate_position_rms_m",
                "max_estimate_velocity_rms_mps", "min_target_path_m", "max_target_path_m", "max_ident_error",
                "max_ident_product_error", "ident_rejected", "recommended_euler_angle_max_rad", "euler_angle_max_rad"}


def check_result(tc, result, specs):
    """Every drone's checks; all failures of all drones in one message."""
    tc.assertNotIn("error", result, result.get("error"))
    problems = []
    for m, spec in zip(result["drones"], specs):
        unknown = set(spec["checks"]) - KNOWN_CHECKS
        if unknown:
            problems.append("%s: unknown checks %s" % (spec["drone"], sorted(unknown)))
        problems += ["%s (%s): %s" % (m["drone"], m["mapping"], f) for f in failures(m, spec["checks"])]
    tc.assertEqual(problems, [], "\n".join(problems))


class ExperimentTest(unittest.TestCase):
    def test_experiment(self):
        exp = Experiment()
        result = exp.run()
        check_result(self, result, exp.specs)


def main():
    rospy.init_node("metrics")
    if rospy.get_param("~test", False):
        import junit_unittest  # scripts/: records skips and fixture errors truthfully
        junit_unittest.rosrun("pf_tracker", rospy.get_param("~experiment/name", "experiment"), ExperimentTest, sys.argv)
    else:
        exp = Experiment()
        result = exp.run()
        if "error" in result:
            rospy.logerr(result["error"])
            sys.exit(1)
        for m, spec in zip(result["drones"], exp.specs):
            for f in failures(m, spec["checks"]):
                rospy.logwarn("%s (%s): %s", m["drone"], m["mapping"], f)


if __name__ == "__main__":
    main()
