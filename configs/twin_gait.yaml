# The robot of configs/twin.yaml with the natural walker's legs (configs/legs_gait.yaml, its
# similarity gait clock): what configs/train_gait.yaml trains on and `twin legs check --config
# configs/twin_gait.yaml --policy <its export>` flies.
base: twin.yaml
files:
  legs: legs_gait.yaml
autopilot:
  # Walking, the rate loop's torques assume the whole robot's inertia (twin_paper.yaml's
  # stand_inertia), not the bolted parts' that twin.yaml's shuffling walker flies on: a natural
  # swing (30-50 mm up, strides of half the similarity stride) puts its reaction on the airframe
  # at the cadence of the steps, and gains 4 times too soft for the legs let it pitch.  Measured
  # with the pipeline's walker trained on the bolted inertia (docs/runs/gait_study.md, seed 0),
  # flown as it was trained and then on this, `twin legs check` seeds 0-3: walking bars 77 ->
  # 95 of 108, range 169 -> 206 of 276; pitch max 3.4-8.7 -> 1.2-4.2 deg up to 1.0 m/s, both feet
  # off 0.09-0.17 -> 0.00 at 0.5 m/s
  walk_inertia: composite
