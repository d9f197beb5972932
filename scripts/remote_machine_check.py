#!/usr/bin/env python3
"""rostest: the drones' stacks really run on the second machine, launched through ssh, and the fleet
flies from there (two test cases in one stack: rostest would bring the whole stack up again for a
second <test>).

For every drone of ~drones (the fleet YAML loaded into this node's namespace) whose `machine` is set:
its nodelet manager, controller and driver are registered with the master, each process descends from
the sshd that remote_stack.py started (roslaunch's remote child ran them in an ssh session) and its
environment's SSH_CONNECTION names the machine's address as the server's; sshd's log shows the key
login. The first side's /pf_manager (map, mocap) is *not* under that sshd.

Then the fleet flies: metrics_node's experiment (TAKEOFF, TRACK, targets started, ~experiment's
checks on ground truth, /sim/<name>/truth), written to ~output_dir like every experiment.

Parameters: ~drones, ~experiment, ~controller, ~output_dir, ~stack (the remote_stack node's name, default /remote_stack), ~timeout_s (60).
"""
import os
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import junit_unittest  # noqa: E402
import metrics_node  # noqa: E402


def ancestors(pid):
    out = []
    while pid > 1:
        try:
            with open("/proc/%d/stat" % pid) as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            break
        out.append(pid)
    return out


def ssh_connection(pid):
    """SSH_CONNECTION of a process (client address, client port, server address, server port), [] if none."""
    with open("/proc/%d/environ" % pid, "rb") as f:
        for item in f.read().split(b"\0"):
            if item.startswith(b"SSH_CONNECTION="):
                return item.decode().split("=", 1)[1].split()
    return []


class RemoteMachineTest(unittest.TestCase):
    def wait_param(self, name, deadline):
        while time.time() < deadline:
            if rospy.has_param(name):
                return rospy.get_param(name)
            time.sleep(0.2)
        self.fail("%s never set: remote_stack did not start its sshd" % name)

    def lookup(self, master, node, deadline):
        while time.time() < deadline:
            try:
                return master.lookupNode(node)
            except rosgraph.MasterError:
                time.sleep(0.5)
        self.fail("%s never registered with the master" % node)

    def pid(self, uri):
        code, msg, pid = xmlrpc.client.ServerProxy(uri).getPid("/remote_machine_check")
        self.assertEqual(code, 1, msg)
        return pid

    def test_1_drone_stacks_run_on_the_second_machine_through_ssh(self):
        stack = rospy.get_param("~stack", "/remote_stack")
        deadline = time.time() + float(rospy.get_param("~timeout_s", 60.0))
        address = self.wait_param(stack + "/address", deadline)
        sshd_pid = self.wait_param(stack + "/sshd_pid", deadline)
        remote = [d["name"] for d in rospy.get_param("~drones") if d.get("machine")]
        self.assertGreaterEqual(len(remote), 2, "the test fleet must put two drones on the machine")
        master = rosgraph.Master("/remote_machine_check")
        for drone in remote:
            for node in ("manager", "controller", "ardrone_driver"):
                name = "/%s/%s" % (drone, node)
                uri = self.lookup(master, name, deadline)
                pid = self.pid(uri)
                self.assertIn(sshd_pid, ancestors(pid), "%s (pid %d) was not started under sshd %d"
                              % (name, pid, sshd_pid))
                ssh = ssh_connection(pid)
                self.assertEqual(ssh[2:3], [address], "%s: SSH_CONNECTION %s does not name %s" % (name, ssh, address))
        pf_manager = self.pid(self.lookup(master, "/pf_manager", deadline))
        self.assertNotIn(sshd_pid, ancestors(pf_manager), "the map and mocap stay on the first side")
        log = open(rospy.get_param(stack + "/sshd_log")).read()
        self.assertIn("Accepted publickey for", log)

    def test_2_the_fleet_flies_from_the_second_machine(self):
        exp = metrics_node.Experiment()
        result = exp.run()
        metrics_node.check_result(self, result, exp.specs)


def main():
    rospy.init_node("remote_machine_check")
    junit_unittest.rosrun("pf_tracker", "remote_machines", RemoteMachineTest, sys.argv)


if __name__ == "__main__":
    main()
