# The natural walker's first stage (../pipeline_gait.yaml's `scratch`: 2.5M samples from
# scratch on ../train_gait.yaml) with the similarity clock at the whole of similarity's stride
# instead of 0.6 of it (a foot's cadence 1/0.6 slower), all else the same:
#   twin legs train --pipeline configs/ablations/gait_share1.yaml --seed 0 --out runs/ablations/share1
# against the gait pipeline's first stage on the same seed (`twin legs export` of its final
# checkpoint, `twin legs check --config configs/twin_gait.yaml`).  Paths are relative to this
# file.
what: the natural walker's first stage with the clock at the whole similarity stride
eval:
  config: train_share1.yaml
  speeds_mps: [0.5, 1.0, 1.5]
  episodes: 4
check:
  config: twin_share1.yaml
  seeds: [0, 1, 2, 3]
stages:
  - name: scratch
    config: train_share1.yaml
    samples: 2500000
