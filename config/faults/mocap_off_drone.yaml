# The drone's own mocap stops for good (PX4 `failure ... off`), from the trigger on.
- {body: drone_f, type: off, start_s: 0.0}
