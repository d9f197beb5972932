# A U of three boxes opening toward -x (the safety_u_shape scenario): 3 m tall walls, 0.2 m thick.
primitives:
  - {id: u_back,  shape: box, dimensions: [0.2, 2.0, 3.0], pose: {xyz: [0.5, 0.0, 1.5]}}
  - {id: u_left,  shape: box, dimensions: [1.6, 0.2, 3.0], pose: {xyz: [-0.2, 0.9, 1.5]}}
  - {id: u_right, shape: box, dimensions: [1.6, 0.2, 3.0], pose: {xyz: [-0.2, -0.9, 1.5]}}
