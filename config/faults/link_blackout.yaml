# A 1.5 s blackout of every channel, 14 s after the proxy started (in flight, during TRACK).
all: {seed: 12, phases: [{start_s: 14.0, end_s: 15.5, blackout: true}]}
