# ../train_gait.yaml on twin_share1.yaml (the clock at the whole similarity stride): what the
# ablation gait_share1.yaml trains and evaluates on.
base: ../train_gait.yaml
twin: twin_share1.yaml
