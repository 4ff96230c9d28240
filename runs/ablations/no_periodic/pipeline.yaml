# The natural walker's first stage (../pipeline_gait.yaml's `scratch`: 2.5M samples from
# scratch on ../train_gait.yaml) without the periodic term (reward_terms.periodic 4), all else the same, to measure what it buys:
#   twin legs train --pipeline configs/ablations/gait_no_periodic.yaml --seed 0 --out runs/ablations/no_periodic
# against the gait pipeline's first stage on the same seed (`twin legs export` of its final
# checkpoint, `twin legs check --config configs/twin_gait.yaml`).  Paths are relative to this
# file.
what: the natural walker's first stage without the periodic term
eval:
  config: ../train_gait.yaml
  speeds_mps: [0.5, 1.0, 1.5]
  episodes: 4
check:
  config: ../twin_gait.yaml
  seeds: [0, 1, 2, 3]
stages:
  - name: scratch
    config: ../train_gait.yaml
    samples: 2500000
    coupled: {reward_terms: {periodic: 0.0}}
