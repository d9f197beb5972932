# A poor Wi-Fi link from the trigger on (the drone cruising at 1 m/s): 20 % loss, 10 ms delay and 20 ms jitter on every channel.
all: {seed: 11, loss_rate: 0.2, delay_s: 0.01, jitter_s: 0.02}
