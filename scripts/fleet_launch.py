#!/usr/bin/env python3
"""Generates the per-drone part of the stack from a fleet YAML (crazyswarm-style: one list, no copied
launch files). Prints a roslaunch XML that includes launch/drone.launch once per drone, in the drone's
namespace, with the drone's arguments and its controller parameter overrides.

    fleet_launch.py config/fleet_two.yaml [sim:=true] [manager:=/pf_manager] [map:=<map config>] > /tmp/fleet.launch

Fleet YAML (top-level keys; the same file configures the simulated world, see doc/readme/controller.md):

    drones:                     # the fleet, also the emulator's list (it reads name, ip, x, y, z, yaw)
      - name: drone1            # namespace and mocap body name
        ip: 127.0.0.20          # the emulator's address (sim) or the drone's (sim:=false)
        real_ip: 192.168.1.1    # optional: the driver uses it instead of ip when sim:=false
        driver_ip: 127.0.0.28   # optional (sim): the driver talks here instead (e.g. a UDP proxy)
        x: -4.2                 # sim only: start position and heading [m, rad]
        target: person          # mocap body this drone tracks
        mapping: model          # paper | model
        controller: {...}       # optional ControllerNodelet parameters (gains, geofence, ...)
        euler_angle_max: 0.30   # optional: this drone's tilt limit at connect [rad] (0, 0.52], driver
                                # and controller (default 0.21). On a weak airframe the controller
                                # raises it itself after the identification flight (controller:
                                # {auto_tilt_limit: false} keeps it; doc/readme/sweep.md)
        own_manager: true       # optional: driver and controller in a nodelet manager of their own
                                # (/<name>/manager, respawned) instead of the shared one: a crash of
                                # this drone's nodelets takes down nothing else (doc/readme/faults.md)
    controller: {...}           # optional parameters common to every drone (per-drone ones win)
    formations:                 # optional: drones around one target, each in its own slot
      - name: ring              # (FormationNodelet /formation; keys: doc/readme/controller.md)
        target: person          # every member's `target` must be this body
        drones: [drone1, drone2, drone3]
        even_spacing: true      # one slot per member, 360/N deg apart (re-spaced on join/leave)
        slots: [{bearing_deg: 180}]   # or explicit slots {bearing_deg, radius_m, height_m}
        radius_m: 1.5
        height_m: 1.2
        frame: heading          # heading: turns with the target's walking direction; world: fixed
    machines:                   # optional: other ground PCs (roslaunch <machine>); a drone with
      - {name: ground2, address: 192.168.1.20, env_loader: /opt/pf_tracker/env.sh, user: lab}
                                # (optional ssh_port, timeout: roslaunch's ssh-port and timeout)
                                # `machine: ground2` runs its driver and controller there, in a
                                # nodelet manager of its own (a manager cannot span machines)

Used by scripts/fleet_spawner.py (which full_stack.launch starts); also usable by hand, e.g. to
write one launch file per machine.
"""
import os
import sys
import xml.sax.saxutils as su

import yaml

DRONE_KEYS = {"name", "ip", "real_ip", "driver_ip", "x", "y", "z", "yaw", "target", "mapping", "controller",
              "machine", "plant", "own_manager", "euler_angle_max"}  # plant: the emulator's airframe/link parameters of this drone (sim only)


def in_loopback_net(ip):
    """127.0.0.N -> $PF_LOOPBACK_NET.N when that variable is set (scripts/rostest_isolated.py sets it so
    that concurrent test runs use disjoint emulator addresses; the emulator moves its drones the same way)."""
    net = os.environ.get("PF_LOOPBACK_NET")
    if net and ip.startswith("127.0.0."):
        return "%s.%s" % (net, ip[len("127.0.0."):])
    return ip


class FleetError(ValueError):
    pass


def _key_names(keys):
    """Keys for an error message, sorted as text: YAML keys may mix strings, numbers and nulls."""
    return sorted(str(k) for k in keys)


def load_fleet(path):
    """Returns the list of drone dicts of the fleet YAML at path (validated)."""
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise FleetError("cannot read fleet file %s: %s" % (path, e))
    except yaml.YAMLError as e:
        raise FleetError("fleet file %s is not valid YAML: %s" % (path, e))
    return parse_fleet(doc, path)


MACHINE_KEYS = {"name", "address", "env_loader", "user", "timeout", "ssh_port"}


def parse_machines(doc, where="fleet"):
    """{name: machine dict} of the optional top-level `machines` list (validated)."""
    machines = {}
    for i, m in enumerate(doc.get("machines", []) or []):
        field = "%s: machines[%d]" % (where, i)
        if not isinstance(m, dict):
            raise FleetError("%s must be a mapping" % field)
        unknown = set(m) - MACHINE_KEYS
        if unknown:
            raise FleetError("%s has unknown keys %s" % (field, _key_names(unknown)))
        for key in ("name", "address"):
            if not isinstance(m.get(key), str) or not m[key]:
                raise FleetError("%s.%s must be a non-empty string" % (field, key))
        if m["name"] in machines:
            raise FleetError("%s.name '%s' is used twice" % (field, m["name"]))
        machines[m["name"]] = m
    return machines


def parse_fleet(doc, where="fleet"):
    if not isinstance(doc, dict):
        raise FleetError("%s: must be a YAML mapping with a 'drones' list" % where)
    if "machines" in doc and not isinstance(doc["machines"], list):
        raise FleetError("%s: machines must be a list" % where)
    machines = parse_machines(doc, where)
    drones = doc.get("drones")
    if not isinstance(drones, list) or not drones:
        raise FleetError("%s: drones must be a non-empty list" % where)
    common = doc.get("controller", {})
    if not isinstance(common, dict):
        raise FleetError("%s: controller must be a mapping of parameters" % where)
    names = set()
    for i, d in enumerate(drones):
        field = "%s: drones[%d]" % (where, i)
        if not isinstance(d, dict):
            raise FleetError("%s must be a mapping" % field)
        unknown = set(d) - DRONE_KEYS
        if unknown:
            raise FleetError("%s has unknown keys %s" % (field, _key_names(unknown)))
        for key in ("name", "ip", "target"):
            if not isinstance(d.get(key), str) or not d[key]:
                raise FleetError("%s.%s must be a non-empty string" % (field, key))
        if not d["name"].replace("_", "").isalnum():
            raise FleetError("%s.name '%s' must be a ROS name (letters, digits, _)" % (field, d["name"]))
        if d["name"] in names:
            raise FleetError("%s.name '%s' is used twice" % (field, d["name"]))
        names.add(d["name"])
        mapping = d.get("mapping", "model")
        if mapping not in ("paper", "model"):
            raise FleetError("%s.mapping must be 'paper' or 'model', got '%s'" % (field, mapping))
        d["mapping"] = mapping
        if "controller" in d and not isinstance(d["controller"], dict):
            raise FleetError("%s.controller must be a mapping of parameters" % field)
        merged = dict(common)
        merged.update(d.get("controller", {}))
        d["controller"] = merged
        if "euler_angle_max" in d:
            e = d["euler_angle_max"]
            if isinstance(e, bool) or not isinstance(e, (int, float)) or not 0.0 < e <= 0.52:
                raise FleetError("%s.euler_angle_max must be a tilt limit in (0, 0.52] rad (the firmware's range), got %r"
                                 % (field, e))
        if "own_manager" in d and not isinstance(d["own_manager"], bool):
            raise FleetError("%s.own_manager must be true or false" % field)
        if d.get("machine"):
            if d["machine"] not in machines:
                raise FleetError("%s.machine '%s' is not in the fleet's machines list %s" %
                                 (field, d["machine"], sorted(machines)))
            d["machine_spec"] = machines[d["machine"]]
    return drones


FORMATION_KEYS = {"name", "target", "drones", "even_spacing", "slots", "radius_m", "height_m", "frame",
                  "heading_min_speed_mps", "heading_rate_limit_radps", "min_slot_spacing_m"}
SLOT_KEYS = {"bearing_deg", "radius_m", "height_m"}


def parse_formations(doc, drones, where="fleet"):
    """The optional top-level `formations` list, checked against the drones (the FormationNodelet
    validates the geometry: radii, spacing). Returns the list (possibly empty)."""
    formations = doc.get("formations", []) or []
    if not isinstance(formations, list):
        raise FleetError("%s: formations must be a list" % where)
    by_name = {d["name"]: d for d in drones}
    names, taken = set(), {}
    for i, f in enumerate(formations):
        field = "%s: formations[%d]" % (where, i)
        if not isinstance(f, dict):
            raise FleetError("%s must be a mapping" % field)
        unknown = set(f) - FORMATION_KEYS
        if unknown:
            raise FleetError("%s has unknown keys %s" % (field, _key_names(unknown)))
        for key in ("name", "target"):
            if not isinstance(f.get(key), str) or not f[key]:
                raise FleetError("%s.%s must be a non-empty string" % (field, key))
        if f["name"] in names:
            raise FleetError("%s.name '%s' is used twice" % (field, f["name"]))
        names.add(f["name"])
        members = f.get("drones", [])
        if not isinstance(members, list) or not all(isinstance(m, str) for m in members):
            raise FleetError("%s.drones must be a list of drone names" % field)
        for m in members:
            if m not in by_name:
                raise FleetError("%s.drones: '%s' is not a drone of the fleet %s" % (field, m, sorted(by_name)))
            if m in taken:
                raise FleetError("%s.drones: '%s' is already in formation '%s'" % (field, m, taken[m]))
            taken[m] = f["name"]
            if by_name[m]["target"] != f["target"]:
                raise FleetError("%s.drones: '%s' tracks '%s', not the formation's target '%s'"
                                 % (field, m, by_name[m]["target"], f["target"]))
        for j, slot in enumerate(f.get("slots", []) or []):
            if not isinstance(slot, dict) or set(slot) - SLOT_KEYS:
                raise FleetError("%s.slots[%d] must be a mapping of %s" % (field, j, sorted(SLOT_KEYS)))
            for k, v in slot.items():
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    raise FleetError("%s.slots[%d].%s must be a number, got %r" % (field, j, k, v))
        if f.get("frame", "heading") not in ("heading", "world"):
            raise FleetError("%s.frame must be 'heading' or 'world', got '%s'" % (field, f.get("frame")))
        if "even_spacing" in f and not isinstance(f["even_spacing"], bool):
            raise FleetError("%s.even_spacing must be true or false" % field)
    return formations


def load_formations(path, drones):
    with open(path) as f:
        return parse_formations(yaml.safe_load(f), drones, path)


def generate(drones, sim=True, manager="", extra_args=None, map_config="", map_influence_m=3.5, formations=None):
    """roslaunch XML text including drone.launch for each drone, when map_config is set the obstacle
    map for exactly these drones, and when formations are given the FormationNodelet (/formation)."""
    q = su.quoteattr
    lines = ["<launch>", "  <!-- generated by fleet_launch.py: do not edit -->"]
    if formations:
        params = yaml.safe_dump({"formations": formations, "drones": [d["name"] for d in drones]},
                                default_flow_style=True).strip()
        lines.append("  <rosparam ns=\"/formation\">%s</rosparam>" % su.escape(params))
        how = ("load pf_tracker/FormationNodelet %s" % manager) if manager else "standalone pf_tracker/FormationNodelet"
        lines.append("  <node pkg=\"nodelet\" type=\"nodelet\" name=\"formation\" args=%s/>" % q(how))
    if map_config and map_config != "none":
        lines.append("  <include file=\"$(find pf_tracker)/launch/obstacle_map.launch\">")
        lines.append("    <arg name=\"drones\" value=%s/>" % q("[%s]" % ", ".join(d["name"] for d in drones)))
        # every target is an obstacle for every drone except the one tracking it
        lines.append("    <arg name=\"drone_targets\" value=%s/>"
                     % q("[%s]" % ", ".join("'%s'" % d.get("target", "") for d in drones)))
        lines.append("    <arg name=\"config_file\" value=%s/>" % q(map_config))
        lines.append("    <arg name=\"bodies_topic\" value=\"/mocap/bodies\"/>")
        # d0 acts on clearance - safety margin (2.0 m); the safety filter needs more: a body closing at
        # 2 m/s must be seen ~3 m out for the drone to get away in time (3.5 m by default)
        lines.append("    <arg name=\"influence_radius_m\" value=\"%.3f\"/>" % map_influence_m)
        if manager:
            lines.append("    <arg name=\"manager\" value=%s/>" % q(manager))
            lines.append("    <arg name=\"start_manager\" value=\"false\"/>")
        lines.append("  </include>")
    declared = set()
    for d in drones:
        spec = d.get("machine_spec")
        if spec and spec["name"] not in declared:
            declared.add(spec["name"])
            attrs = " ".join("%s=%s" % (k.replace("_", "-"), q(str(spec[k])))
                             for k in ("name", "address", "env_loader", "user", "ssh_port", "timeout") if k in spec)
            lines.append("  <machine %s/>" % attrs)
    for d in drones:
        if sim:
            ip = in_loopback_net(d.get("driver_ip", d["ip"]))
        else:
            ip = d.get("real_ip", d["ip"])
        if d.get("controller"):
            text = yaml.safe_dump(d["controller"], default_flow_style=True).strip()
            lines.append("  <rosparam ns=%s>%s</rosparam>" % (q("/%s/controller" % d["name"]), su.escape(text)))
        # drone.launch pushes the drone's namespace itself
        lines.append("  <include file=\"$(find pf_tracker)/launch/drone.launch\">")
        args = {"drone": d["name"], "drone_ip": ip, "target": d["target"], "mapping": d["mapping"],
                "sim": "true" if sim else "false", "manager": manager}
        if d.get("machine"):
            args["machine"] = d["machine"]
            args["manager"] = ""  # its own manager, on its machine
        if d.get("own_manager"):
            args["manager"] = ""
        if "euler_angle_max" in d:
            args["euler_angle_max"] = repr(float(d["euler_angle_max"]))
        args.update(extra_args or {})
        for k, v in args.items():
            lines.append("    <arg name=%s value=%s/>" % (q(k), q(str(v))))
        lines.append("  </include>")
    lines.append("</launch>")
    return "\n".join(lines) + "\n"


def main(argv):
    if len(argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    opts = dict(a.split(":=", 1) for a in argv[2:] if ":=" in a)
    try:
        drones = load_fleet(argv[1])
        formations = load_formations(argv[1], drones)
    except FleetError as e:
        sys.stderr.write("fleet_launch: %s\n" % e)
        return 1
    sys.stdout.write(generate(drones, sim=opts.get("sim", "true") == "true", manager=opts.get("manager", ""),
                              map_config=opts.get("map", ""), formations=formations))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
