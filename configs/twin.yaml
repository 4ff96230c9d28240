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
