#!/usr/bin/env python3
"""Starts the full stack with the drones on a second "computer": an sshd of its own on a second
loopback address (scripts/loopback_sshd.py), reached by roslaunch's remote <machine> path (paramiko,
the machine's address, user, ssh port and env-loader). The master, the map, mocap and the emulator stay
on the first address. Used by test/integration/remote_machines.test; by hand (a master running):

    rosrun pf_tracker remote_stack.py _fleet_template:=$(rospack find pf_tracker)/test/integration/remote_machines.yaml

Parameters:
  ~fleet_template  fleet YAML whose `machines` entries get, at run time, the sshd's address
                   (<PF_LOOPBACK_NET>.<~machine_host>), ssh_port, user and env_loader
  ~machine_host    last byte of the second address (default 2)
  ~launch_args     extra full_stack.launch arguments (default "headless:=true targets_autostart:=false")
Publishes on the parameter server, for the checks: ~address (the second address), ~sshd_pid,
~sshd_log (path of sshd's log).

ROS_IP is not set to the loopback addresses: roscpp binds its TCPROS server to 127.0.0.1 only when
ROS_IP starts with "127." (TransportTCP, "only localhost allowed"), so a node advertising 127.77.K.2
could not be reached. Both sides keep the environment's ROS_IP/hostname; where a node runs is proven
by its process instead (under this sshd, SSH_CONNECTION naming the second address). On shutdown: the stack is stopped (the fleet node stops the remote
roslaunch child over ssh), then sshd, then any process still left under that sshd (by pid).
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading

import rospy
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loopback_sshd  # noqa: E402


def workspace_env_sh():
    """catkin's devel/env.sh of the workspace that holds pf_tracker (the env-loader's last step)."""
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
        env_sh = os.path.join(prefix, "env.sh")
        if prefix and os.path.exists(env_sh) and os.path.isdir(os.path.join(prefix, "lib", "pf_tracker")):
            return env_sh
    raise RuntimeError("remote_stack: no catkin env.sh of a workspace with pf_tracker in CMAKE_PREFIX_PATH")


def descendants(pid):
    """Pids of every process below pid (from /proc), deepest last."""
    children = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def main():
    rospy.init_node("remote_stack", disable_signals=True)
    net = os.environ.get("PF_LOOPBACK_NET", "127.0.0")
    address = "%s.%d" % (net, int(rospy.get_param("~machine_host", 2)))
    workdir = tempfile.mkdtemp(prefix="pf_remote_")
    sshd = loopback_sshd.LoopbackSshd(address, workdir)
    sshd.start()
    rospy.loginfo("remote_stack: sshd on %s:%d (pid %d), workdir %s", address, sshd.port, sshd.proc.pid, workdir)

    ros_home = os.environ.get("ROS_HOME", os.path.join(os.environ.get("HOME", "/root"), ".ros"))
    loader = sshd.write_env_loader(os.path.join(workdir, "env_loader.sh"), workspace_env_sh(),
                                   dict({"ROS_HOME": ros_home, "PF_LOOPBACK_NET": net},
                                        **{k: os.environ[k] for k in ("ROS_IP", "ROS_HOSTNAME") if k in os.environ}))
    with open(rospy.get_param("~fleet_template")) as f:
        fleet = yaml.safe_load(f)
    for m in fleet.get("machines", []):
        m.update({"address": address, "ssh_port": sshd.port, "user": sshd.user, "env_loader": loader})
    fleet_file = os.path.join(workdir, "fleet.yaml")
    with open(fleet_file, "w") as f:
        yaml.safe_dump(fleet, f)

    env = sshd.client_env(os.environ)
    args = rospy.get_param("~launch_args", "headless:=true targets_autostart:=false").split()
    launch = subprocess.Popen(["roslaunch", "pf_tracker", "full_stack.launch", "fleet:=" + fleet_file] + args,
                              env=env)
    rospy.set_param("~address", address)
    rospy.set_param("~sshd_pid", sshd.proc.pid)
    rospy.set_param("~sshd_log", sshd.log_file)

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    while not stop.is_set() and launch.poll() is None:
        stop.wait(0.2)
    if launch.poll() is not None:
        rospy.logerr("remote_stack: full_stack.launch ended by itself (%d)", launch.returncode)
    else:
        launch.send_signal(signal.SIGINT)
        try:
            launch.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            launch.kill()
            launch.wait()
    sshd_pid = sshd.proc.pid
    left = descendants(sshd_pid)
    sshd.stop()
    for pid in reversed(left):  # what the remote roslaunch child did not stop: ours, by pid
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if left:
        rospy.logwarn("remote_stack: killed %d process(es) left under sshd", len(left))
    log = sshd.log()
    rospy.loginfo("remote_stack: sshd log:\n%s", log)
    shutil.rmtree(workdir, ignore_errors=True)
    rospy.signal_shutdown("remote_stack stopped")


if __name__ == "__main__":
    main()
