# The natural walker's stages on its robot (configs/pipeline_gait.yaml, `composite` to
# `stops`, and each stage's evaluation): train_gait.yaml on its walking robot,
# twin_natural.yaml (the rate loop on the whole robot's inertia).
base: train_gait.yaml
twin: twin_natural.yaml
