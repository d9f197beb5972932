#!/usr/bin/env python3
"""atheris (libFuzzer for Python) harness: any text through the fleet YAML loader and the launch
generator (scripts/fleet_launch.py). The only allowed failure is FleetError (a clear error naming the
field); any other exception is a finding. Run by scripts/fuzz.sh with libFuzzer's flags."""
import os
import sys

import atheris

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
with atheris.instrument_imports():
    import yaml
    import fleet_launch


def test_one_input(data):
    text = data.decode("utf-8", errors="replace")
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError:
        return  # not YAML at all: load_fleet names it; the parser under test takes a document
    except RecursionError:
        return  # PyYAML's own recursion on deeply nested input, before our loader runs
    try:
        drones = fleet_launch.parse_fleet(doc, "fuzz")
        fleet_launch.generate(drones, sim=True)
        fleet_launch.generate(drones, sim=False, manager="m")
    except fleet_launch.FleetError:
        pass  # the documented rejection


if __name__ == "__main__":
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()
