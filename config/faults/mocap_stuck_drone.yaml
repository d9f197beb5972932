# The drone's pose freezes while its stamps keep coming (PX4 `stuck`), for 1.5 s.
- {body: drone_f, type: stuck, start_s: 0.0, end_s: 1.5}
