# The natural walker's legs as it ends (configs/pipeline_gait.yaml's last two stages, `stand`
# and `rate`, twin_natural_walker.yaml and twin_natural_500hz.yaml, which `twin legs check`
# flies it on): legs_gait.yaml with the clock
# that stands below a crawl.  Below 0.15 m/s the pattern the reward asks for is a stand, both
# feet down, and the clock the policy observes reads (0, 0) (gait_clock.stand_below_mps): the
# paper's Algorithm 2 crawls below that speed for a fifth of its steps on its way to its stops,
# where Algorithm 1 asks for both feet down, and a walk caught mid-swing there pays alpha + beta.
# From rest the clock walks on from its double support (at_rest); the duty rises from 0.6 at
# 0.5 m/s to 0.9 at 0.1 (a walk slowing puts its feet down for longer) and falls to 0.55 at
# 1.5 (the swing foot's speed about the hip, v d / (1 - d), under the servos' top speed).
# Measured (docs/runs/gait_study.md, "A stand below a crawl"): the stops stage's settings with
# this clock, seed 1's `longer` checkpoint fine-tuned 1.46M samples, the paper env's return
# 88.7 -> 96.0 %, its stops losing 0.7 points against 9.6.
base: legs_gait.yaml
env:
  gait_clock:
    cadence: similarity
    frequency_hz: null
    stride_share: 0.6
    duty: 0.95
    duty_by_speed: {speeds_mps: [0.1, 0.5, 1.0, 1.5], duties: [0.9, 0.6, 0.6, 0.55]}
    stand_below_mps: 0.15
    at_rest: double_support
