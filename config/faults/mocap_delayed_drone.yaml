# The drone's mocap samples arrive 0.1 s late (PX4 `delayed`), stamps unchanged.
- {body: drone_f, type: delayed, delay_s: 0.1, start_s: 0.0}
