# A wrong marker-set match: the drone's pose jumps 0.5 m sideways and stays offset (PX4 `wrong`).
- {body: drone_f, type: jump, offset_m: [0.0, 0.5, 0.0], start_s: 0.0}
