# the legs (configs/legs_natural.yaml), resolved by the training pipeline (twin/envs/pipeline.py)
model:
  link_length_m: 0.27
  zero_posture_lean_rad: 0.5
  joint_range_rad:
  - -1.0
  - 1.5
  foot_radius_m: 0.00075
  hip_half_spacing_m: 0.06
  leg_unit_mass_kg: 0.206
  robot_mass_kg: 1.87
  quadrotor_mass_kg: 1.28
  servo_mass_kg: 0.0415
  thigh_link_mass_kg: 0.058
  shin_link_mass_kg: 0.065
  link_radius_m: 0.01
  base_slide_armature_kg: 1.0e6
servo:
  stall_torque_nm: 2.452
  no_load_speed_s_per_60deg: 0.13
  kp_nm_per_rad: 56.0
  response_lag_s: 0.005
  position_noise_rad: 0.0
contact:
  friction: 1.0
  impratio: 10.0
  solref_timeconst_s: 0.004
  solref_dampratio: 1.0
  touch_site_radius_m: 0.01
sim:
  physics_dt_s: 0.001
  policy_dt_s: 0.05
env:
  episode_steps: 500
  observation: paper
  reward_sampling: instant
  reward:
    alpha: 1.0
    beta: 1.0
    epsilon: 0.001
  body_motion:
    source: paper
    a: -0.3
    b: 0.3
    v_max_mps: 1.8
    c: 0.05
    mu: 0.0
    sigma2: 1.0
    k: 20
    start_max_mps: 1.5
  reset_noise_rad: 0.01
  gait_clock:
    frequency_hz: null
    duty: 0.95
    cadence: similarity
    stride_share: 0.6
    duty_by_speed:
      speeds_mps:
      - 0.1
      - 0.5
      - 1.0
      - 1.5
      duties:
      - 0.9
      - 0.6
      - 0.6
      - 0.55
    stand_below_mps: 0.15
    at_rest: double_support
train:
  total_timesteps: 1000000
  n_envs: 4
  vec_env: dummy
  torch_threads: 1
  learning_rate: 0.0003
  n_epochs: 10
  batch_size: 64
  gamma: 0.99
  clip_range: 0.2
  net_arch:
  - 64
  - 64
  activation: tanh
  n_steps: 2048
  gae_lambda: 0.95
  ent_coef: 0.0
  log_std_init: 0.0
  fine_tune_log_std: null
  symmetric: false
  start_posture: range_mid
  checkpoint_every: 100000
  observation: extended
  reward_sampling: interval
eval:
  speeds_mps:
  - 0.5
  - 0.75
  - 1.0
  window_m:
  - 5.0
  - 10.0
  ramp_accel_mps2: 0.5
  episodes: 20
  midstance_trim_s: 0.025
  bars:
    return_pct_min: 85.0
    stance_foot_speed_median_max_mps: 0.02
    midstance_foot_speed_mean_max_mps: 0.04
