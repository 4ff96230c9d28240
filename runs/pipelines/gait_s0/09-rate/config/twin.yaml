# the twin (configs/twin_natural_500hz.yaml), resolved by the training pipeline (twin/envs/pipeline.py)
files:
  aero: ../../../../../configs/aero.yaml
  legs: legs.yaml
  estimation: ../../../../../configs/estimation.yaml
  scenario: ../../../../../configs/scenarios/walk.yaml
  policy: legs/policies/walker_coupled.npz
coupling:
  ride_height_m: 0.4746
rates:
  policy_hz: 20
  log_hz: 100
  autopilot_hz: 500
policy:
  joint_angles: measured
  stand: zero_pose
  targets: ramp
flight_controller:
  position:
    p_z: 1.0
  velocity:
    p_z: 4.0
    i_z: 2.0
  rate:
    i_limit_radps2:
    - 54.0
    - 54.0
    - 8.0
autopilot:
  walk_inertia: composite
  stand_inertia: composite
  stand_ground_contact: true
  weight_support:
    vehicle_share: 0.75
    stand_share: 0.5
    share_rate_per_s: 0.25
    pos_p_z: 11.2
    vel_p_z: 22.0
    by_speed:
      speeds_mps:
      - 0.5
      - 1.0
      shares:
      - 0.75
      - 0.55
    height_offset_m: -0.003
  walk_mode: weight_support
servo:
  position_noise_rad: 0.00059
  kp_nm_per_rad: 10
  hip_kp_nm_per_rad: 12.5
bars:
  velocity_rmse_mps: 0.03
  estimator:
    interval_probability: 0.95
    velocity_rmse_mps: 0.02
    velocity_lag_ms: 10.0
  walking:
    seeds:
    - 0
    - 1
    - 2
    - 3
    held_out_seeds:
    - 4
    - 5
    - 6
    - 7
    segments:
    - walk_0.50
    - walk_0.75
    - walk_1.00
    stance_foot_speed_median_mps: 0.01
    midstance_foot_speed_mean_mps: 0.02
    stance_foot_speed_mean_mps: 0.05
    both_feet_off_frac: 0.05
    airframe_pitch_deg: 5.0
    hip_height_error_p95_m: 0.02
    peak_tether_load_weights: 2.0
    stop_both_feet_down_frac: 0.95
    segment_velocity_rmse_mps: 0.03
    paper_return_pct: 90.0
  range:
    scenario: ../../../../../configs/scenarios/range.yaml
    segments:
    - walk_0.25
    - walk_0.50
    - walk_0.75
    - walk_1.00
    - walk_1.25
    - walk_1.50
    - turn_left_0.50
    - turn_right_0.50
    - turn_left_1.00
    - turn_right_1.00
  gait:
    swing_height_median_m:
      from_speeds_mps:
      - 0.0
      - 0.5
      at_least_m:
      - 0.015
      - 0.025
    stride_vs_similarity: 0.5
    cadence_ratio:
      speeds_mps:
      - 0.5
      - 1.5
      at_least: 1.2
