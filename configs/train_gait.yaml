# The natural walker's training (configs/pipeline_gait.yaml): the walking recipe
# (train_walking.yaml: soft servos, run C's terms, pitch 10, flight 2, the batched env) from
# scratch on the similarity gait clock (twin_gait.yaml), with the terms that ask for a walk's
# look.  Every weight is a choice, from the runs of docs/runs/gait_study.md.
base: train_walking.yaml
twin: twin_gait.yaml
reward_terms:
  # each foot off the ground: a walk's swing is the clock's to ask for, not a penalty's
  feet_off: 0.0
  # the clock's binary contacts, a little (g6: with periodic 4 and this at 1 the walker kept to
  # a 3.5 Hz clock, 0.31 of its ticks off it against 0.39 with clock 4 alone)
  clock: 1.0
  # the clock's phases scored smoothly (Siekmann et al., ICRA 2021): a swing foot's force, a
  # stance foot's speed
  periodic: 4.0
  # the swing foot below the clock's half-sine of env.swing_height_m
  swing_height: 2.0
  # the heading: the slower clock's falls were the heading's (g4, g5: every one)
  heading: 10.0
env:
  # 35 mm at mid-swing: the acceptance's 25 mm median with a margin
  swing_height_m: 0.035
  # turns of up to 20 deg/s either way at up to 1.0 m/s (the range scenario's), at three in ten
  # of Algorithm 2's jumps, the yaw rate moving at 40 deg/s^2 (a turn reached in half a second)
  turns: {prob: 0.3, max_yaw_rate_dps: 20.0, max_speed_mps: 1.0, yaw_accel_dps2: 40.0}
