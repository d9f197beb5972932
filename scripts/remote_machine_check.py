#!/usr/bin/env python3
"""rostest: the drones' stacks really run on the second machine, launched through ssh.

For every drone of ~drones (the fleet YAML loaded into this node's namespace) whose `machine` is set:
its nodelet manager, controller and driver are registered with the master at a URI on the machine's
address (they advertise ROS_IP of the env-loader), and each process descends from the sshd that
remote_stack.py started (roslaunch's remote child ran them in an ssh session), and sshd's log shows the
key login. The first side's /pf_manager (map, mocap) is *not* on that address.

Parameters: ~drones, ~stack (the remote_stack node's name, default /remote_stack), ~timeout_s (60).
"""
import os
import sys
import time
import unittest
import xmlrpc.client
from urllib.parse import urlparse

import rosgraph
import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import junit_unittest  # noqa: E402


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

    def test_drone_stacks_run_on_the_second_machine_through_ssh(self):
        stack = rospy.get_param("~stack", "/remote_stack")
        deadline = time.time() + float(rospy.get_param("~timeout_s", 60.0))
        address = self.wait_param(stack + "/address", deadline)
        sshd_pid = self.wait_param(stack + "/sshd_pid", deadline)
        first = self.wait_param(stack + "/first_address", deadline)
        remote = [d["name"] for d in rospy.get_param("~drones") if d.get("machine")]
        self.assertGreaterEqual(len(remote), 2, "the test fleet must put two drones on the machine")
        master = rosgraph.Master("/remote_machine_check")
        for drone in remote:
            for node in ("manager", "controller", "ardrone_driver"):
                name = "/%s/%s" % (drone, node)
                uri = self.lookup(master, name, deadline)
                self.assertEqual(urlparse(uri).hostname, address, "%s is at %s, not on the machine" % (name, uri))
                code, msg, pid = xmlrpc.client.ServerProxy(uri).getPid("/remote_machine_check")
                self.assertEqual(code, 1, msg)
                self.assertIn(sshd_pid, ancestors(pid), "%s (pid %d) was not started under sshd %d"
                              % (name, pid, sshd_pid))
        pf_manager = self.lookup(master, "/pf_manager", deadline)
        self.assertEqual(urlparse(pf_manager).hostname, first, "the map and mocap stay on the first address")
        log = open(rospy.get_param(stack + "/sshd_log")).read()
        self.assertIn("Accepted publickey for", log)


def main():
    rospy.init_node("remote_machine_check")
    junit_unittest.rosrun("pf_tracker", "remote_machine_check", RemoteMachineTest, sys.argv)


if __name__ == "__main__":
    main()
