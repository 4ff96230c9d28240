# `twin sitl --physics-for ardupilot`: the twin as ArduPilot SITL's physics, through its JSON
# interface (libraries/SITL/SIM_JSON.cpp, libraries/SITL/examples/JSON/readme.md).  Each figure
# with its source, or a stated choice.
listen:
  host: 0.0.0.0                  # choice: every interface, so that ArduPilot on another host (-f JSON:<this host>) reaches it
  port: 9002                     # SIM_JSON: the physics back end listens on UDP 9002 and replies to the sender
poll_s: 0.1                      # choice: one wait for a packet; Ctrl-C and --duration are looked at between waits
motors:
  pwm_min_us: 1000               # = MOT_PWM_MIN in ardupilot/twin-quadx.parm: ESC duty 0
  pwm_max_us: 2000               # = MOT_PWM_MAX: ESC duty 1 (the Gazebo plugin's default servo_min/max 1000/2000)
  bearing_tolerance_deg: 10.0    # choice: the plant rotor that drives an ArduPilot motor sits within 10 deg of its bearing
  # ArduCopter quad X (FRAME_CLASS 1, FRAME_TYPE 1): AP_MotorsMatrix::setup_quad_matrix, MOTOR_FRAME_TYPE_X,
  # {45, CCW}, {-135, CCW}, {-45, CW}, {135, CW}; Motor n is output on SERVOn (SERVOn_FUNCTION 33..36, the
  # copter defaults).  The plant's rotors (aero.Quadrotor.set_esc): 0 front right, 1 rear left, 2 front left,
  # 3 rear right, spins from the JSBSim model (aero/models/aircraft): ArduPilot's order.  Checked at start.
  frame:
    - {motor: 1, channel: 1, bearing_deg: 45.0, spin: ccw, rotor: 0}     # front right
    - {motor: 2, channel: 2, bearing_deg: -135.0, spin: ccw, rotor: 1}   # rear left
    - {motor: 3, channel: 3, bearing_deg: -45.0, spin: cw, rotor: 2}     # front left
    - {motor: 4, channel: 4, bearing_deg: 135.0, spin: cw, rotor: 3}     # rear right
rig:
  release_thrust_fraction: 0.8   # choice: the stand lets go when the rotors lift 80 % of the robot (about to take off), so ArduPilot's spool-up (MOT_SPIN_ARM) does not topple it; disarmed (every motor at pwm_min) with a foot on the ground it holds again
legs:
  walk_band_m: 0.03              # as configs/sitl.yaml guidance.walk_band_m: the hip within 3 cm of the ride height has its feet down
  walk_speed_mps: 0.1            # choice: the legs walk when the onboard estimate of the forward speed is above 0.1 m/s at the floor (the policy's slowest trained speeds are near 0, configs/legs.yaml); otherwise they stand
  walk_max_tilt_deg: 35.0        # and the body tilted less than the Phantom 3's max tilt (DJI spec 35 deg, as configs/aero.yaml max_tilt_deg): tilted more it has fallen over, and the legs stand
rangefinder:
  enabled: true                  # rng_1: the CG's height along the body's down axis, for RNGFND1_TYPE 100 (SITL)
  max_m: 5.0                     # = RNGFND1_MAX in ardupilot/twin-quadx.parm; beyond it (or tilted past level) it reads this
param_file: ardupilot/twin-quadx.parm   # the ArduPilot parameters for this frame (sim_vehicle.py --add-param-file)
