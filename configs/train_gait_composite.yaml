# The natural walker's last stage (configs/pipeline_gait.yaml): train_gait.yaml on its walking
# robot, twin_natural.yaml (the rate loop on the whole robot's inertia).
base: train_gait.yaml
twin: twin_natural.yaml
