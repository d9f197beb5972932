# A 1.5 s blackout of every channel from the trigger on (the drone cruising at 1 m/s).
all: {seed: 12, phases: [{start_s: 0.0, end_s: 1.5, blackout: true}]}
