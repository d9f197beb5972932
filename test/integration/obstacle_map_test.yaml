# Map for the obstacle_map rostest: the paper's lab at the origin, the two-wall corridor placed at
# x = 10 m and turned by 90 degrees (a second octomap with a pose), and one primitive.
octomaps:
  - file: ../../maps/paper_lab.bt
    name: lab
  - file: ../../maps/two_walls.bt
    name: corridor
    pose: {xyz: [10.0, 0.0, 0.0], rpy: [0.0, 0.0, 1.5707963267948966]}
primitives:
  - {id: crate, shape: box, dimensions: [0.4, 0.4, 0.4], pose: {xyz: [1.0, 0.0, 1.0]}}
