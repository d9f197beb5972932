# The drone's pose freezes while its stamps keep coming (PX4 `stuck`), for 2.5 s (shorter than the
# 3 s after which a lost own state lands the drone: it must stand, then track again).
- {body: drone_f, type: stuck, start_s: 0.0, end_s: 2.5}
