# The target's mocap stops for good: the tracking drone must hold, not chase a stale target.
- {body: target_f, type: off, start_s: 0.0}
