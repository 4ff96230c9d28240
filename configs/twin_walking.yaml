# The robot as a policy trained on the coupled body flies it (issue 9): twin.yaml with the
# servos set soft, the walking mode while the legs walk, the loop that reads the joints and
# the servo targets ramped between policy steps.
# `twin legs check --config configs/twin_walking.yaml --policy <a coupled-trained policy.npz>`
# (or, for `twin fly`, a file with `base: twin_walking.yaml` and `files: {policy: ...}` beside
# it); configs/train_walking.yaml trains on this robot.
base: twin.yaml
# the KRS-2572HV's ICS stretch lowered to 10 N m/rad (twin.yaml, servo): at legs.yaml's 56 the
# same terms and start scored -246 after 500k samples (run A), at 10 -100 after 700k (run C);
# README, "Training on soft servos"
servo: {kp_nm_per_rad: 10}
autopilot:
  walk_mode: weight_support
policy:
  joint_angles: measured
  # from scratch with the zero posture and a noise of e^-2, ramped targets scored -85 after 250k
  # samples against -189 held (runs R6, R8; README, "Training from scratch in a session")
  targets: ramp
