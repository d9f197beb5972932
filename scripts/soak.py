#!/usr/bin/env python3
"""`make soak`: hours of flight in minutes' worth of faults. One drone tracks a walking person on the
full stack for --minutes (default 30) through a lossy, jittery link with random short blackouts
(ardrone_link_proxy) and random short mocap dropouts of the drone and the person
(mocap_fault_injector), all seeded. Every --period seconds it records, per process of the stack, the
resident memory (VmRSS) and CPU use, the controller's latency (ControllerState stamp = the mocap stamp
of the step, against its arrival) and the tracking error from ground truth.

Writes report/soak.json (every sample), report/soak.md (a table: per process RSS after warm-up / at the
end / growth, CPU; latency p50/p99 in the first and last fifth; tracking RMS per fifth) and
report/soak.png, prints progress (minutes done of total, time left), and fails (exit 1) when

  - a process's RSS grew by more than --rss-growth-mb (default 8 MB) between the end of the warm-up
    (the first fifth) and the end, or
  - the latency p50 of the last fifth exceeds the first fifth's by more than --latency-drift-ms (1 ms),
  - the stack died, or the drone was not flying (HOVER/TRACK) for at least 90 % of the time.

    scripts/soak.py [--minutes 30] [--period 5] [--seed 1] [--report report] [--junit FILE]
"""
import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import rostest_isolated  # noqa: E402  (the loopback block allocator)

DRONE, TARGET = "drone_s", "person_s"


def soak_files(tmp, minutes, seed):
    """Fleet YAML, mocap faults and link faults for one seeded soak; returns their paths."""
    rng = random.Random(seed)
    duration = minutes * 60.0
    fleet = os.path.join(tmp, "fleet_soak.yaml")
    with open(fleet, "w") as f:
        f.write("""drones:
  - {name: %(d)s, ip: 127.0.0.62, driver_ip: 127.0.0.63, x: -1.0, y: 0.0, target: %(t)s, mapping: model}
controller:
  mocap_rate_hz: 120
  own_lost_land_after_s: 3.0
  geofence: {min: [-4.0, -4.0, 0.0], max: [4.0, 4.0, 2.8]}
bodies:
  - {name: %(d)s, role: drone}
  - name: %(t)s
    role: target
    trajectory: {type: walking_person, start: [0.0, 0.0, 1.2], area_min: [-2.5, -2.5], area_max: [2.5, 2.5],
                 speed_max: 1.0, turn_rate_max: 1.0, seed: %(s)d}
""" % {"d": DRONE, "t": TARGET, "s": seed})
    # Mocap: a dropout of the drone (0.05-0.5 s, well under the 3 s landing rung) or of the person
    # (0.1-1 s) every ~20 s on average.
    mocap = os.path.join(tmp, "mocap_soak.yaml")
    with open(mocap, "w") as f:
        t = 10.0
        while t < duration:
            body = DRONE if rng.random() < 0.5 else TARGET
            length = rng.uniform(0.05, 0.5) if body == DRONE else rng.uniform(0.1, 1.0)
            f.write("- {body: %s, type: off, start_s: %.2f, end_s: %.2f}\n" % (body, t, t + length))
            t += rng.expovariate(1.0 / 20.0) + length
    # Link: 5 % loss and 10 ms jitter throughout, a 0.3-1.0 s blackout every ~60 s on average.
    link = os.path.join(tmp, "link_soak.yaml")
    phases, t = [], 20.0
    while t < duration:
        length = rng.uniform(0.3, 1.0)
        phases.append("{start_s: %.2f, end_s: %.2f, blackout: true}" % (t, t + length))
        t += rng.expovariate(1.0 / 60.0) + length
    with open(link, "w") as f:
        f.write("all: {seed: %d, loss_rate: 0.05, jitter_s: 0.01, phases: [%s]}\n" % (seed, ", ".join(phases)))
    return fleet, mocap, link


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def node_pids(master):
    """{node name: pid} of every node registered with the master."""
    code, _, state = master.getSystemState("/soak")
    nodes = set()
    for group in state:
        for _, names in group:
            nodes.update(names)
    pids = {}
    for n in sorted(nodes):
        try:
            code, _, uri = master.lookupNode("/soak", n)
            if code == 1:
                code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/soak")
                if code == 1:
                    pids[n] = pid
        except (OSError, xmlrpc.client.Error):
            pass
    return pids


def proc_sample(pid):
    """(RSS MB, CPU seconds) of a process, or None when it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            rss_kb = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        ticks = os.sysconf("SC_CLK_TCK")
        return rss_kb / 1024.0, (int(fields[11]) + int(fields[12])) / ticks
    except (OSError, StopIteration, ValueError, IndexError):
        return None


def percentile(values, p):
    if not values:
        return float("nan")
    v = sorted(values)
    return v[min(len(v) - 1, int(round(p / 100.0 * (len(v) - 1))))]


class Flyer:
    """The ROS side inside the soak process: keeps the drone tracking, records latency and error."""

    def __init__(self):
        import rospy
        from nav_msgs.msg import Odometry
        from pf_tracker.msg import ControllerState
        from pf_tracker.srv import SetMode
        self.rospy = rospy
        rospy.init_node("soak", anonymous=False, disable_signals=True)
        self.lock = threading.Lock()
        self.latencies_ms, self.errors, self.modes = [], [], []
        self.drone_xy = self.target_xy = None
        rospy.Subscriber("/%s/controller/state" % DRONE, ControllerState, self.on_state, queue_size=200)
        rospy.Subscriber("/sim/%s/truth" % DRONE, Odometry, self.on_drone, queue_size=50)
        rospy.Subscriber("/sim/%s/truth" % TARGET, Odometry, self.on_target, queue_size=50)
        rospy.wait_for_service("/%s/controller/set_mode" % DRONE, timeout=60.0)
        self.set_mode = rospy.ServiceProxy("/%s/controller/set_mode" % DRONE, SetMode)
        self.mode = None
        self.takeoffs = 0

    def on_state(self, msg):
        now = self.rospy.Time.now()
        with self.lock:
            self.mode = msg.mode_name
            if msg.header.stamp.to_sec() > 0 and msg.mode_name == "TRACK" and not msg.hold_reason:
                self.latencies_ms.append((now - msg.header.stamp).to_sec() * 1000.0)

    def on_drone(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.drone_xy = (p.x, p.y)

    def on_target(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.target_xy = (p.x, p.y)

    def keep_tracking(self):
        """Takes off again after a failsafe landing, and asks for TRACK whenever it hovers."""
        mode = self.mode
        if mode == "LANDED":
            if self.set_mode("TAKEOFF").success:
                self.takeoffs += 1
        elif mode == "HOVER":
            self.set_mode("TRACK")
        with self.lock:
            self.modes.append(mode)
            if self.drone_xy and self.target_xy and mode == "TRACK":
                d = ((self.drone_xy[0] - self.target_xy[0]) ** 2 + (self.drone_xy[1] - self.target_xy[1]) ** 2) ** 0.5
                self.errors.append(abs(d - 1.0))

    def take(self):
        with self.lock:
            out = (self.latencies_ms, self.errors, self.modes)
            self.latencies_ms, self.errors, self.modes = [], [], []
        return out


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--period", type=float, default=5.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--report", default=os.path.join(PKG, "report"))
    parser.add_argument("--rss-growth-mb", type=float, default=8.0)
    parser.add_argument("--latency-drift-ms", type=float, default=1.0)
    parser.add_argument("--junit", default="")
    args = parser.parse_args(argv)
    os.makedirs(args.report, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="pf_soak_")
    fleet, mocap, link = soak_files(tmp, args.minutes, args.seed)
    net, lock = rostest_isolated.take_block()
    port = free_port()
    env = dict(os.environ, PF_LOOPBACK_NET=net, ROS_MASTER_URI="http://127.0.0.1:%d" % port)
    os.environ.update(env)
    log = open(os.path.join(args.report, "soak_roslaunch.log"), "w")
    stack = subprocess.Popen(
        ["roslaunch", "-p", str(port), "pf_tracker", "full_stack.launch", "fleet:=" + fleet, "headless:=true",
         "rviz:=false", "map:=" + os.path.join(PKG, "config", "scenarios", "map_open.yaml"),
         "mocap_faults:=" + mocap, "targets_autostart:=true"],
        env=env, stdout=log, stderr=subprocess.STDOUT, preexec_fn=os.setsid)
    proxy = subprocess.Popen(["rosrun", "pf_tracker", "ardrone_link_proxy",
                              "--listen", "127.0.0.63", "--drone", "127.0.0.62", "--faults", link],
                             env=env, stdout=log, stderr=subprocess.STDOUT)
    samples, problems = [], []
    started = time.time()
    try:
        master = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
        flyer = Flyer()
        total = args.minutes * 60.0
        next_sample = time.time() + args.period
        while time.time() - started < total:
            if stack.poll() is not None or proxy.poll() is not None:
                problems.append("the stack or the link proxy died after %.0f s" % (time.time() - started))
                break
            flyer.keep_tracking()
            time.sleep(0.5)
            if time.time() < next_sample:
                continue
            next_sample += args.period
            lat, err, modes = flyer.take()
            procs = {}
            for name, pid in node_pids(master).items():
                s = proc_sample(pid)
                if s:
                    procs[name] = {"pid": pid, "rss_mb": round(s[0], 2), "cpu_s": round(s[1], 2)}
            flying = sum(1 for m in modes if m in ("HOVER", "TRACK")) / max(1, len(modes))
            samples.append({"t_s": round(time.time() - started, 1), "procs": procs,
                            "latency_p50_ms": percentile(lat, 50), "latency_p99_ms": percentile(lat, 99),
                            "latencies": len(lat), "tracking_rms_m": (sum(e * e for e in err) / len(err)) ** 0.5
                            if err else float("nan"), "flying_fraction": flying, "takeoffs": flyer.takeoffs})
            done = time.time() - started
            print("soak: %.1f of %.1f min, %d processes, RSS %.0f MB, latency p50 %.2f ms, ~%.1f min left" % (
                done / 60, args.minutes, len(procs), sum(p["rss_mb"] for p in procs.values()),
                samples[-1]["latency_p50_ms"], (total - done) / 60), flush=True)
    finally:
        proxy.send_signal(signal.SIGINT)
        os.killpg(stack.pid, signal.SIGINT)
        for p in (proxy, stack):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        lock.close()
    return report(samples, problems, args)


def report(samples, problems, args):
    n = len(samples)
    if n < 5:
        problems.append("only %d samples: too short a soak to judge" % n)
        first = last = samples
    else:
        first, last = samples[: max(1, n // 5)], samples[-max(1, n // 5):]
    rows = []
    names = sorted({k for s in samples for k in s["procs"]})
    for name in names:
        warm = [s["procs"][name] for s in first if name in s["procs"]]
        end = [s["procs"][name] for s in last if name in s["procs"]]
        if not warm or not end:
            problems.append("process %s was not there all along" % name)
            continue
        growth = end[-1]["rss_mb"] - warm[-1]["rss_mb"]
        span = samples[-1]["t_s"] - samples[0]["t_s"]
        cpu = (end[-1]["cpu_s"] - warm[0]["cpu_s"]) / max(1.0, span) * 100.0
        rows.append((name, warm[-1]["rss_mb"], end[-1]["rss_mb"], growth, cpu))
        if growth > args.rss_growth_mb:
            problems.append("%s: RSS grew %.1f MB (bound %.1f MB)" % (name, growth, args.rss_growth_mb))
    lat_first = percentile([s["latency_p50_ms"] for s in first if s["latencies"]], 50)
    lat_last = percentile([s["latency_p50_ms"] for s in last if s["latencies"]], 50)
    if lat_last - lat_first > args.latency_drift_ms:
        problems.append("latency p50 drifted from %.2f to %.2f ms (bound +%.1f ms)" % (lat_first, lat_last,
                                                                                       args.latency_drift_ms))
    flying = sum(s["flying_fraction"] for s in samples) / max(1, n)
    if flying < 0.9:
        problems.append("flying only %.0f %% of the time" % (100 * flying))
    lines = ["| process | RSS after warm-up [MB] | RSS at the end [MB] | growth [MB] | CPU [%] |", "|---|---|---|---|---|"]
    lines += ["| %s | %.1f | %.1f | %+.1f | %.1f |" % r for r in rows]
    lines += ["", "| | first fifth | last fifth |", "|---|---|---|",
              "| controller latency p50 [ms] | %.2f | %.2f |" % (lat_first, lat_last),
              "| tracking RMS [m] | %.3f | %.3f |" % (
                  percentile([s["tracking_rms_m"] for s in first], 50), percentile([s["tracking_rms_m"] for s in last], 50)),
              "", "%.1f minutes, %d samples, flying %.0f %% of the time, %d takeoffs (the first included; more are"
              " re-takeoffs after failsafe landings)." % (
                  (samples[-1]["t_s"] if samples else 0) / 60.0, n, 100 * flying, samples[-1]["takeoffs"] if samples else 0),
              "Processes are what the master lists: a nodelet's row is its loader, the nodelets run in /pf_manager."]
    lines += ["", "Verdict: %s" % ("PASS" if not problems else "FAIL: " + "; ".join(problems))]
    table = "\n".join(lines)
    with open(os.path.join(args.report, "soak.json"), "w") as f:
        json.dump({"samples": samples, "problems": problems}, f, indent=1)
    with open(os.path.join(args.report, "soak.md"), "w") as f:
        f.write(table + "\n")
    plot(samples, os.path.join(args.report, "soak.png"))
    print("\n" + table)
    if args.junit:
        write_junit(args.junit, problems, n)
    return 1 if problems else 0


def plot(samples, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    if not samples:
        return
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t = [s["t_s"] / 60 for s in samples]
    for name in sorted({k for s in samples for k in s["procs"]}):
        a.plot(t, [s["procs"].get(name, {}).get("rss_mb", float("nan")) for s in samples], label=name)
    a.set_ylabel("RSS [MB]")
    a.legend(fontsize=6)
    b.plot(t, [s["latency_p50_ms"] for s in samples], label="p50")
    b.plot(t, [s["latency_p99_ms"] for s in samples], label="p99")
    b.set_ylabel("controller latency [ms]")
    b.set_xlabel("time [min]")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def write_junit(path, problems, n):
    import xml.etree.ElementTree as ET
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    root = ET.Element("testsuite", name="soak", tests="1", failures=str(1 if problems else 0), errors="0")
    case = ET.SubElement(root, "testcase", classname="soak", name="short_soak_%d_samples" % n)
    if problems:
        ET.SubElement(case, "failure", message="; ".join(problems))
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
