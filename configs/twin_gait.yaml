# The robot of configs/twin.yaml with the natural walker's legs (configs/legs_gait.yaml, its
# similarity gait clock): what configs/train_gait.yaml trains on, the first stages of
# configs/pipeline_gait.yaml.  The walker then walks on twin_natural.yaml (this robot on the
# whole robot's inertia).
base: twin.yaml
files:
  legs: legs_gait.yaml
