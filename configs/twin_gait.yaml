# The robot of configs/twin.yaml with the natural walker's legs (configs/legs_gait.yaml, its
# similarity gait clock): what configs/train_gait.yaml trains on and `twin legs check --config
# configs/twin_gait.yaml --policy <its export>` flies.
base: twin.yaml
files:
  legs: legs_gait.yaml
