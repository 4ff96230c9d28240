# The quadrotor (aero/): a Phantom 3 Advanced-class JSBSim model, its flight controller and the
# manoeuvres of `twin aero check`.  Airframe figures (motors, propellers, battery cells,
# inertia) live in the model files under aero/models/, each with its source.
vehicle:
  physics_rate_hz: 1000        # DESIGN.md, Time: physics 1 kHz, JSBSim and MuJoCo in lockstep (must divide 1e6: integer-us clock)
  log_rate_hz: 100             # DESIGN.md, Time: log 100 Hz (must divide physics_rate_hz)
  seed: 0                      # JSBSim's turbulence random seed (simulation/randomseed); --seed overrides it when given
  payload:
    mass_kg: 0.59              # paper.md II: 1870 g total - 1280 g quadrotor (two 206 g legs + connector)
    point_mass: true           # carry mass_kg in JSBSim's mass model; false when the coupled twin brings the legs' weight back through the external load
    position_frd_m: [0.0, 0.0, 0.10]    # estimate: legs' hip line 10 cm below the CG, under the battery bay
    attachment_frd_m: [0.0, 0.0, 0.10]  # the legs pull on the body at the same hip line
  battery:
    initial_soc: 0.5           # choice: a half-charged pack (15.3 V open circuit), the middle of a flight
  wind:
    steady_ned_mps: [0.0, 0.0, 0.0]     # choice: still air by default; indoor flights in the paper
    turbulence:
      kind: none               # choice: none; milspec (MIL-F-8785C Dryden) or tustin in JSBSim
      wind_at_6m_mps: 0.0      # MIL-F-8785C: wind speed at 20 ft, sets the turbulence intensity
      severity: 1              # MIL-F-8785C probability-of-exceedance index 1..7 (1 = light)
  start:
    latitude_deg: 47.0         # choice: any mid-latitude site; only sets gravity and the NED origin
    longitude_deg: 8.0         # choice, as above
    ground_elevation_m: 0.0    # choice: sea level (ISA density 1.225 kg/m^3)
    height_m: 2.0              # choice: hovering 2 m up, clear of the ground
    yaw_deg: 0.0               # choice: nose north, the twin's world x
    roll_deg: 0.0              # choice: level start (tests tilt it to check the load frames)
    pitch_deg: 0.0             # choice: level start
    spin_up_s: 0.6             # ~5 collective motor time constants (0.12 s, aero/models/README.md)
  controller:
    # PX4-shaped cascade (mc_pos_control, mc_att_control, mc_rate_control).  Gains are tuned on
    # this model with `twin aero check`; the PX4 defaults they started from are noted.
    rate:
      # angular-acceleration gains, 1/s (PX4 MC_*RATE_P are in normalised torque units)
      p: [50.0, 50.0, 15.0]
      i: [20.0, 20.0, 30.0]
      d: [1.5, 1.5, 0.0]
      i_limit_radps2: [10.0, 10.0, 8.0]
      max_rate_dps: [220.0, 220.0, 150.0]   # PX4 MC_ROLLRATE_MAX / MC_PITCHRATE_MAX 220, DJI Phantom 3 max yaw rate 150 deg/s
      d_lpf_hz: 30.0                        # PX4 IMU_DGYRO_CUTOFF 30 Hz
    attitude:
      p: [10.0, 10.0, 2.8]     # PX4 MC_ROLL_P / MC_PITCH_P 6.5 raised for the 0.2 s rise bar, MC_YAW_P 2.8
      yaw_weight: 0.4          # PX4 MC_YAW_WEIGHT 0.4
    velocity:
      p_xy: 3.0                # PX4 MPC_XY_VEL_P_ACC 1.8, raised for gust recovery (2.5 and i 1.0 before model 0.3.0 halved the drag: the velocity step overshot and settled in 3.6 s)
      i_xy: 0.8                # PX4 MPC_XY_VEL_I_ACC 0.4, raised to hold against steady wind
      d_xy: 0.2                # PX4 MPC_XY_VEL_D_ACC 0.2
      p_z: 8.0                 # PX4 MPC_Z_VEL_P_ACC 4.0, raised for the 0.10 m load-step bar
      i_z: 8.0                 # PX4 MPC_Z_VEL_I_ACC 2.0, raised as above
      d_z: 0.0                 # PX4 MPC_Z_VEL_D_ACC 0.0
      i_limit_mps2: 5.0        # choice: half of g, enough for a 5 N load at 1.87 kg (2.7 m/s^2)
      d_lpf_hz: 5.0            # PX4 MPC_VELD_LP 5 Hz
    position:
      p_xy: 1.2                # PX4 MPC_XY_P 0.95, raised for gust recovery
      p_z: 3.0                 # PX4 MPC_Z_P 1.0, raised for the load-step bar
    limits:
      max_tilt_deg: 35.0       # DJI Phantom 3 Advanced spec: max tilt angle 35 deg
      max_speed_xy_mps: 5.0    # choice: walking-speed twin; Phantom 3 spec max 16 m/s (ATTI)
      max_climb_mps: 5.0       # DJI Phantom 3 Advanced spec: max ascent speed 5 m/s
      max_descent_mps: 3.0     # DJI Phantom 3 Advanced spec: max descent speed 3 m/s
      max_accel_xy_mps2: 5.0   # PX4 MPC_ACC_HOR_MAX 5 m/s^2
      min_rotor_thrust_frac: 0.05   # choice: keep every rotor turning (PX4 idle thrust, MPC_THR_MIN 0.12 of throttle)
check:
  attitude_step_deg: 10.0      # issue 3
  velocity_step_mps: 1.0       # issue 3
  load_step_n: 5.0             # issue 3: 5 N downward at the attachment point
  forward_speeds_mps: [0.5, 1.0, 1.8]   # issue 3: the walking speeds
  gust_speed_mps: 3.0          # choice: a 3 m/s side gust, a moderate gust indoors/outdoors
  gust_rise_s: 0.5             # choice: 1-cosine rise over 0.5 s
  gust_hold_s: 2.0             # choice: held 2 s
  recovery_band_m: 0.05        # choice: recovered once back within 5 cm of the hold point
  published:                   # issue 12: the figures the model is set against (twin aero check, "published")
    mass_kg: 1.28              # DJI Phantom 3 Advanced spec: weight (battery and propellers included) 1280 g
    top_speed_mps: 16.0        # DJI Phantom 3 Advanced spec: max speed 16 m/s (ATTI mode, no wind)
    tilt_at_top_speed_deg: 35.0   # DJI Phantom 3 Advanced spec: max tilt angle 35 deg (the top speed is flown at it)
    climb_mps: 5.0             # DJI Phantom 3 Advanced spec: max ascent speed 5 m/s
    descent_mps: 3.0           # DJI Phantom 3 Advanced spec: max descent speed 3 m/s
    hover_time_min: 23.0       # DJI Phantom 3 Advanced spec: max flight time approx. 23 minutes
    max_thrust_per_rotor_kg: 0.85   # DJI E305 spec: max thrust 850 g per rotor (the model's calibration target, aero/models/README.md)
    motor_time_constant_s: 0.17    # best source found for the class: 2212 920 KV motor on a 9450 propeller, 30 A ESC, step 1200 -> 1400 us, tau63 + LS fit (github.com/CrissCCL/DIY_UAV_Motor_System_Identification, a bench measurement, acoustic rotor speed); the only measurement of this class found, none of the E305 is published
