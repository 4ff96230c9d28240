# The twin (twin/): the files that configure its parts, how the legs hang from the quadrotor and
# the rates of the slow loops (DESIGN.md: Coupling, Time).  Paths are relative to this file; the
# policy's to the repository root.
files:
  aero: aero.yaml                 # the quadrotor and its controller (its payload.point_mass is set false here: the legs' weight comes back through the tether load)
  legs: legs.yaml                 # the legs' model, servos and contact
  estimation: estimation.yaml     # the mocap model and the velocity estimator
  scenario: scenarios/walk.yaml   # what `twin fly` flies by default
  policy: legs/policies/walker.npz  # the shipped walking policy (NumPy export)
coupling:
  # Hip height above the ground that the flight controller holds: where the legs reach the ground
  # in their nominal (zero) posture, 2 L cos(lean) + foot radius = 2 * 0.27 * cos(0.5) + 0.00075
  # (configs/legs.yaml); tests/twin check it against the leg model.
  ride_height_m: 0.4746
rates:
  policy_hz: 20                   # paper III: the policy runs at 20 Hz
  log_hz: 100                     # DESIGN.md, Time: log 100 Hz
policy:
  # shadow: the paper's loop on the real robot (III.B): the policy drives its own training model
  # (kinematic body at the estimated velocity) and the servos follow that model's joint angles.
  # measured: the policy reads the twin's joint sensors.  The shipped policy, trained against a
  # body that cannot move, stands by pressing its legs into the ground at stall torque; on the
  # twin's thrust-held body that lifts and pitches the airframe (see README, twin fly).
  joint_angles: shadow
# The quadrotor's controller as the twin flies it: aero.yaml's gains but for the height loop,
# which is back at the PX4 defaults (MPC_Z_P 1.0, MPC_Z_VEL_P_ACC 4.0, MPC_Z_VEL_I_ACC 2.0).
# aero.yaml raises them for issue 3's 5 N load-step bar; with the feet on the ground that stiff
# loop fights the legs.  On the default flight, seeds 0-3, the stiff loop lost 3 of 4 flights
# (the airframe down at 36.6, 20.1 and 23.1 s), these gains none.
flight_controller:
  position: {p_z: 1.0}
  velocity: {p_z: 4.0, i_z: 2.0}
bars:
  velocity_rmse_mps: 0.03         # issue 4: the estimator's forward-velocity RMSE on the default scenario
