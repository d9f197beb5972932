# Obstacle map of the paper's lab (ObstacleMapNodelet `config_file`). Relative paths are resolved
# against this file's folder. Add octomaps (each with a pose) and primitives here; more can be added
# at run time through the services (see doc/readme/map.md).
octomaps:
  - file: ../maps/paper_lab.bt
    name: lab
    pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
primitives: []
# Experiment 2 places its obstacle itself (service add_obstacle or a mocap body), e.g.:
#  - {id: pillar, shape: cylinder, dimensions: [0.25, 2.0], pose: {xyz: [0.0, 0.0, 1.0]}}
query:
  max_range_m: 2.5            # octomap obstacles are seen up to this far from the hull centre [m]
  field_padding_m: 1.0        # distance field margin around each map's occupied bounding box [m]
  separation_angle_deg: 50.0  # contacts of one connected piece closer in direction than this merge
  max_obstacles: 8            # per drone per tick, nearest first
