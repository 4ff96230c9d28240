# The coupled training env (issue 9, twin/envs/, PseudoLocomotionCoupled-v0) and its training
# (`twin legs train --env coupled`).  The robot is twin_paper.yaml and the files it names,
# the autopilot's walking mode in its autopilot.weight_support.  Paths relative to this file.
twin: twin_paper.yaml
env:
  velocity_source: estimator   # the policy sees the Kalman estimate from the mocap model (truth: the plant's own)
  body_state: true             # issue 9: add hip height error, vertical speed, pitch, pitch rate, heading error, yaw rate (mocap and telemetry give them)
  clock: false                 # add the gait clock (legs.yaml env.gait_clock), counted on the robot's computer
  # The velocity setpoint follows Algorithm 2 at this rate: the rate `twin fly`'s scenario and
  # `twin legs eval` ramp at (configs/scenarios/walk.yaml, legs.yaml eval.ramp_accel_mps2),
  # 0.5 m/s^2, a tilt of 3 deg, well inside the autopilot's 5 m/s^2 (aero.yaml limits).
  # Algorithm 2's jumps (up to 0.3 m/s in a 50 ms step, 6 m/s^2) are beyond what the vehicle
  # can follow level.
  setpoint_accel_mps2: 0.5
  # choice: a quarter of Algorithm 2's jumps (every k = 20 steps, 1 s) start a standing phase of
  # k steps instead (setpoint 0, both feet down asked once the setpoint is below epsilon), as
  # `twin fly`'s scenario starts and ends standing
  stand_prob: 0.25
  # the rotors spin up and the vehicle takes its share before the first step: from a standing
  # start with the rotors still the ground force is within 2 % of its steady 2.72 N after 0.5 s
  # (measured; 24.7 N at 50 ms, 4.0 N at 200 ms).  Falls make episodes short early in training,
  # and at 1 s the settling took a fifth of the physics steps
  settle_s: 0.5
  fall_tilt_deg: 45.0          # choice: a fall, beyond the autopilot's 35 deg tilt limit (aero.yaml)
  fall_height_error_m: 0.2     # choice: the hip 20 cm off the ride height (the legs reach 66 mm below it)
  # choice: the body turned 45 deg off the walking direction: the legs swing in its sagittal
  # plane, half their stride sideways.  The rotors' yaw authority (about 0.28 N m at hover) is
  # below a careless gait's yaw moment (0.8 N m rms measured for one trained without this), so
  # the heading is the gait's to keep, as the pitch is
  fall_heading_deg: 45.0
# Domain randomisation (legged_gym style), drawn at each reset of a training env, always off in
# evaluation.  Off by default here: turn `enabled` on to train with it.  Every range is a choice
# around the nominal figure unless a source is given.
randomisation:
  enabled: false
  servo_kp_scale: {low: 0.8, high: 1.2}             # choice: +-20 % of the position gain
  servo_stall_torque_scale: {low: 0.8, high: 1.1}    # choice: KRS-2572HV's 2.5 N m at 11.1 V; a sagging pack gives less
  servo_lag_scale: {low: 0.5, high: 2.0}            # choice: the 5 ms lag is an estimate (legs.yaml)
  leg_mass_scale: {low: 0.9, high: 1.1}             # choice: +-10 % (links, servos and wiring)
  airframe_mass_scale: {low: 0.95, high: 1.05}      # choice: +-5 % (a battery of another make, a camera)
  friction_scale: {low: 0.6, high: 1.2}             # choice: floors from polished to rubber mat around legs.yaml's 1.0
  mocap_latency_s: {low: 0.005, high: 0.02}         # choice: 5-20 ms around the Flex 3's 10 ms (estimation.yaml)
  mocap_noise_std_m: {low: 0.0002, high: 0.002}     # choice: 0.2-2 mm around the 0.5 mm estimate (estimation.yaml)
  wind_speed_mps: {low: 0.0, high: 1.0}             # choice: indoor draughts up to 1 m/s (the paper flies indoors; aero.yaml: still air)
  turbulence_wind_at_6m_mps: {low: 0.0, high: 2.0}  # choice: light MIL-F-8785C gusts (severity from aero.yaml), 0 = none
  # not randomised: the motor time constant (it follows from the E305's constants and the
  # rotor's inertia in the JSBSim model, aero/models/README.md, with no figure to scale here)
# Optional training terms, weights of penalties (legs config's reward is Algorithm 1; these are
# added for training only, each in info, 0 = off, the default).  The score reported is
# Algorithm 1's.
reward_terms:
  hip_torque: 0.0
  ground_force: 0.0
  action_rate: 0.0
  pitch_rate: 0.0
  pitch: 0.0
  heading: 0.0
  flight: 0.0
  feet_off: 0.0
  clock: 0.0
  swing_height: 0.0
  periodic: 0.0
# The scripted reference gait (`twin legs eval --env coupled --policy reference`): two-link
# inverse kinematics at the policy's 20 Hz with the plant's state in hand (the hip, the planted
# feet), the swing foot on a half-sine.  Every figure a choice: a stride of 0.67 s (1.5 Hz, the
# issue's "0.3 rad at 1.5 Hz"), 60 % on the ground so that the stances overlap, 1 cm of
# clearance, the stance foot 3 mm into the ground below the measured hip (at 0 the feet lose
# the ground as the body bobs, more and the body rides up; measured at 0.5 m/s).
reference_gait:
  period_s: 0.67
  duty: 0.6
  lift_m: 0.01
  press_m: 0.003
# Of train.n_envs, how many are the paper's own env (PseudoLocomotion-v0 on the legs file as
# written, with this env's observation, its body state 0), trained beside the coupled ones:
# issue 9 asks the new policy to keep 90 % of the maximum return there.  One of the four: from
# the same symmetric start, 400k samples on soft servos, 89.4 % there against 82.0 % without,
# and -0.6 % against +1.0 % on the coupled body (README, "A symmetric policy")
paper_envs: 1
# PPO: the legs' train section (configs/legs.yaml, paper Table I) with these overrides
train:
  total_timesteps: 3000000     # issue 9: expect millions of samples (the toy: 500k for 62 % of the maximum)
  checkpoint_every: 50000
  # the coupled env steps at a tenth of the paper env's pace (2.5 ms a step), so on 2 cores its
  # 4 envs run in subprocesses: `twin bench train --json` measured 435 PPO samples/s (38 min per
  # 1M) against 335 (50 min) in one process, in one session on this 2-core machine
  vec_env: subproc
  # choice: the Table I policy starts with unit action noise (SB3's log_std 0); on the coupled
  # body such thrashing tips the airframe over in 1-4 s (random actions, seeds 0-3: falls after
  # 15-90 steps, the hips' reactions beyond the 1.9 N m pitch authority), so the search starts
  # from a noise of e^-1 = 0.37 of the action range
  log_std_init: -1.0
  # the left-right symmetric policy (legs/symmetric_policy.py): trained without it on the coupled
  # body, PPO settled on a one-legged gait (the right foot down 58 % of the time at 0.5 m/s, the
  # left 1 %) and stayed there for 1.7M samples; symmetrised, the same weights walk on both legs
  # (README, "A symmetric policy")
  symmetric: true
