# The twin with the paper-trained walker (legs/policies/walker.npz) in the paper's loop: the
# base of configs/twin.yaml, the default twin, which flies the coupled policy on this robot.
# The files that configure its parts, how the legs hang from the quadrotor and the rates of
# the slow loops (DESIGN.md: Coupling, Time).  Paths are relative to this file; the policy's to
# the repository root.  `twin fly --config configs/twin_paper.yaml` flies the paper's walker.
files:
  aero: aero.yaml                 # the quadrotor and its controller (its payload.point_mass is set false here: the legs' weight comes back through the tether load)
  legs: legs.yaml                 # the legs' model, servos and contact
  estimation: estimation.yaml     # the mocap model and the velocity estimator
  scenario: scenarios/walk.yaml   # what `twin fly` flies by default
  policy: legs/policies/walker.npz  # the paper-trained walking policy (NumPy export)
coupling:
  # Hip height above the ground that the flight controller holds: where the legs reach the ground
  # in their nominal (zero) posture, 2 L cos(lean) + foot radius = 2 * 0.27 * cos(0.5) + 0.00075
  # (configs/legs.yaml); tests/twin check it against the leg model.
  ride_height_m: 0.4746
rates:
  policy_hz: 20                   # paper III: the policy runs at 20 Hz
  log_hz: 100                     # DESIGN.md, Time: log 100 Hz
  # the autopilot and the force model in lockstep with MuJoCo (autopilot_hz unset): the paper
  # walker's shadow loop stands at stall torque and pitches the airframe 12-29 deg; at 200 Hz
  # its flight came down on seed 0 (at 20.8 s; 500 Hz and 1 kHz: all of seeds 0-3 complete).
  # configs/twin.yaml, the walking robot, runs at 200 Hz
policy:
  # shadow: the paper's loop on the real robot (III.B): the policy drives its own training model
  # (kinematic body at the estimated velocity) and the servos follow that model's joint angles.
  # measured: the policy reads the twin's joint sensors.  The shipped policy, trained against a
  # body that cannot move, stands by pressing its legs into the ground at stall torque; on the
  # twin's thrust-held body that lifts and pitches the airframe (see README, twin fly).
  joint_angles: shadow
  # standing: zero_pose (the legs held in their zero posture, the policy idle) or policy (the
  # policy stands them, as the coupled env trains it to in Algorithm 2's standing phases,
  # where Algorithm 1 asks both feet down; the measured loop only)
  stand: zero_pose
  # the servo targets between policy steps: hold (each policy step's held for its 50 ms, the
  # paper's 20 Hz commands) or ramp (the onboard computer streams every physics step a target
  # ramped linearly from the last step's to the new, as the shadow loop streams its model's
  # joints; a first-order hold that turns each step's jump into a 50 ms slew; the measured loop
  # only; the coupled env trains with it)
  targets: hold
# The quadrotor's controller as the twin flies it: aero.yaml's gains but for the height loop,
# which is back at the PX4 defaults (MPC_Z_P 1.0, MPC_Z_VEL_P_ACC 4.0, MPC_Z_VEL_I_ACC 2.0).
# aero.yaml raises them for issue 3's 5 N load-step bar; with the feet on the ground that stiff
# loop fights the legs.  On the default flight, seeds 0-3, the stiff loop lost 3 of 4 flights
# (the airframe down at 36.6, 20.1 and 23.1 s), these gains none.
flight_controller:
  position: {p_z: 1.0}
  velocity: {p_z: 4.0, i_z: 2.0}
  # PX4 MC_RR_INT_LIM / MC_PR_INT_LIM 0.30 of the normalised torque: with the rotors' roll and
  # pitch authority at hover collective, 1.9 N m (README, from the mixer's rotor limits), and
  # the bolted parts' 0.0106 kg m^2, 0.3 * 1.9 / 0.0106 = 54 rad/s^2.  aero.yaml's 10 rad/s^2 is
  # 0.1 N m here, less than the legs' weight moment (0.26 N m, the legs 6.5 cm behind the hip):
  # measured before the autopilot held that moment as a feed-forward (twin/autopilot.py),
  # the airframe drifted 11 cm back after take-off and pitched.  With the feed-forward the end
  # of the default flight (seeds 0-3) and the standing test come out the same with either limit.
  rate: {i_limit_radps2: [54.0, 54.0, 8.0]}
autopilot:
  # The inertia the rate loop's torques assume (its gains are angular accelerations).  Walking,
  # the bolted parts' (airframe, connector, hip servos: 0.0110 / 0.0106 / 0.0155 kg m^2): the
  # legs hang on servos and at the attitude loop's upper frequencies the airframe turns without
  # them (measured with the whole robot's, seeds 0-3: the hip's tracking error 0.07-0.19 m in the
  # walking segments against 0.06-0.10 m, the estimator's RMSE 0.030-0.032 m/s against
  # 0.025-0.031).  Standing, the whole robot's
  # (0.046 / 0.046 / 0.019 kg m^2, 4.2-4.4 times in roll and pitch): the feet are pinned by the
  # ground and the legs, held by servos stronger than the rotors' pitch authority, turn with the
  # body about the feet, so the bolted gains are 4 times too soft and the robot rocks off its
  # feet (measured, with everything else as here: standing at 3 mm below ride height both feet
  # down 27 % of 10 s, and the default flight ended with both down 23-25 % of its last second on
  # seeds 0-3; 100 % with these).  The schedule is bumpless: FlightController.set_inertia keeps
  # the integrators' torque.
  walk_inertia: bolted
  stand_inertia: composite
  # Standing, the autopilot knows the feet are on the ground (PX4's flying_but_ground_contact):
  # no horizontal position hold, the horizontal velocity and rate integrators reset when the
  # legs stand and held after: what they learnt walking (drag trim, a tilt) would tilt the robot
  # onto one foot, and against the feet's friction they would wind up (measured without it: the
  # default flight ended with both feet down 0 % of its last second on seeds 0, 2 and 3).
  stand_ground_contact: true
  # The walking mode (issue 9, aero.controller Setpoint.weight_support), flown by the coupled
  # training env (PseudoLocomotionCoupled-v0), and by `twin fly` / `twin sitl` while the legs
  # walk with walk_mode: weight_support (below): a body-weight-support rig as in
  # gait rehabilitation.  The collective carries vehicle_share of the robot's weight and the legs
  # the rest; the height loop is a spring-damper without integrator (an integrator would take
  # the legs' share back): natural frequency sqrt(pos_p_z * vel_p_z), damping ratio
  # vel_p_z / (2 sqrt(pos_p_z * vel_p_z)).  Choice, measured (README, "A symmetric policy"):
  # 25 % on the legs and sqrt(11.2 * 22) = 15.7 rad/s (2.5 Hz), damping 0.70, i.e. at 1.87 kg
  # 461 N/m and 41 N s/m.  From the same policy on soft servos, 150k samples more: 15 % and
  # 1.6 Hz (7, 14) scored -92 on Algorithm 1 (run S3), 25 % and 1.6 Hz -44 (S4); from S4, 2.5
  # Hz rose to +69 by 850k (S5) where 4 Hz (18, 35) peaked at +31 and fell back to -14 (S6).  PX4's
  # default (MPC_Z_P 1.0, MPC_Z_VEL_P_ACC 4.0) is 7.5 N/m, which let a stance push launch the
  # toy's body 8-11 cm.
  # The robot the coupled policy walks (twin.yaml) puts 25-45 % on the legs, by speed.
  # Standing in the zero posture in this mode (the stop after a walk), the vehicle carries
  # stand_share, reached at share_rate_per_s.  Choice, measured (README, "The stop"): on the
  # walking share the soft-servo legs stood on 4.4 N, the lighter foot chattered and slid, both
  # feet down 0.87-0.91 of the default flight's last second (seeds 0-3); on 0.5, ramped over
  # 1 s, 1.00 on every seed (7.2 N).  Stepped at once, the robot rocked off its feet (seed 0:
  # stepped to 0.5 it rolled 6.7 deg before it stood; to 0.6 the flight was lost).
  # by_speed (optional, none here): the walking share scheduled on the speed setpoint, as a
  # treadmill rig's unloading is set per speed, e.g. {speeds_mps: [0.5, 1.0], shares: [0.7,
  # 0.55]}: vehicle_share at rest, linear through the knots, the last beyond, reached at
  # share_rate_per_s in the twin's flights; the coupled env flies the same.
  weight_support:
    vehicle_share: 0.75
    stand_share: 0.5
    share_rate_per_s: 0.25
    pos_p_z: 11.2
    vel_p_z: 22.0
  # How the twin's flights carry the robot while the legs walk: hold (the position hold; the body
  # the shipped policy, trained on the paper's body that cannot move, expects) or weight_support
  # (the walking mode above; for a policy trained on the coupled env, with policy.joint_angles:
  # measured, as its +body observation needs).
  walk_mode: hold
# The servos' settings on this robot where they differ from the legs' servo model
# (configs/legs.yaml, servo section, the same keys): e.g. kp_nm_per_rad: 10 for servos set soft.
# On the KRS-2572HV the holding gain is the ICS "stretch" (1 weak to 127 strong, Kondo's ICS
# library setStrc; "similar to a P gain"); legs.yaml's 56 N m/rad reproduces the datasheet's
# 60-degree step.
servo:
  # The noise of the position the robot's servos report (standard deviation; the measured loop
  # reads it, the shadow its own model exactly): one count of the ICS 3.5 position, 270 deg over
  # 3500-11500 (ICS 3.5 manual, KRS-2572HV datasheet; configs/hardware.yaml) = 5.9e-4 rad;
  # assumed, Kondo gives no noise figure.  It matters beyond its size: with exact readings a
  # walk that starts from the zero posture stays mirror-symmetric under a symmetric policy,
  # both legs as one (README, "The servos' readout breaks the mirror image").
  position_noise_rad: 5.9e-4
bars:
  velocity_rmse_mps: 0.03         # issue 4: the estimator's forward-velocity RMSE on the default scenario
  # `twin fly --check` and `twin legs check` (each seed): the velocity estimator over the
  # flight's walking part (twin/flights/estimator_check.py); issue 11's bars (README, "The
  # velocity estimator")
  estimator:
    # the two-sided chi-square interval the mean NEES (forward velocity, 1 dof) and the mean
    # NIS (3 dof) must fall in: Bar-Shalom, Li, Kirubarajan (2001) sec. 5.4's 95 %.  One
    # flight's samples are correlated in time, which makes it a strict test (README)
    interval_probability: 0.95
    velocity_rmse_mps: 0.02       # issue 11: the forward-velocity RMSE
    velocity_lag_ms: 10.0         # issue 11: the estimate at most 10 ms late (or early)
  # `twin legs check`: issue 9's acceptance of a walking policy in the twin's own flight (the
  # default scenario, the measured loop, each seed); every figure is the issue's
  walking:
    seeds: [0, 1, 2, 3]
    held_out_seeds: [4, 5, 6, 7]  # issue 29: seeds no training or tuning looked at (--held-out)
    segments: [walk_0.50, walk_0.75, walk_1.00]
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
  # `twin legs check`: issue 29's range scenario, flown beside the default one on the same
  # seeds (measured loop), each of these segments held to the walking bars above (both feet
  # off, the stance foot's speeds, pitch, hip height; the flight's tether load, stop, estimator)
  range:
    scenario: scenarios/range.yaml
    segments: [walk_0.25, walk_0.50, walk_0.75, walk_1.00, walk_1.25, walk_1.50,
               turn_left_0.50, turn_right_0.50, turn_left_1.00, turn_right_1.00]
  # `twin legs check`: issue 29's natural gait, in every barred segment of both scenarios
  # (walking.segments, range.segments); every figure is the issue's.  The yardstick is dynamic
  # similarity (Alexander, Nature 261, 1976: a relative stride of about 2.3 Fr^0.3 at
  # Fr = v^2 / (g h), h the hip's height: legs.metrics.similarity_stride_m)
  gait:
    # the swing foot's median peak height above the ground, at least: 15 mm at 0.25 m/s,
    # 25 mm from 0.5 m/s on (the paper-trained walker lifts its feet 25-140 mm, README)
    swing_height_median_m: {from_speeds_mps: [0.0, 0.5], at_least_m: [0.015, 0.025]}
    stride_vs_similarity: 0.5     # the stride at least half dynamic similarity's
    # the cadence rising with speed, at 1.5 m/s at least 1.2 times that at 0.5 m/s
    cadence_ratio: {speeds_mps: [0.5, 1.5], at_least: 1.2}
