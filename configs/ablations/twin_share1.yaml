# ../twin_gait.yaml on legs_share1.yaml (the clock at the whole similarity stride): the robot
# the ablation gait_share1.yaml is checked on.  Its files are relative to this one.
base: ../twin_gait.yaml
files:
  aero: ../aero.yaml
  legs: legs_share1.yaml
  estimation: ../estimation.yaml
  scenario: ../scenarios/walk.yaml
bars:
  range: {scenario: ../scenarios/range.yaml}
