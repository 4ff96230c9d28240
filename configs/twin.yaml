# The twin (issue 9): the robot as a policy trained on the coupled body flies it, the default
# of every command that takes a twin config (`twin fly`, `twin legs check`, `twin sitl`, `twin
# bridge`).  It is twin_paper.yaml (the files, coupling, rates, controller and autopilot, each
# with its source) with the coupled policy, the servos set soft, the walking mode while the
# legs walk, the loop that reads the joints and the servo targets ramped between policy steps.
# configs/train_walking.yaml trains on this robot.  twin_paper.yaml flies the paper-trained
# walker (legs/policies/walker.npz) as the paper's robot does: `twin fly --config
# configs/twin_paper.yaml`.
base: twin_paper.yaml
files:
  policy: legs/policies/walker_coupled.npz  # trained on this robot (walker_coupled.json)
# the KRS-2572HV's ICS stretch lowered to 10 N m/rad (twin_paper.yaml, servo): at legs.yaml's 56 the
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
  # the legs' share of the weight while they walk, scheduled on the speed setpoint
  # (weight_support.by_speed): 25 % at rest and up to 0.5 m/s (as twin_paper.yaml's walking
  # mode at every speed), 45 % from 1.0 m/s, linear between.  The flights at speed are
  # skims, the lower foot a fraction of a millimetre above the floor, and a body that falls
  # faster onto it shortens them; at 0.5 m/s the legs tow the body (0.4-0.5 N) and the airframe
  # pitches to pull them, the more the less the vehicle carries.  From the policy on 35 % at
  # every speed (RH125, 7.25M), untrained: 30 / 35 / 40 / 45 % at every speed gave both feet
  # off 0.16-0.17 / 0.10-0.11 / 0.09-0.10 / 0.05-0.24 at 1.0 m/s and pitch up to 4.5 / 4.9 /
  # 5.0 / 5.6 deg at 0.5 m/s.  Trained on 30 % to 0.5 m/s and 45 % from 1.0 m/s (run RK, 1.2M
  # samples): both feet off at 1.0 m/s 0.05-0.06, the pitch at 0.5 m/s 3.7-3.8 deg; 50 % from
  # 1.0 m/s (RM) flew more (0.07-0.12 after 250k).  With the rig below (RP, +150k), 25 % to
  # 0.5 m/s, untrained: the pitch at 0.5 m/s 4.1-4.3 deg against 4.4-4.7; trained on (RQ,
  # +100k): 3.9-4.1 (README, "The legs' share by speed and the rig's height")
  # the rig 3 mm below the ride height while the legs walk: the flights are the stance foot
  # leaving the floor before the swing foot lands, and a rig set lower keeps the legs bearing
  # on it.  RK at 1.2M, untrained on it: both feet off at 1.0 m/s 0.04 / 0.03 / 0.03-0.04 with
  # the rig 2 / 3 / 4 mm lower, 0.05-0.06 at the ride height and 0.09 3 mm higher; the pitch at
  # 0.5 m/s 4.4-4.8 deg against 3.7-3.8 (the legs bear more and tow the body harder)
  weight_support:
    vehicle_share: 0.75
    by_speed: {speeds_mps: [0.5, 1.0], shares: [0.75, 0.55]}
    height_offset_m: -0.003
rates:
  # The autopilot, the quadrotor's force model (JSBSim) and the IMU's integrated sample every
  # 5th MuJoCo step, their outputs held between: PX4's SITL steps its physics lockstep at
  # 250 Hz and ArduCopter's main loop runs at 400 Hz, but a tick must divide the mocap's 10 ms
  # and the policy's 50 ms in whole 1 ms physics steps (4 ms and 2.5 ms do not): 200 or 500 Hz.
  # `twin bench rates` (the default scenario, seeds 0-3, against the 1 kHz lockstep): every
  # figure of `twin legs check` within its noise at 200 Hz and at 500 Hz; at 100 Hz the walk at
  # 1.0 m/s pitches 5.7 deg against 2.6 and both feet are off 0.09 of it against 0.036.  200 Hz
  # for the speed: a tick's Python runs a fifth as often (README, "The robot's rates").  The
  # paper walker's robot (twin_paper.yaml) stays in lockstep
  autopilot_hz: 200
policy:
  joint_angles: measured
  # from scratch with the zero posture and a noise of e^-2, ramped targets scored -85 after 250k
  # samples against -189 held (runs R6, R8; README, "Training from scratch in a session")
  targets: ramp
