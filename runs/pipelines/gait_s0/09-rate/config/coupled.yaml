# the coupled training (configs/train_gait_500hz.yaml), resolved by the training pipeline (twin/envs/pipeline.py)
twin: twin.yaml
env:
  velocity_source: estimator
  body_state: true
  clock: true
  setpoint_accel_mps2: 0.5
  stand_prob: 0.25
  settle_s: 0.5
  fall_tilt_deg: 45.0
  fall_height_error_m: 0.2
  fall_heading_deg: 45.0
  swing_height_m: 0.035
  turns:
    prob: 0.3
    max_yaw_rate_dps: 20.0
    max_speed_mps: 1.0
    yaw_accel_dps2: 40.0
randomisation:
  enabled: false
  servo_kp_scale:
    low: 0.8
    high: 1.2
  servo_stall_torque_scale:
    low: 0.8
    high: 1.1
  servo_lag_scale:
    low: 0.5
    high: 2.0
  leg_mass_scale:
    low: 0.9
    high: 1.1
  airframe_mass_scale:
    low: 0.95
    high: 1.05
  friction_scale:
    low: 0.6
    high: 1.2
  mocap_latency_s:
    low: 0.005
    high: 0.02
  mocap_noise_std_m:
    low: 0.0002
    high: 0.002
  wind_speed_mps:
    low: 0.0
    high: 1.0
  turbulence_wind_at_6m_mps:
    low: 0.0
    high: 2.0
reward_terms:
  hip_torque: 0.5
  ground_force: 0.5
  action_rate: 0.02
  pitch_rate: 0.05
  pitch: 40.0
  heading: 10.0
  flight: 2.0
  feet_off: 0.0
  clock: 1.0
  swing_height: 2.0
  periodic: 4.0
reference_gait:
  period_s: 0.67
  duty: 0.6
  lift_m: 0.01
  press_m: 0.003
paper_envs: 8
train:
  total_timesteps: 3000000
  checkpoint_every: 50000
  vec_env: batched
  log_std_init: -2.0
  symmetric: true
  start_posture: zero_pose
  fine_tune_log_std: -3.0
  batch_size: 1024
  n_envs: 16
  n_steps: 512
batch:
  workers: 2
  threads: 1
paper_start_max_mps: 0.0
