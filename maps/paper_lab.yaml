# Source of maps/paper_lab.bt: the paper's lab room, 8 m x 6 m x 3 m (inner faces at x = +-4, y = +-3),
# walls 0.2 m thick, no floor or ceiling (the potential field should not be pushed by the floor).
# Experiment 2's obstacle is a primitive placed by the scenario, not part of this map.
# Regenerate: devel/lib/pf_tracker/make_map maps/paper_lab.yaml maps/paper_lab.bt
resolution: 0.1
solids:
  - {type: wall, from: [-4.2, -3.1], to: [4.2, -3.1], height: 3.0, thickness: 0.2}
  - {type: wall, from: [-4.2, 3.1], to: [4.2, 3.1], height: 3.0, thickness: 0.2}
  - {type: wall, from: [-4.1, -3.2], to: [-4.1, 3.2], height: 3.0, thickness: 0.2}
  - {type: wall, from: [4.1, -3.2], to: [4.1, 3.2], height: 3.0, thickness: 0.2}
