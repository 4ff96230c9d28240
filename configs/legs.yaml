# The legs of the quadrotor-assisted biped: geometry, masses, servos, contact, task, training.
# Every figure carries its source. "paper" = ../shared/paper.md (Pseudo-Locomotion Design with a
# Quadrotor-Assisted Biped Robot); "KRS-2572HV" = Kondo Kagaku KRS-2572HV ICS datasheet
# (product page / KRS-2500 series manual): 25.0 kgf*cm max torque and 0.13 s/60 deg max speed
# at 11.1 V, 41.5 g.

model:
  link_length_m: 0.27            # paper II.B: both links 0.27 m
  # Zero posture (all commands 0 rad): bird-like, the thigh leans back and the shin forward by
  # the same angle, so the foot is under the hip (the paper's Fig. 2 is missing from our copy).
  # 0.5 rad makes the knee's -1 rad limit the straight leg (paper: range -1..1.5 rad), so the leg
  # can extend by 2L(1-cos 0.5) = 66 mm from the zero posture to stay on the ground while the hip
  # moves over the foot.
  zero_posture_lean_rad: 0.5
  joint_range_rad: [-1.0, 1.5]   # paper II.A: range of motion of each servo
  foot_radius_m: 0.00075         # paper II.B: foot contact is an arc of radius 0.75e-3 m
  hip_half_spacing_m: 0.06       # lateral hip offset from the centre line; assumed (two servo
                                 # widths of 21 mm plus clearance; the paper gives no figure)
  leg_unit_mass_kg: 0.206        # paper II.A: one leg unit (2 servos, links, foot)
  robot_mass_kg: 1.870           # paper II.A: total, with the quadrotor (1.280 kg) and connector
  quadrotor_mass_kg: 1.280       # paper II.A: DJI Phantom 3 Advanced
  # Split of a leg unit's 206 g: two servos at 41.5 g (KRS-2572HV); the rest, 123 g of printed
  # nylon, shared between the links by length and the flexible foot (assumed: no split in paper).
  servo_mass_kg: 0.0415          # KRS-2572HV
  thigh_link_mass_kg: 0.058
  shin_link_mass_kg: 0.065       # includes the flexible foot (part E, printed with D)
  link_radius_m: 0.01            # visual/inertia only; links do not collide
  # The paper's body moves at the velocity Algorithm 2 gives, whatever the legs do: its slide
  # joint gets this armature, so the legs' loads (a few N for 50 ms) change its speed by < 1e-6.
  base_slide_armature_kg: 1.0e6

servo:                           # Kondo KRS-2572HV ICS, one per joint (paper II.A)
  stall_torque_nm: 2.452         # KRS-2572HV: 25.0 kgf*cm at 11.1 V = 25.0 * 0.0980665 N*m
  no_load_speed_s_per_60deg: 0.13  # KRS-2572HV: 0.13 s/60 deg at 11.1 V (= 8.06 rad/s)
  # Position loop gain: the servo is torque-saturated beyond stall/kp = 2.5 deg of error, which
  # reproduces the datasheet speed for a 60 deg step (tests/legs/test_servo.py checks 10%).
  kp_nm_per_rad: 56.0
  # Command-to-motion lag, modelled as a first-order filter on the target. Assumed: the
  # datasheet gives none; a few ms is the order of the ICS servo's internal control period and
  # the serial command latency of a daisy chain.
  response_lag_s: 0.005
  # The position the servo reports, as the policy reads it: its noise (standard deviation, drawn
  # at each policy step). The paper's model reads MuJoCo's joint angles exactly; the twin's robot
  # reads its servos (configs/twin.yaml, servo).
  position_noise_rad: 0.0

contact:
  # The paper uses MuJoCo and states no friction: MuJoCo's default sliding friction 1.0 (foot of
  # flexible nylon on a lab floor; rubber-like contacts are of that order).
  friction: 1.0                  # sliding; condim 3 (no torsional or rolling friction)
  # Elliptic friction cones with impratio > 1 make MuJoCo's soft friction stiffer, so a planted
  # foot creeps less (MuJoCo docs, Computation > Contact > impratio).
  impratio: 10.0
  # Contact stiffness as MuJoCo's solref (time constant, damping ratio). The default 0.02 s lets
  # a servo-loaded point foot sink ~10 mm; 0.004 s (4 physics steps, above MuJoCo's 2-step
  # stability floor) keeps it below 4 mm at the hardest touchdown (~1 mm in quiet stance).
  solref_timeconst_s: 0.004
  solref_dampratio: 1.0
  # The touch sensor counts the contacts inside a sphere around the foot; the foot's are the
  # only contacts in the model, so a sphere of link size holds them at any penetration.
  touch_site_radius_m: 0.01

sim:
  physics_dt_s: 0.001            # DESIGN.md: physics 1 kHz
  policy_dt_s: 0.05              # paper III: policy at 20 Hz

env:
  episode_steps: 500             # paper III.A: an episode is 500 steps
  observation: paper             # paper: body velocity + 4 joint angles; "extended" adds joint
                                 # velocities and the previous action
  reward_sampling: instant       # paper: the state at the policy step; "interval" averages the
                                 # same terms over the step's physics steps
  reward:                        # paper Algorithm 1
    alpha: 1.0
    beta: 1.0
    epsilon: 0.001
  body_motion:                   # paper Algorithm 2
    source: paper
    a: -0.3
    b: 0.3
    v_max_mps: 1.8
    c: 0.05
    mu: 0.0
    sigma2: 1.0
    k: 20                        # a new uniform speed change every k policy steps (1 s); our choice
  reset_noise_rad: 0.01          # joint angle noise at reset (seeded)
  gait_clock:                    # a +clock policy's phase (issue 9; the paper has none)
    # choice: 5.7 Hz, the cadence the coupled policy (Rd2, 4.8M) had settled on at every speed
    # (5.5-5.9 Hz per foot at 0.5-1.0 m/s, the coupled env).  At 4 Hz, session 23's choice, a
    # fine-tune did not take the clock up; at 5.7 Hz it did within 100k samples (README, "The
    # clock at the gait's own cadence")
    frequency_hz: 5.7
    # choice: each foot down 60 % of the cycle, so that the stances overlap by 10 % twice a
    # cycle, as the reference gait's (train_coupled.yaml, reference_gait.duty)
    duty: 0.6

train:                           # Stable-Baselines3 PPO
  total_timesteps: 1000000       # paper III.A: converged at about one million samples
  n_envs: 4
  vec_env: dummy                 # on 2 cores a DummyVecEnv of 2-4 envs with one torch thread
  torch_threads: 1               #   measured faster than SubprocVecEnv
  learning_rate: 3.0e-4          # paper Table I
  n_epochs: 10                   # paper Table I
  batch_size: 64                 # paper Table I (minibatch)
  gamma: 0.99                    # paper Table I
  clip_range: 0.2                # paper Table I
  net_arch: [64, 64]             # paper III.A: 2 hidden layers of 64
  activation: tanh               # paper III.A
  n_steps: 2048                  # per env per rollout; SB3 default (paper silent)
  gae_lambda: 0.95               # SB3 default (paper silent)
  ent_coef: 0.0                  # SB3 default (paper silent)
  log_std_init: 0.0              # SB3 default (paper silent)
  fine_tune_log_std: null        # --fine-tune keeps the saved model's action noise
  # A policy left-right symmetric by construction (legs/symmetric_policy.py): off, the paper's
  # MLP; the shipped walker alternates its legs without it
  symmetric: false
  # The untrained policy's mean action: range_mid (SB3's zero output bias: the middle of each
  # joint's range, 0.25 rad on every joint, as the shipped policy started) or zero_pose (the
  # legs' zero posture, legged_gym's default joint positions)
  start_posture: range_mid
  checkpoint_every: 100000       # samples
  # The shipped policy (legs/policies/walker.*): the paper's observation plus joint velocities
  # and the previous action, and the paper's reward averaged over each policy step's physics
  # steps. With both at the paper's setting (paper, instant) PPO also meets the bars but with
  # harder touchdowns and a shuffling 7-10 Hz cadence (README, "The shipped policy").
  observation: extended
  reward_sampling: interval

eval:                            # twin legs eval
  speeds_mps: [0.5, 0.75, 1.0]   # paper Fig. 5
  window_m: [5.0, 10.0]          # paper Fig. 5: x from 5 to 10 m, steady state
  ramp_accel_mps2: 0.5           # from rest to the speed; our choice, gentle for a quadrotor
  episodes: 20                   # Algorithm-2 episodes for the mean return
  midstance_trim_s: 0.025        # cut from each end of a contact for the mid-stance mean
  bars:                          # the shipped policy must reach these (`--check`, and a test)
    return_pct_min: 85.0         # of the theoretical 500; the paper reports about 70 %
    stance_foot_speed_median_max_mps: 0.02
    midstance_foot_speed_mean_max_mps: 0.04
