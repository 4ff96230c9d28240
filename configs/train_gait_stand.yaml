# The natural walker's stand (configs/pipeline_gait.yaml, `stand`): train_gait_composite.yaml
# on the walker's own legs (twin_natural_walker.yaml: the clock that stands below a crawl), half
# of its 16 envs the paper's, their episodes from rest as Algorithm 2's (the stand it learns is
# the paper env's as much as the coupled robot's: there the body holds its height, here the
# soft vertical loop lets the robot sit on a shorter stance).
base: train_gait_composite.yaml
twin: twin_natural_walker.yaml
paper_envs: 8
paper_start_max_mps: 0.0
