# Obstacle map of the experiments: open space, no octomap (the paper's lab walls were far from the
# flight paths). Obstacles come from motion capture (the pole of experiment 2) and the other drones.
octomaps: []
primitives: []
query:
  max_range_m: 2.5
  field_padding_m: 1.0
  separation_angle_deg: 50.0
  max_obstacles: 8
