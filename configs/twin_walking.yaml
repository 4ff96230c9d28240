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
# the hips a little stiffer, 12.5 N m/rad (legs.yaml servo.hip_kp_nm_per_rad): a swing takes
# about half a period of the hip servo on the leg (at 10 N m/rad on about 0.013 kg m^2, 113 ms;
# at 12.5, 101 ms), and at 1.0 m/s the feet flew because the swing came too late.  From the
# policy on 10 (RF, 6.75M), 500k samples (run RH125): both feet off 0.00 / 0.02 / 0.10-0.11
# against 0.00 / 0.04 / 0.13-0.15; at 15 (RH15) the pitch passed 5 deg (README, "Stiffer hips")
servo: {kp_nm_per_rad: 10, hip_kp_nm_per_rad: 12.5}
autopilot:
  walk_mode: weight_support
  # the legs carry 35 % of the weight while they walk (twin.yaml's walking mode: 25 %): the
  # flights at speed are skims, the lower foot a fraction of a millimetre above the floor, and
  # a body that falls faster onto it shortens them.  From the policy trained on 25 % (RB2,
  # 6.2M): 350k samples on 30 % (run RA), then 200k on 35 % (RD, RF): both feet off 0.00 /
  # 0.04 / 0.13-0.15 at 0.5 / 0.75 / 1.0 m/s and 89 of 93 bars, against 0.00 / 0.08 / 0.24 and
  # 85 on 25 %; on 40 % (RE) the pitch passed 5 deg (README, "The legs' share of the weight")
  weight_support: {vehicle_share: 0.65}
policy:
  joint_angles: measured
  # from scratch with the zero posture and a noise of e^-2, ramped targets scored -85 after 250k
  # samples against -189 held (runs R6, R8; README, "Training from scratch in a session")
  targets: ramp
