# Motion capture (twin/onboard/mocap.py) and the body-velocity estimator (twin/onboard/estimator.py).
# paper.md III.B (Real World Environment): the real robot's body is tracked by OptiTrack Flex 3 cameras.
mocap:
  rate_hz: 100                 # OptiTrack Flex 3 product page: 100 FPS (from memory, not checked here); DESIGN.md, Time: mocap 100 Hz
  latency_s: 0.010             # OptiTrack Flex 3 product page: 10 ms latency (from memory, not checked here); Motive reports it as system latency, mid-exposure to transmit (docs.optitrack.com, Latency Measurements)
  position_noise_std_m: 0.0005 # estimate: Motive docs (Quick Start Guide: Precision Capture): a well-tracked marker has a sub-millimetre mean residual; 0.5 mm per axis, the upper half, for the 640x480 (0.3 MP) Flex 3, OptiTrack's lowest-resolution camera (from memory, not checked here)
  yaw_noise_std_rad: 0.005     # estimate: 0.5 mm marker noise across a ~10 cm marker spread gives ~0.5/100 rad (0.3 deg)
  dropout_prob: 0.01           # estimate: 1 frame in 100 lost to a brief occlusion (a swinging leg crossing a marker's rays)
  burst_prob: 0.002            # estimate: a longer occlusion starts about every 5 s (500 frames) of flight
  burst_frames: [5, 30]        # estimate: bursts of 50-300 ms, a leg or the body hiding markers for part of a stride
  outlier_prob: 0.001          # estimate: about one marker swap or ghost marker every 10 s
  outlier_magnitude_m: 0.10    # estimate: a swap jumps by about a marker spacing (5-20 cm on a Phantom-sized rigid body)
# The flight controller's accelerometer as the onboard computer reads it (twin/onboard/imu.py), for
# the IMU-aided estimator.  The Phantom 3's IMU part is not public; these are InvenSense MPU-6000
# figures (PX4/ArduPilot boards' common part; datasheet PS-MPU-6000A-00, from memory, not checked here).
imu:
  accel_noise_density_mps2_rthz: 0.0039  # MPU-6000 datasheet: 400 ug/sqrt(Hz) = 400e-6 * 9.80665
  accel_bias_std_mps2: 0.05              # estimate: what the autopilot's accelerometer calibration leaves; the MPU-6000's uncalibrated zero-g tolerance is +-50 mg (0.49 m/s^2), datasheet
  accel_bias_walk_mps2_rts: 0.0005       # estimate: a consumer MEMS accelerometer's in-run bias drift, of the order of 0.05 mg per sqrt(s)
estimator:
  aiding: imu                  # none: mocap only (the paper's robot had no IMU link); imu: the accelerometer (imu: above, or HIGHRES_IMU + ATTITUDE over MAVLink) as the filter's input
  model: constant_velocity     # choice: the policy needs velocity only; constant_acceleration and singer are there for tuning (twin estimator tune)
  # choice, m^2/s^3, tuned twice, with measurement_noise_std_m below.  On a smooth 0-0.5-0.75-
  # 1.0 m/s flight with 0.5 m/s^2 ramps (the ramp test in tests/twin/onboard/test_estimator.py) and R at
  # the true 0.5 mm: RMSE 0.0144-0.0159 m/s over 0.005-0.02, 0.019 at 0.05, 0.046 at 1.  On the
  # twin's default flight (`twin fly`), whose airframe the walking legs shake by about 0.1 m/s at
  # 1.5-2 Hz and kick at every foot strike, replayed through this mocap model for seeds 0-2:
  # with R 0.5 mm, 0.044 at 0.01, 0.037 at 0.1, 0.034 at 0.2; with R 1 mm, 0.028 at 0.2;
  # with R 2 mm, 0.028 at 0.2, 0.027 at 0.4.  Flown in the loop (seeds 0-3) R 2 mm / 0.4 gave
  # 0.026-0.029 m/s, R 0.5 mm / 0.2 gave 0.031-0.035.  On the plant (one integrator for the
  # whole robot, issue 8), flown in the loop, seeds 0-3, R 2 mm: 0.025-0.031 at 0.4, 0.026-0.028
  # at 0.6, 0.027-0.028 at 1.0.  Issue 11: R at the true 0.5 mm, so 0.2, the best of those sweeps
  # at that R (what `aiding: none` flies; `twin estimator tune` searches it on data).
  accel_noise_psd: 0.2
  jerk_noise_psd: 1.0          # choice, m^2/s^5: the same sweep (0.5-100) for constant_acceleration: RMSE 0.011-0.012 m/s at 0.5-1, 0.018 at 5; 1 for the quicker response
  # The filter's R: the mocap's true noise (mocap.position_noise_std_m).  It was 2 mm, 4x, to stand
  # for the foot strikes' jolts a mocap-only constant-velocity model cannot follow (with R at the
  # true noise its NIS gate threw out ~60 good frames a flight); the IMU-aided filter measures
  # those jolts, and the price of the inflated R (a covariance 4-300x the real error, mean NIS 0.3
  # against 3) is gone.  Mocap only, on the default flight, seed 0, `twin fly`: RMSE 0.0257 m/s,
  # lag 29.6 ms, mean NEES 0.04 and NIS 0.27 at R 2 mm (issue 11's "before").
  measurement_noise_std_m: 0.0005
  singer_tau_s: 0.1            # choice (singer only): a manoeuvre time constant of the order of a foot strike's jolt
  singer_accel_std_mps2: 1.0   # choice (singer only): twice the controller's ~0.5 m/s^2
  gate_probability: 0.999      # choice: one good frame in 1000 wrongly rejected (chi-square, 3 dof: NIS gate 16.3)
  max_prediction_s: 0.1        # choice: two policy periods (20 Hz); at the controller's ~0.5 m/s^2 an open-loop prediction may be off by 0.05 m/s by then
  initial_velocity_std_mps: 1.0     # choice: the paper's walking speeds reach 1.0 m/s (paper.md, Fig. 5)
  initial_acceleration_std_mps2: 1.0  # choice: twice the controller's ~0.5 m/s^2 (constant_acceleration only)
  imu:                         # what the IMU-aided filter assumes of the accelerometer
    # the part's own figure (imu: above): since the plant's IMU reads the specific force integrated
    # over its tick (the CG's change of velocity, as an autopilot's delta velocity), the filter's
    # strapdown prediction follows the plant's velocity and the part's noise is what is left.  It
    # was 0.0085 / 0.02, tuned on the paper walker's robot when it was the default and the IMU read
    # MuJoCo's accelerometer of the instant, which the implicit integrator's velocity steps did not
    # follow (seed 0, physics.npz, the CG's velocity step against that accelerometer: over 10 ms
    # walking 1.0 mm/s rms in x and 3.4 in z on the paper walker, an equivalent white noise of 0.010
    # and 0.034 m/s^2/sqrt(Hz); 0.16 and 1.1 mm/s on the coupled walker).  Measured on the default
    # flight, the robot at 200 Hz (`twin fly --check --no-compare --seed N`, summary
    # estimator.consistency: the walking part, 95 % intervals NEES 0.89-1.12, NIS 2.91-3.09).  At
    # 0.0085 / 0.02: seeds 0-3 mean NEES 0.39-0.43, NIS 2.83-2.96 (seeds 0, 1, 3 below), RMSE
    # 1.81-1.91 mm/s; seeds 4-7 NEES 0.40-0.47, NIS 2.80-2.88: a variance 2.5x the squared error.
    # With 0.005 vertical: at 0.0039 seeds 0-3 NEES 0.90-1.10, NIS 2.95-3.08, all four inside, RMSE
    # 1.53-1.70 mm/s, lag under 0.1 ms; seeds 4-7 NEES 1.01-1.30 (seeds 5 and 7 over), NIS
    # 2.94-3.01.  At 0.0041 seeds 0-7 NEES 0.84-1.21 (seeds 1 and 5 out), at 0.0043 0.80-1.12 (seeds
    # 1, 4, 5 out): one flight's mean scatters by about 0.07 (1 s batch means), more than the
    # interval's 0.058 for independent samples, and seeds 1 and 5 lie apart; over seeds 0-7 the mean
    # NEES is 1.08 at 0.0039, 1.00 at 0.0041, 0.94 at 0.0043.  The robot at 1 kHz
    # (rates.autopilot_hz) at 0.0039: NEES 0.89-0.96, NIS 2.93-3.05; at 500 Hz NEES 0.88-1.05 (seed
    # 3 0.01 below).  The paper walker (twin_paper.yaml) at 200 Hz: NEES 0.49-0.70 at 0.0085 / 0.02,
    # 1.05-4.8 and NIS 3.17-3.45 at 0.0039 / 0.005 (seed 0's walking RMSE 3.5 mm/s): overconfident
    # at its foot strikes.  `twin estimator tune RUN` (40 trials, seed 0) finds 0.0037 / 0.0036
    # (0.0041 / 0.0050 at 1 kHz), but it replays physics.npz's accelerometer of the instant, not the
    # integrated one the filter read: not a guide until the flight records that. Again after a
    # change to the plant or the rates: the two figures here, then `twin fly --check --no-compare
    # --seed N` for N = 0-3 (4 s each).
    accel_noise_density_mps2_rthz: 0.0039
    # world vertical: with 0.0039 horizontal, seeds 0-3, the NIS 2.96-3.09 at 0.0039 (seed 2 0.004
    # over), 2.96-3.09 at 0.0045 (seed 2 0.001 under its bar), 2.95-3.08 at 0.005; the forward NEES
    # within 0.005 of 0.005's.  The price: the vertical velocity's own NEES (the estimator's
    # covariance at the policy ticks, the walking part) 0.62-0.80 at 0.005 against 0.85-1.14 at
    # 0.0039.  It was 0.02 (the paper walker's, above).
    vertical_noise_density_mps2_rthz: 0.005
    accel_bias_std_mps2: 0.05
    accel_bias_walk_mps2_rts: 0.0005
    # an autopilot's integrated readings (HIGHRES_IMU over MAVLink, twin bridge): past the newest
    # one, or over a gap, the acceleration it measured is held, its change a white jerk of this
    # density (m^2/s^5).  Choice, by the link test (tests/twin/onboard/test_estimator_link.py,
    # walking with 10 m/s^2 foot strikes, seeds 0-7, queries at every phase of the readings):
    # mean NEES of a 200 Hz stream (the rate the bridge asks) 6.01 in 5.88-6.12 (1000: 7.14,
    # 2000: 5.38); at 1500 the others: 1 kHz 5.27, 250 Hz 5.10, 100 Hz 6.62.  (It was 2500 while
    # the filter moved the position with each hold's new velocity, h^2 instead of h^2 / 2 of
    # the acceleration: the jerk's extra variance stood for that error.)  The twin's own
    # readings hold until the next, always there: it does not apply to them
    hold_jerk_psd_m2ps5: 1500
