# The coupled training (configs/train_coupled.yaml) on the robot of configs/twin_walking.yaml,
# with the optional terms that trained best (README, "Training on soft servos": run C against
# G, the same start and servos without them: -148 against -173 after 400k samples; heavier
# hip-torque and pitch-rate weights, run E, fell back to -199).  `twin legs train --env coupled
# --config configs/train_walking.yaml`.
base: train_coupled.yaml
twin: twin_walking.yaml
reward_terms:
  hip_torque: 0.5
  ground_force: 0.5
  action_rate: 0.02
  pitch_rate: 0.05
