# The walking recipe (train_walking.yaml) on the envs alone, as it trained before the batched
# env: 4 envs of 2048 steps in subprocesses, one of them the paper's env.  The same rollout and
# share of the paper's env as the batched recipe: the yardstick its learning curve is compared
# with (docs/runs/batched_study.md).
base: train_walking.yaml
train:
  vec_env: subproc
  n_envs: 4
  n_steps: 2048
paper_envs: 1
