"""scripts/fleet_launch.py: the generated launch wires machines, and bad fleets are named errors."""
import os
import sys
import unittest
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "scripts"))
import fleet_launch  # noqa: E402

FLEET = {
    "machines": [{"name": "ground2", "address": "192.168.1.20", "env_loader": "/opt/pf/env.sh", "user": "lab",
                  "ssh_port": 2222}],
    "drones": [
        {"name": "a", "ip": "127.0.0.20", "target": "person"},
        {"name": "b", "ip": "127.0.0.21", "target": "person", "machine": "ground2"},
    ],
}


class FleetLaunchTest(unittest.TestCase):
    def test_machine_is_declared_and_its_drone_runs_there_with_its_own_manager(self):
        drones = fleet_launch.parse_fleet({k: (list(v) if isinstance(v, list) else v) for k, v in FLEET.items()})
        root = ET.fromstring(fleet_launch.generate(drones, sim=True, manager="/pf_manager"))
        machines = root.findall("machine")
        self.assertEqual(len(machines), 1)
        self.assertEqual(machines[0].get("name"), "ground2")
        self.assertEqual(machines[0].get("address"), "192.168.1.20")
        self.assertEqual(machines[0].get("env-loader"), "/opt/pf/env.sh")
        self.assertEqual(machines[0].get("user"), "lab")
        self.assertEqual(machines[0].get("ssh-port"), "2222")
        includes = {inc.find("arg[@name='drone']").get("value"): {a.get("name"): a.get("value") for a in inc}
                    for inc in root.findall("include")}
        self.assertEqual(includes["b"]["machine"], "ground2")
        self.assertEqual(includes["b"]["manager"], "", "a manager cannot span machines")
        self.assertEqual(includes["a"]["manager"], "/pf_manager")
        self.assertNotIn("machine", includes["a"])

    def test_own_manager_gives_a_drone_its_manager_on_this_machine(self):
        doc = {"drones": [{"name": "a", "ip": "127.0.0.20", "target": "p", "own_manager": True},
                          {"name": "b", "ip": "127.0.0.21", "target": "p"}]}
        root = ET.fromstring(fleet_launch.generate(fleet_launch.parse_fleet(doc), manager="/pf_manager"))
        includes = {inc.find("arg[@name='drone']").get("value"): {a.get("name"): a.get("value") for a in inc}
                    for inc in root.findall("include")}
        self.assertEqual(includes["a"]["manager"], "", "drone.launch starts /a/manager")
        self.assertNotIn("machine", includes["a"])
        self.assertEqual(includes["b"]["manager"], "/pf_manager")
        with self.assertRaisesRegex(fleet_launch.FleetError, r"drones\[0\].own_manager must be true or false"):
            fleet_launch.parse_fleet({"drones": [{"name": "a", "ip": "1", "target": "p", "own_manager": "yes"}]})

    def test_unknown_machine_and_bad_machine_entries_are_named(self):
        bad = {"drones": [{"name": "a", "ip": "127.0.0.20", "target": "p", "machine": "nowhere"}]}
        with self.assertRaisesRegex(fleet_launch.FleetError, "machine 'nowhere' is not in the fleet's machines"):
            fleet_launch.parse_fleet(bad)
        with self.assertRaisesRegex(fleet_launch.FleetError, r"machines\[0\].address"):
            fleet_launch.parse_fleet({"machines": [{"name": "m"}], "drones": FLEET["drones"][:1]})
        with self.assertRaisesRegex(fleet_launch.FleetError, "unknown keys"):
            fleet_launch.parse_fleet({"machines": [{"name": "m", "address": "x", "ros_root": "/"}],
                                      "drones": FLEET["drones"][:1]})


if __name__ == "__main__":
    unittest.main()
