# The natural walker's legs (../legs_gait.yaml) with the similarity clock at the whole of
# similarity's stride instead of 0.6 of it: the ablation gait_share1.yaml trains and flies it.
base: ../legs_gait.yaml
env:
  gait_clock: {stride_share: 1.0}
