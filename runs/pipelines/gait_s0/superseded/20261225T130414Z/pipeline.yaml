# The natural walker (a walk's look across 0.25-1.5 m/s and in turns): `twin legs train
# --pipeline configs/pipeline_gait.yaml --seed N` trains it from scratch into one run folder
# (twin/envs/pipeline.py).  Paths are relative to this file.
what: the natural walker (configs/twin_natural.yaml's robot), from scratch
eval:
  # each stage's short evaluation flies the robot the walker walks on
  config: train_gait_composite.yaml
  speeds_mps: [0.5, 1.0, 1.5]
  episodes: 4
check:
  # the walker's own legs: its last stage's clock (legs_natural.yaml)
  config: twin_natural_walker.yaml
  seeds: [0, 1, 2, 3]
stages:
  # from scratch on the similarity clock with the gait's terms (train_gait.yaml): the run it
  # repeats (docs/runs/gait_study.md, g8) flew the whole range scenario at 2.5M, swing 27-49 mm
  # and strides 0.53-0.73 of similarity's, both feet off 14-33 % and the pitch 7-17 deg
  - name: scratch
    config: train_gait.yaml
    samples: 2500000
  # on with the same settings, for the walking bars (both feet off, pitch)
  - name: longer
    config: train_gait.yaml
    samples: 6000000
    start: final
    mode: resume
  # on the robot it walks on (twin_natural.yaml: the rate loop on the whole robot's inertia):
  # 1M samples of it from seed 0's second stage (docs/runs/gait_study.md, g13) brought both
  # feet off to 0.00-0.03 and the pitch to 0.9-3.3 deg up to 0.75 m/s, walking bars 77 -> 101 of
  # 108, gait 101 -> 108 of 116
  - name: composite
    config: train_gait_composite.yaml
    samples: 2000000
    start: final
    mode: resume
  # episodes that start at a speed drawn up to 1.5 m/s (Algorithm 2 from rest spends 16 % of
  # its time from 1.25 m/s, from these 30 %): 1M samples of it after 1M of the last stage
  # (docs/runs/gait_study.md, g14 against the same 2M of the last stage alone): both feet off
  # at 1.0 m/s 0.02-0.04 against 0.14-0.15, walking bars 103 against 99 of 108; after the last
  # stage's whole 2M (seed 0) 95 against 99, the paper env's return 88.4 % against 85.8 %
  - name: speeds
    config: train_gait_composite.yaml
    legs: {env: {body_motion: {start_max_mps: 1.5}}}
    samples: 1000000
    start: final
    mode: resume
  # the clock's duty falling with speed, 0.6 to 0.55 from 1.0 to 1.5 m/s (gait_clock.duty_by_speed:
  # the reward's pattern, not what the policy observes): 1M samples of it from seed 0's export
  # (docs/runs/gait_study.md, g15 against g17, the same samples without it): both feet off at
  # 1.0 m/s 0.03-0.04 against 0.16-0.20, at 1.25 m/s 0.22-0.26 against 0.35-0.37
  - name: duty
    config: train_gait_composite.yaml
    legs: &duty
      env:
        body_motion: {start_max_mps: 1.5}
        gait_clock: {duty_by_speed: {speeds_mps: [1.0, 1.5], duties: [0.6, 0.55]}}
    samples: 1000000
    start: final
    mode: resume
  # the pitch term at 40 instead of 10: 1M samples of it after the last stage (g19, seed 0):
  # walking bars 98 -> 103 of 108, range 207 -> 222 of 276, gait 92 -> 108 of 116; both feet off
  # at 1.25 m/s 0.22-0.26 -> 0.16-0.17, though the pitch at 1.0 m/s rose, 5.2-5.4 -> 6.0-6.2 deg
  - name: pitch
    config: train_gait_composite.yaml
    legs: *duty
    coupled: {reward_terms: {pitch: 40.0}}
    samples: 1000000
    start: final
    mode: resume
  # the clock's duty rising as the walk slows, 0.6 from 0.5 m/s to 0.8 at rest (where a walk
  # caught mid-swing at one of Algorithm 2's stops pays alpha + beta): 1M samples of it after
  # the last stage on seed 1 (docs/runs/gait_study.md, "The paper env's stops, looked at"):
  # walking bars 105 -> 108 of 109 (every bar of the default scenario on seeds 0-3; the paper
  # env's return 85.3 -> 85.5 %, its stops still 11.1 points), range 203 -> 193, gait 98 -> 88
  - name: stops
    config: train_gait_composite.yaml
    legs:
      env:
        body_motion: {start_max_mps: 1.5}
        gait_clock: {duty: 0.8, duty_by_speed: {speeds_mps: [0.5, 1.0, 1.5], duties: [0.6, 0.6, 0.55]}}
    coupled: {reward_terms: {pitch: 40.0}}
    samples: 1000000
    start: final
    mode: resume
  # the clock that stands below a crawl (legs_natural.yaml: both feet asked below 0.15 m/s and
  # the clock read (0, 0) there), half the envs the paper's from rest (train_gait_stand.yaml),
  # fine-tuned with the action noise back at e^-3 (resumed, the noise collapsed to e^-4.5, no
  # stage moved the stops): 1.46M samples of it from seed 1's `longer` checkpoint
  # (docs/runs/gait_study.md, "A stand below a crawl"): the paper env 88.7 -> 96.0 %, its stops
  # 9.6 -> 0.7 points lost, the coupled env's score 59 -> 77 %, both feet off at 1.0 m/s 0.49
  # -> 0.11; at e^-2 the same reached 98 % and lost the coupled walk (it fell from 1.0 m/s)
  - name: stand
    config: train_gait_stand.yaml
    legs: {env: {body_motion: {start_max_mps: 1.5}}}
    coupled: {reward_terms: {pitch: 40.0}}
    samples: 2000000
    start: final
    mode: fine_tune
