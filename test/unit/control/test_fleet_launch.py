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

    def test_euler_angle_max_reaches_the_drone_launch_and_bad_values_are_named(self):
        doc = {"drones": [{"name": "a", "ip": "127.0.0.20", "target": "p", "euler_angle_max": 0.44},
                          {"name": "b", "ip": "127.0.0.21", "target": "p"}]}
        root = ET.fromstring(fleet_launch.generate(fleet_launch.parse_fleet(doc)))
        includes = {inc.find("arg[@name='drone']").get("value"): {a.get("name"): a.get("value") for a in inc}
                    for inc in root.findall("include")}
        self.assertEqual(includes["a"]["euler_angle_max"], "0.44")
        self.assertNotIn("euler_angle_max", includes["b"], "drone.launch's default (0.21) for the others")
        for bad in (0.0, 0.6, "0.3", True, -0.1):
            with self.assertRaisesRegex(fleet_launch.FleetError, r"drones\[0\].euler_angle_max must be a tilt limit in \(0, 0.52\]"):
                fleet_launch.parse_fleet({"drones": [{"name": "a", "ip": "1", "target": "p", "euler_angle_max": bad}]})

    def test_unknown_machine_and_bad_machine_entries_are_named(self):
        bad = {"drones": [{"name": "a", "ip": "127.0.0.20", "target": "p", "machine": "nowhere"}]}
        with self.assertRaisesRegex(fleet_launch.FleetError, "machine 'nowhere' is not in the fleet's machines"):
            fleet_launch.parse_fleet(bad)
        with self.assertRaisesRegex(fleet_launch.FleetError, r"machines\[0\].address"):
            fleet_launch.parse_fleet({"machines": [{"name": "m"}], "drones": FLEET["drones"][:1]})
        with self.assertRaisesRegex(fleet_launch.FleetError, "unknown keys"):
            fleet_launch.parse_fleet({"machines": [{"name": "m", "address": "x", "ros_root": "/"}],
                                      "drones": FLEET["drones"][:1]})


    def test_unknown_keys_of_mixed_types_are_named_not_a_type_error(self):
        # fuzz finding (fleet_yaml, CI): YAML keys 0 and 'seed' made sorted() raise TypeError
        bad = {"drones": [{"name": "a", "ip": "127.0.0.20", "target": "p", 0: 1, "seed": 2, None: 3}]}
        with self.assertRaisesRegex(fleet_launch.FleetError, r"drones\[0\] has unknown keys \['0', 'None', 'seed'\]"):
            fleet_launch.parse_fleet(bad)
        with self.assertRaisesRegex(fleet_launch.FleetError, "unknown keys"):
            fleet_launch.parse_fleet({"machines": [{"name": "m", "address": "x", 1.5: "/"}],
                                      "drones": FLEET["drones"][:1]})

    def test_formation_starts_the_formation_nodelet_with_its_parameters(self):
        doc = {"drones": [{"name": n, "ip": "127.0.0.2%d" % i, "target": "person"} for i, n in enumerate("abc")],
               "formations": [{"name": "ring", "target": "person", "drones": ["a", "b", "c"], "even_spacing": True,
                               "slots": [{"bearing_deg": 180}], "frame": "world"}]}
        drones = fleet_launch.parse_fleet(doc)
        formations = fleet_launch.parse_formations(doc, drones)
        root = ET.fromstring(fleet_launch.generate(drones, manager="/pf_manager", formations=formations))
        node = root.find("node[@name='formation']")
        self.assertIsNotNone(node)
        self.assertEqual(node.get("args"), "load pf_tracker/FormationNodelet /pf_manager")
        params = [r for r in root.findall("rosparam") if r.get("ns") == "/formation"]
        self.assertEqual(len(params), 1)
        import yaml
        loaded = yaml.safe_load(params[0].text)
        self.assertEqual(loaded["drones"], ["a", "b", "c"])
        self.assertEqual(loaded["formations"][0]["slots"], [{"bearing_deg": 180}])
        # without formations: no formation node
        self.assertIsNone(ET.fromstring(fleet_launch.generate(drones)).find("node[@name='formation']"))
        # with its own manager per drone it runs standalone
        root = ET.fromstring(fleet_launch.generate(drones, manager="", formations=formations))
        self.assertEqual(root.find("node[@name='formation']").get("args"), "standalone pf_tracker/FormationNodelet")

    def test_bad_formations_are_named(self):
        drones = fleet_launch.parse_fleet({"drones": [{"name": "a", "ip": "127.0.0.20", "target": "person"},
                                                      {"name": "b", "ip": "127.0.0.21", "target": "box"}]})
        cases = [
            ({"name": "r", "target": "person", "drones": ["zz"]}, "'zz' is not a drone of the fleet"),
            ({"name": "r", "target": "person", "drones": ["b"]}, "'b' tracks 'box', not the formation's target"),
            ({"name": "r", "target": "person", "slots": [{"bearing": 1}]}, r"slots\[0\] must be a mapping of"),
            ({"name": "r", "target": "person", "slots": [{"bearing_deg": "x"}]}, r"slots\[0\].bearing_deg must be a number"),
            ({"name": "r", "target": "person", "frame": "body"}, "frame must be 'heading' or 'world'"),
            ({"name": "r", "target": "person", "spacing": 1}, "unknown keys"),
            ({"target": "person"}, r"formations\[0\].name must be a non-empty string"),
        ]
        for f, pattern in cases:
            with self.assertRaisesRegex(fleet_launch.FleetError, pattern):
                fleet_launch.parse_formations({"formations": [f]}, drones)
        with self.assertRaisesRegex(fleet_launch.FleetError, "already in formation 'r'"):
            fleet_launch.parse_formations({"formations": [{"name": "r", "target": "person", "drones": ["a"]},
                                                          {"name": "s", "target": "person", "drones": ["a"]}]}, drones)


if __name__ == "__main__":
    unittest.main()
