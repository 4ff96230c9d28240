# The coupled training (configs/train_coupled.yaml) on the robot of configs/twin.yaml,
# with the optional terms that trained best (README, "Training on soft servos": run C against
# G, the same start and servos without them: -148 against -173 after 400k samples; heavier
# hip-torque and pitch-rate weights, run E, fell back to -199).  `twin legs train --env coupled
# --config configs/train_walking.yaml`.
base: train_coupled.yaml
twin: twin.yaml
reward_terms:
  hip_torque: 0.5
  ground_force: 0.5
  action_rate: 0.02
  pitch_rate: 0.05
  # the airframe's pitch: the stance legs towed the body (0.6-1.0 N) and it flew on 4-10 deg of
  # pitch.  From R6 at 1.05M, 250k samples on: with it 69 of 93 bars of `twin legs check`
  # (pitch max 5.7-6.4 deg, peak tether 1.25-1.71 weights), without 62 (6.5-10.4 deg, 1.37-2.39
  # weights); 20 instead of 10 from 1.3M, 69 against 70 at 1.5M (README, "The pitch term")
  pitch: 10.0
  # a flight phase (both feet off), beyond what Algorithm 1 already scores: from R6p at 2.2M,
  # at 2.55M 79 of 93 bars with it against 75 without (the same start and samples; pitch and
  # tether lower, both feet off 0.27-0.29 / 0.36-0.38 at 0.75 / 1.0 m/s against 0.29-0.31 /
  # 0.39-0.42); four times it (8) had not moved the flight after 150k (README, "The flight term")
  flight: 2.0
  # each foot off the ground (README, "The gait clock, the feet-off term and the action
  # noise"): from Rf at 3.35M, 1 to 4.1M (run Rd), then 2 (Rd2): at 4.8M 85 of 93 bars, both
  # feet off 0.02-0.03 / 0.18 / 0.29 against Rf's 0.11 / 0.27-0.30 / 0.35-0.37
  feet_off: 2.0
  # contacts off the gait clock's pattern (legs.yaml env.gait_clock, 5.7 Hz, duty 0.6), the
  # policy observing the clock (env.clock below): from Rd2 at 4.8M, widened to +clock with the
  # noise reset to e^-3 (train.fine_tune_log_std), both feet off 0.00 / 0.08 / 0.24 at 1.4M
  # more samples against 0.02-0.03 / 0.18 / 0.29 (README, "The clock at the gait's own cadence")
  clock: 4.0
env:
  clock: true
# From scratch: the untrained policy commands the legs' zero posture, with a noise of e^-2 =
# 0.14 of the half-range (train_coupled.yaml's e^-1 saturates the rotors' yaw torque and the
# heading falls).  With the ramped targets of twin.yaml, Algorithm 1's score after 100k
# samples: -259 against -475 with neither (R6 against R1), -425 with the noise alone (R7), -462
# with the posture alone (R5); README, "Training from scratch in a session"
train:
  start_posture: zero_pose
  log_std_init: -2.0
  # a fine-tune's action noise (the committed policy's had converged to e^-4.5): the clock's
  # fine-tune from Rd2 reset it to e^-3 (README, "The clock at the gait's own cadence")
  fine_tune_log_std: -3.0
  # PPO's minibatch (legs.yaml: 64, paper Table I), chosen by the learning curve from scratch
  # (docs/runs/minibatch_study.md): `twin legs train --env coupled --config <this file, with
  # train.batch_size N> --seed S`, rollouts of 2048 x 4 envs, 10 epochs.  Algorithm 1's score
  # (the episodes ending in the 50k samples before) at 100k / 200k / 300k / 600k, at c3f3a38,
  # seeds 0 and 1: 64 -423 / -421 / -409 / -332 (seed 0); 256 -430 / -396 / -364 / -333 and
  # -416 / -342 / -254 / -251; 1024 -422 / -376 / -343 / -232 and -426 / -386 / -330 / -207
  # (seed 0 on to -150 at 900k); at 2af9e2b (the robot at 1 kHz), 300k: 64 -394 / -376, 256
  # -312 / -310, 1024 -364 / -334.  256 leads at 300k in three runs of four, then levels off or
  # falls back as its critic begins to fit (explained variance 0 to 0.9 at 500-530k; 64's at
  # 300k, the curve flat to 500k); 1024 rises on, the best from 500k on both seeds.  From scratch
  # the optional terms cost 4.2-5.0 a step (flight, feet-off and clock 3.9-4.3), so a fall pays
  # in the training reward (500-step episodes -2100 to -2600, falls within 100 steps -730 to
  # -770; their scores -65 to -155 and -450 to -463).  1024's critic had not fit at 900k; redo
  # this when the terms change.  Samples/s 808 / 1513-1528 / 1487-1516 (an update 1.51 / 0.53 /
  # 0.30 s against a 5.7 s rollout).  `--resume` keeps the saved model's minibatch
  # (walker_coupled_sb3.zip: 64); `--fine-tune` takes this one
  batch_size: 1024
  # the batched env (twin/envs/batched.py: the robots' MuJoCo in one mujoco.batch.Batch, each
  # worker a batch): 16 envs of 512 steps, the rollout of legs.yaml's 4 x 2048, a quarter of
  # them the paper's env (paper_envs below, as one of train_coupled.yaml's 4).  `twin bench
  # train --json` gives its pace against the envs alone in subprocesses
  vec_env: batched
  n_envs: 16
  n_steps: 512
paper_envs: 4
# the batched env's processes and each one's batch threads: on 2 cores, a worker a core (the
# robots' Python, JSBSim and the estimator, runs in each; a batch's threads only its MuJoCo)
batch:
  workers: 2
  threads: 1
