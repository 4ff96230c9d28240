# The natural walker's last stage (configs/pipeline_gait.yaml, `rate`): train_gait_stand.yaml on
# the walker's robot with its autopilot at 500 Hz (twin_natural_500hz.yaml), the robot it ships
# on; all else the stand's.
base: train_gait_stand.yaml
twin: twin_natural_500hz.yaml
