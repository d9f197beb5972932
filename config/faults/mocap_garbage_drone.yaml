# The drone's own mocap sends NaN positions from the trigger on (PX4 `failure ... garbage`).
- {body: drone_f, type: garbage, start_s: 0.0}
