# The recipe behind the coupled walker (legs/policies/walker_coupled.*), as one pipeline:
# `twin legs train --pipeline configs/pipeline_walking.yaml --seed N` trains it from scratch
# into one run folder (twin/envs/pipeline.py; the same command with that --out resumes it).
# Every stage trains on the walking recipe (train_walking.yaml: the robot of twin.yaml, soft
# servos, ramped targets, a symmetric policy starting in the zero posture with a noise of e^-2,
# one of four envs the paper's) and changes what docs/runs/walker_coupled_history.md found to
# matter, in the order it was found, with its samples; it is not the lineage to the letter
# (that was 13 runs resumed by hand, RF's 100k at a learning rate of 1e-4 is left out, RA and RD's
# shares are one ramp in equal parts, RP and RQ are one stage on twin.yaml as it is).  Paths
# are relative to this file.
what: the coupled walker (configs/twin.yaml's robot), from scratch
# each stage ends with the coupled env's evaluation on the robot the walker ships on (`twin
# legs eval --env coupled --config configs/train_walking.yaml`, the walker_coupled.json's
# command, with 4 episodes instead of 20 to keep it short)
eval:
  config: train_walking.yaml
  speeds_mps: [0.5, 0.75, 1.0]
  episodes: 4
# then `twin legs check` of the exported policy on the default robot, seeds 0-3, as the command
# flies it (the default scenario and the range; walker_coupled.json: the walking bars, 93 of 93)
check:
  config: twin.yaml
  seeds: [0, 1, 2, 3]
stages:
  # R6 ("Training from scratch in a session"): run C's terms only (hip torque, ground force,
  # action rate, pitch rate), no clock, on the robot of the time: both servos at 10 N m/rad,
  # the legs' 25 % of the weight at every speed (the walking mode's vehicle_share 0.75), the rig
  # at the ride height.  +196 (Algorithm 1's score) at 1.05M
  - name: scratch
    config: train_walking.yaml
    samples: 1050000
    coupled:
      env: {clock: false}
      reward_terms: {pitch: 0.0, flight: 0.0, feet_off: 0.0, clock: 0.0}
    twin: &robot_of_the_lineage
      servo: {hip_kp_nm_per_rad: 10.0}
      autopilot: {weight_support: {vehicle_share: 0.75, by_speed: null, height_offset_m: 0.0}}
  # R6p ("Training on with the pitch term and randomisation"): reward_terms.pitch 10 (69 of 93
  # bars against 62 without, 250k samples on), resumed to 2.2M
  - name: pitch
    config: train_walking.yaml
    samples: 1150000
    start: final
    mode: resume
    coupled:
      env: {clock: false}
      reward_terms: {flight: 0.0, feet_off: 0.0, clock: 0.0}
    twin: *robot_of_the_lineage
  # Rf ("The flight term, the walking share and foot placement"): reward_terms.flight 2 (79 of
  # 93 bars against 75 without at 2.55M), resumed to 3.35M
  - name: flight
    config: train_walking.yaml
    samples: 1150000
    start: final
    mode: resume
    coupled:
      env: {clock: false}
      reward_terms: {feet_off: 0.0, clock: 0.0}
    twin: *robot_of_the_lineage
  # Rd and Rd2 ("The gait clock, the feet-off term and the action noise"): feet_off 1 for 750k,
  # then 2 for 700k (85 of 93 bars at 4.8M): here a ramp 1 -> 2 in two equal parts
  - name: feet-off
    config: train_walking.yaml
    samples: 1450000
    start: final
    mode: resume
    coupled:
      env: {clock: false}
      reward_terms: {clock: 0.0}
    twin: *robot_of_the_lineage
    ramp: {key: coupled.reward_terms.feet_off, start: 1.0, end: 2.0, segments: 2}
  # RB and RB2 ("The clock at the gait's own cadence"): fine-tuned onto the gait clock (legs.yaml
  # env.gait_clock, 5.7 Hz; extended+body widened to extended+body+clock), reward_terms.clock
  # 4, the noise reset to e^-3 (train_walking.yaml's fine_tune_log_std): 85 bars at 6.2M
  - name: clock
    config: train_walking.yaml
    samples: 1400000
    start: final
    twin: *robot_of_the_lineage
  # RA and RD ("The legs' share of the weight"): the legs' share 30 % (350k) then 35 % (100k),
  # 88-89 bars: here a ramp of the vehicle's share 0.70 -> 0.65 in two equal parts
  - name: share
    config: train_walking.yaml
    samples: 450000
    start: final
    mode: resume
    twin:
      servo: {hip_kp_nm_per_rad: 10.0}
      autopilot: {weight_support: {by_speed: null, height_offset_m: 0.0}}
    ramp: {key: twin.autopilot.weight_support.vehicle_share, start: 0.70, end: 0.65, segments: 2}
  # RH125 ("Stiffer hips"): the hips at 12.5 N m/rad (twin.yaml's), the noise kept, learning
  # rate 3e-4 (legs.yaml): 89 bars after 500k; 600k here for RF's 100k left out
  - name: hips
    config: train_walking.yaml
    samples: 600000
    start: final
    twin:
      autopilot: {weight_support: {vehicle_share: 0.65, by_speed: null, height_offset_m: 0.0}}
    train: {fine_tune_log_std: null}
  # RK ("The legs' share by speed and the rig's height"): the legs 30 % to 0.5 m/s, 45 % from
  # 1.0 m/s, the noise kept: 89-93 bars from 750k on, 1.2M
  - name: by-speed
    config: train_walking.yaml
    samples: 1200000
    start: final
    twin:
      autopilot:
        weight_support:
          vehicle_share: 0.70
          by_speed: {speeds_mps: [0.5, 1.0], shares: [0.70, 0.55]}
          height_offset_m: 0.0
    train: {fine_tune_log_std: null}
  # RP and RQ (the same section): learning rate 1e-4 on twin.yaml as it is (the rig 3 mm below
  # the ride height, the legs 25 % to 0.5 m/s and 45 % from 1.0 m/s): 93 of 93 bars, 250k
  - name: rig
    config: train_walking.yaml
    samples: 250000
    start: final
    train: {learning_rate: 1.0e-4, fine_tune_log_std: null}
# `twin legs sweep --pipeline configs/pipeline_walking.yaml --storage URL --study NAME`: the
# seed and two settings the history left at one value each
sweep:
  objective: check  # twin legs check's bars held, then the coupled env's score
  params:
    seed: {choices: [0, 1, 2, 3, 4, 5, 6, 7]}
    stages.pitch.coupled.reward_terms.pitch: {low: 5.0, high: 20.0, log: true}
    stages.rig.twin.autopilot.weight_support.height_offset_m: {low: -0.004, high: -0.002}
  heartbeat_s: 60
  max_retry: 2
