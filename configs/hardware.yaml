# `twin bridge` (twin/hardware/): the real robot.  OptiTrack over NatNet in, the autopilot over
# MAVLink, the legs' servos over serial.  Connection strings and devices come on the command line
# (--mocap, --vehicle, --servos); this file holds what they speak.  The mocap noise that sets the
# vision covariance, the joint range and the servo speed are configs/estimation.yaml's and
# configs/legs.yaml's (one figure, one place).
mocap:
  rigid_body_id: 1               # Motive: the rigid body's Streaming ID (1 for the first body made)
  up_axis: y                     # Motive's default (Streaming pane, Up Axis: Y); z if Motive streams Z-up.  y: (x, y, z)_twin = (x, -z, y)_Motive, Motive's x forward
  natnet_version: [3, 1]         # Motive 2.x's bitstream; the server's NAT_SERVERINFO replaces it when it answers
  command_port: 1510             # NatNet SDK / Motive defaults
  data_port: 1511
  multicast_group: 239.255.42.99 # Motive's default multicast group; natnet://HOST?unicast ignores it
  keepalive_s: 1.0               # choice: unicast keep-alive to the command port every second
  timeout_s: 0.5                 # choice (as configs/sitl.yaml failsafe.mocap_timeout_s): beyond the longest occlusion the estimator rides out (0.3 s); then the legs stand
vision:
  rate_hz: 30                    # issue 13: 30-50 Hz; PX4's external-vision guide asks 30-50 Hz, ArduPilot's ExternalNav works from 15 Hz up
vehicle:
  system_id: 1                   # the autopilot: ArduPilot SYSID_THISMAV / PX4 MAV_SYS_ID default
  bridge_system_id: 1            # a companion computer shares the vehicle's system id (MAVLink routing guide)
  bridge_component_id: 197       # MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY: the source of the vision messages
  heartbeat_hz: 1                # MAVLink heartbeat: 1 Hz
  timeout_s: 1.0                 # choice: 20 ATTITUDE periods at the 50 Hz asked below; then the legs hold
  request_hz:                    # SET_MESSAGE_INTERVAL, asked again every 2 s while a message comes slower than 80 % of this
    ATTITUDE: 50                 # the body state's pitch, rates and heading (the measured loop), 20 per policy period
    ATTITUDE_QUATERNION: 200     # the attitude of each accelerometer reading (as HIGHRES_IMU)
    HIGHRES_IMU: 200             # PX4's accelerometer (FRD, m/s^2), the mean over each interval: tests/twin/onboard/test_estimator_link.py, walking RMSE 3.2 mm/s at 200 Hz against 1.9 at 1 kHz (100 Hz: 7.4, 3.8x); the built-in vehicle's most (its 200 Hz tick)
    SCALED_IMU: 200              # ArduPilot's accelerometer (FRD, milli-g), used only without HIGHRES_IMU; ArduPilot's stream rates are capped by its scheduler (not checked here)
    LOCAL_POSITION_NED: 30       # the height (and the EKF's view of the vision data)
  walk_band_m: 0.03              # as configs/sitl.yaml guidance.walk_band_m: the legs walk only while the vehicle is within 3 cm of its start height (feet down)
  attitude_timeout_s: 0.2        # choice: 10 ATTITUDE periods at 50 Hz, 4 policy periods; then the measured loop's legs stand (no body state)
  imu_timeout_s: 0.2             # choice: as the attitude's; IMU-aided, no accelerometer reading this long: the legs stand
servos:
  rate_hz: 100                   # choice: four position commands every 10 ms; at 115200 baud the four 9-byte exchanges take about 3.5 ms
  baud: 115200                   # ICS 3.5 factory default (also 625000 and 1250000)
  reply_timeout_s: 0.005         # choice: the echo and the answer (6 bytes, 11 bits each with the parity) take 0.57 ms at 115200 baud, plus the servo's turnaround (not in the datasheet)
  signs: [1, 1, 1, 1]            # servo direction against the joint's (hip_L knee_L hip_R knee_R), as mounted
  offsets_rad: [0.0, 0.0, 0.0, 0.0]  # the joint angle at the servo's centre (7500): the zero posture
  rate_limit_fraction: 1.0       # of the KRS-2572HV's 0.13 s/60 deg (configs/legs.yaml servo.no_load_speed_s_per_60deg): faster targets the servo cannot follow
  fault_stand_s: 1.0             # choice: a missing or bad answer makes the legs stand at least 1 s
  ics:
    ids: [0, 1, 2, 3]            # hip_L knee_L hip_R knee_R on the chain (ICS ids 0-31)
    echo: true                   # one-wire half-duplex bus (Kondo's ICS adapter): the host hears its own bytes
    range_counts: [3500, 11500]  # ICS 3.5 manual: position 3500-11500, 7500 the centre
    centre_counts: 7500
    travel_deg: 270              # KRS-2572HV datasheet: 270 deg over 3500-11500
    # the stretch (holding gain, 1 weak to 127 strong) written to each servo at start; null
    # leaves the servos' own.  A policy trained on softer servos (twin.yaml servo.kp_nm_per_rad)
    # needs the stretch that gives that gain on the bench: no datasheet maps one to the other
    stretch: null
support:                         # weight support from the bridge (twin.hardware.support): the walking mode's attitude and thrust to the autopilot; delete the section to let the autopilot carry the robot by itself
  rate_hz: 100                   # choice: the mocap's rate (the height and speed it acts on change no faster); PX4 offboard needs more than 2 Hz (PX4 docs, Offboard Mode), both autopilots time out after 1 s (PX4 COM_OF_LOSS_T; ArduPilot's guided attitude timeout, ArduSub mode_guided.cpp GUIDED_ATTITUDE_TIMEOUT_MS 1000, ArduCopter's not checked here)
  hover_thrust: null             # null: read from the autopilot (PX4 MPC_THR_HOVER, ArduCopter MOT_THST_HOVER: the normalised thrust that hovers the whole robot); no setpoints until it answers
chain_bars:                      # twin bench bridge and its test: the default walker through the chain without hardware (twin.flights.hil)
  both_feet_off_frac: 0.05       # the acceptance of the walker through the bridge: both feet off at most 5 % of the steady walk (as twin_paper.yaml bars.walking)
  stance_foot_speed_median_mps: 0.02  # the same acceptance: the stance foot's median speed (twin_paper.yaml bars.walking holds the twin's own flight to 0.01)
  stop_both_feet_down_frac: 0.95 # the stop's last second with both feet down (as twin fly's end and twin_paper.yaml bars.walking)
