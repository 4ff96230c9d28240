# The natural walker's robot (configs/pipeline_gait.yaml's stages from `composite` train on it,
# with the legs of legs_natural.yaml from `stand` and at 500 Hz in `rate`): twin_gait.yaml with
# the rate loop's torques, walking, assuming the whole robot's inertia (twin_paper.yaml's
# stand_inertia), not the bolted parts' that twin.yaml's shuffling walker flies on.  A natural
# swing (30-50 mm up, half the similarity stride) puts its reaction on the airframe at the
# cadence of the steps, and gains 4 times too soft for the legs let the airframe pitch.
# Measured with the pipeline's walker after its bolted stages (docs/runs/gait_study.md, seed 0),
# untrained on this, `twin legs check` seeds 0-3: walking bars 77 -> 95 of 108, range 169 -> 206
# of 276; pitch max 3.4-8.7 -> 1.2-4.2 deg up to 1.0 m/s, both feet off 0.09-0.17 -> 0.00 at
# 0.5 m/s.  From scratch on it the same seed learnt slower (600k samples: Algorithm 1's score
# -365 against -240, episodes of 268 steps against 371), so the first stages train on the
# bolted inertia's softer loop.
base: twin_gait.yaml
autopilot:
  walk_inertia: composite
