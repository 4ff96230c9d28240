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
  # 1.0 m/s flight with 0.5 m/s^2 ramps (the ramp test in tests/twin/test_estimator.py) and R at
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
    # the part's own figure (imu: above, 0.0039), which the default flight's consistency asks
    # for.  It was 0.0085, 2x the part's, measured on the paper walker's robot
    # (configs/twin_paper.yaml) when it was the default: its stiff servos make MuJoCo's
    # implicit integrator move the velocity by other than the acceleration its accelerometer
    # reports, over 10 ms walking 1.0 mm/s rms in x and 3.4 in z (an equivalent white noise
    # of 0.010 and 0.034 m/s^2/sqrt(Hz); seed 0, physics.npz: the CG's velocity step against
    # the accelerometer's).  On the coupled walker (configs/twin.yaml, soft servos) that is
    # 0.16 and 1.1 mm/s (0.0016 and 0.011), and at 0.0085 / 0.02 the default flight (`twin
    # fly --seed N --json`, summary estimator.consistency: the walking part) had mean NEES
    # 0.37-0.42 against 0.89-1.12 and NIS 2.82-2.95 against 2.91-3.09 on seeds 0-3 (three
    # below), 0.40-0.42 and 2.78-2.86 on seeds 4-7: a variance 2.5x the squared error.  `twin
    # estimator tune RUN` (40 trials, the likelihood of the truth, 3 dof, the whole flight) on
    # each seed's run found 0.0040-0.0041 / 0.0050-0.0052.  In the loop, seeds 0-3, 0.005
    # vertical: at 0.0044 NEES 0.77-0.84 (0.011 vertical), at 0.0041 0.85-0.92 (seeds 0, 2
    # below), at 0.0039 0.91-0.98 and NIS 2.94-3.06, all four inside, RMSE 1.57-1.59 mm/s
    # (was 1.76-1.87); at 0.0037 NEES 0.98-1.06 (below the part's noise: not taken).  Seeds
    # 4-7 at 0.0039: NEES 0.95-1.12, NIS 2.89-2.99 (seed 5's NIS 0.02 below).  Over seeds 0-7
    # the mean NEES is 0.99: consistent; one flight's scatters by about 0.07 (1 s batch
    # means), more than the interval's 0.058 for independent samples.  The paper walker's
    # flight is overconfident with it (NEES 2.9-3.2, NIS 3.18-3.25; at 0.0085 / 0.02 NEES
    # 0.96-1.16, NIS 2.94-3.06).  Again after a change to the plant or the rates: `twin fly
    # --seed N --json --no-compare --out R`, `twin estimator tune R`, then `twin fly --check`.
    accel_noise_density_mps2_rthz: 0.0039
    # the world vertical's, a little above the part's: there the coupled walker's integrator
    # misses most (above).  The vertical velocity's NEES (seed 0's run replayed through the
    # filter at the policy rate, the walking part, 1 dof): 1.56 at 0.0039, 1.09 at 0.005, 0.96
    # at 0.0055, 0.86 at 0.006; `twin estimator tune` found 0.0050-0.0052 (above); in the loop
    # at 0.0039 the forward NEES and the NIS within 0.01 and 0.02 of 0.005's.  It was 0.02
    # (the paper walker's: NEES 0.89-1.01 / NIS 3.00-3.13 at 0.008, all four inside at 0.02).
    vertical_noise_density_mps2_rthz: 0.005
    accel_bias_std_mps2: 0.05
    accel_bias_walk_mps2_rts: 0.0005
