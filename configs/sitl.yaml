# `twin sitl` (bridge/): the twin served as a MAVLink vehicle.  Rates, speeds and timeouts are the
# autopilots' defaults where they have one (named), otherwise a stated choice.
personality: arducopter          # or px4: the heartbeat's autopilot, the custom modes and their names
links:
  system_id: 1                   # MAVLink: the vehicle, as ArduPilot's SYSID_THISMAV and PX4's MAV_SYS_ID default
  component_id: 1                # MAV_COMP_ID_AUTOPILOT1
  urls:                          # pymavlink connection strings; --mavlink replaces them
    - udpout:127.0.0.1:14550     # where ground stations listen (QGroundControl, MAVProxy's default)
    - udpout:127.0.0.1:14540     # where offboard APIs listen (PX4 SITL's offboard link, MAVSDK)
  poll_hz: 1000                  # choice: the links read every physics step (1 kHz), so a setpoint waits at most 1 ms
  heartbeat_hz: 1                # MAVLink heartbeat: 1 Hz
  streams_hz:                    # SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM change them in flight
    ATTITUDE: 50                 # issue 10: 50 Hz where the autopilots stream it (PX4 onboard link 100 Hz)
    ATTITUDE_QUATERNION: 50      # choice: as ATTITUDE; a companion computer asks more with SET_MESSAGE_INTERVAL
    HIGHRES_IMU: 50              # choice: PX4 streams it on its onboard link (rate from memory, not checked here); the mean over each interval, the part's noise (configs/estimation.yaml imu); at most the vehicle's tick rate (twin.yaml rates.autopilot_hz)
    LOCAL_POSITION_NED: 50
    GLOBAL_POSITION_INT: 50
    SERVO_OUTPUT_RAW: 10         # the motors (servo1-4) and the legs' servo targets (servo5-8)
    NAMED_VALUE_FLOAT: 60        # the legs' four joint angles and the onboard estimate, in turn: 10 Hz each
    VFR_HUD: 10                  # ArduCopter SR0_EXTRA2 10 Hz
    SYS_STATUS: 2                # ArduCopter SR0_EXT_STAT 2 Hz
    GPS_RAW_INT: 2
    BATTERY_STATUS: 2
    EXTENDED_SYS_STATE: 5        # PX4 streams it at 5 Hz (mavlink_main.cpp, normal mode)
    MISSION_CURRENT: 2
    HOME_POSITION: 0.5           # PX4 0.5 Hz
    SYSTEM_TIME: 1
home:                            # the start point, where the robot stands (choice: as configs/aero.yaml start)
  latitude_deg: 47.0
  longitude_deg: 8.0
  altitude_amsl_m: 0.0
guidance:
  speed_xy_mps: 0.5              # choice: towards a position target at the walking speed of the paper (0.5 m/s)
  max_speed_xy_mps: 1.0          # choice: the fastest walk of the default scenario (configs/legs.yaml eval speeds 0.5-1.0 m/s, paper Fig. 5)
  accel_xy_mps2: 0.5             # configs/legs.yaml eval ramp_accel_mps2: 0.5 m/s^2, gentle for a quadrotor and the legs
  accel_z_mps2: 1.0              # choice: under PX4 MPC_ACC_UP_MAX 4 / MPC_ACC_DOWN_MAX 3 m/s^2, gentle for the legs
  climb_mps: 1.0                 # PX4 MPC_TKO_SPEED 1.5 m/s, lowered: indoors over a robot
  descent_mps: 0.5               # choice: half of PX4 MPC_Z_VEL_MAX_DN 1.0 m/s, indoors
  land_mps: 0.3                  # choice: under PX4 MPC_LAND_SPEED 0.7 m/s: touch-down on the legs
  takeoff_alt_m: 1.0             # PX4 MIS_TAKEOFF_ALT 2.5 m lowered for a lab (feet 1 m clear)
  rtl_alt_m: 1.0                 # choice: as the take-off height (ArduCopter RTL_ALT 15 m outdoors)
  acceptance_radius_m: 0.05      # choice: 5 cm (PX4 NAV_ACC_RAD 2 m outdoors; mocap indoors)
  arrived_speed_mps: 0.05        # choice: and the reference slower than this
  walk_band_m: 0.03              # choice: the hip within 3 cm of the ride height has its feet down (the legs reach 66 mm below the zero posture, issue 9)
  land_detect_s: 1.0             # choice: feet down and still this long is landed (PX4's land detector needs about 1 s)
  disarm_after_land_s: 2.0       # PX4 COM_DISARM_LAND 2 s
failsafe:
  gcs_timeout_s: 5.0             # ArduCopter FS_GCS_TIMEOUT 5 s
  gcs_land_after_s: 10.0         # choice: hold 10 s more, then land
  setpoint_timeout_s: 1.0        # PX4 COM_OF_LOSS_T 1 s
  mocap_timeout_s: 0.5           # choice: beyond the mocap model's longest occlusion (30 frames, 0.3 s, configs/estimation.yaml), which the estimator rides out
prearm:
  min_battery_soc: 0.2           # choice: PX4 BAT_LOW_THR 0.15 plus a margin
  max_tilt_deg: 10.0             # choice: standing level on the rig
signing:
  passphrase_file: null          # a file holding the passphrase; --signing-key overrides
servo_pwm_range_us: [1000, 2000] # the usual RC servo/ESC range (ArduPilot SERVOn_MIN / MAX defaults 1100/1900; 1000-2000 for ESC duty)
servo_range_rad: 1.5708          # the legs' targets at the ends of that range: +-90 deg (KRS-2572HV travel 270 deg; the joints use less)
