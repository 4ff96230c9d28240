# The natural walker's robot with its autopilot at 500 Hz (twin_natural_walker.yaml ticks at
# twin.yaml's 200 Hz): what configs/pipeline_gait.yaml's last stage trains on and its check
# flies.  A natural step's reaction on the airframe is a shuffle's many times over, and a rate
# loop that holds its torque for 5 ms lets it through: `twin bench rates --seeds 0,...,7` of
# the `stand` stage's export (seed 1) against the 1 kHz lockstep, at 200 Hz both feet off at
# 1.0 m/s 0.066 against 0.043 and the hip's height p95 at 0.75 m/s 21.8 mm against 16.5, beyond
# their noise (0.014, 1.6 mm), where the shuffling walker's 30 figures all hold at 200 Hz; at
# 500 Hz 0.048 and 18.1 mm.  500 Hz is the other rate that divides the mocap's 10 ms and the
# policy's 50 ms in whole 1 ms physics steps (twin.yaml, rates), and ArduCopter's main loop
# runs at 400 Hz (docs/runs/gait_study.md, "The loop's rate").
base: twin_natural_walker.yaml
rates:
  autopilot_hz: 500
