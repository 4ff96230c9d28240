# A smoke run of the training pipeline (twin/envs/pipeline.py), the shape of
# pipeline_walking.yaml in stages of a few thousand samples: it checks an install and the
# machinery end to end in a minute or two, and trains nothing worth flying.
# `twin legs train --pipeline configs/pipeline_smoke.yaml --seed 0`; its sweep section is the
# one the tests run two workers of (`twin legs sweep --pipeline configs/pipeline_smoke.yaml
# --storage sqlite:///smoke.db --study smoke`).  Paths are relative to this file.
what: a smoke run of the walking pipeline's shape (tiny stages), not a walker
# the short evaluation that ends each stage: one speed and one Algorithm-2 episode (the cheap
# objective of the sweep below), on the robot the walker ships on
eval:
  config: train_walking.yaml
  speeds_mps: [0.5]
  episodes: 1
stages:
  # from scratch, without the clock or the terms the walking pipeline adds later; one env of
  # two the paper's, in one process (the batched env's workers would cost more to start than
  # these stages take), PPO's rollouts a 16th of the walking recipe's
  - name: scratch
    config: train_walking.yaml
    samples: 1024
    coupled:
      env: {clock: false}
      reward_terms: {pitch: 0.0, flight: 0.0, feet_off: 0.0, clock: 0.0}
      paper_envs: 1
    train: {n_envs: 2, vec_env: dummy, n_steps: 128, batch_size: 128, n_epochs: 1, checkpoint_every: 256}
  # resumed (the same model, counting on), the feet-off weight ramped 1 -> 2 in two parts
  - name: terms
    config: train_walking.yaml
    samples: 512
    start: final
    mode: resume
    coupled:
      env: {clock: false}
      reward_terms: {clock: 0.0}
      paper_envs: 1
    train: {n_envs: 2, vec_env: dummy, n_steps: 128, batch_size: 128, n_epochs: 1, checkpoint_every: 256}
    ramp: {key: coupled.reward_terms.feet_off, start: 1.0, end: 2.0, segments: 2}
  # fine-tuned from the best checkpoint onto the clock (extended+body widened to +clock), the
  # walking mode's share by speed and a lower learning rate
  - name: clock
    config: train_walking.yaml
    samples: 512
    start: best
    coupled:
      paper_envs: 1
    twin:
      autopilot: {weight_support: {vehicle_share: 0.70}}
    train: {n_envs: 2, vec_env: dummy, n_steps: 128, batch_size: 128, n_epochs: 1, checkpoint_every: 256, learning_rate: 0.0001}
sweep:
  objective: eval  # the last stage's evaluation: cheap, as these stages are
  params:
    seed: {choices: [0, 1]}
    stages.scratch.coupled.reward_terms.hip_torque: {low: 0.25, high: 1.0, log: true}
  heartbeat_s: 5
  max_retry: 1
