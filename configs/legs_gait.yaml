# The legs of the natural walker (configs/pipeline_gait.yaml): legs.yaml with the gait clock at
# the cadence of dynamic similarity (legs.metrics.similarity_stride_m: 2.3 h Fr^0.3, Alexander,
# Nature 261, 1976) at 0.6 of its stride, the cadence 1/0.6 quicker: 1.83 / 2.41 / 2.85 Hz a
# foot at 0.5 / 1.0 / 1.5 m/s.  Choice: the acceptance asks for at least half the similarity
# stride; at the whole of it the scripted gait turned past 45 deg from 0.75 m/s (the whole, from
# scratch, is untried: docs/runs/gait_study.md), and a quicker clock leaves a swing too short to
# lift a foot (at 3.5 Hz, 114 ms).
base: legs.yaml
env:
  gait_clock: {cadence: similarity, frequency_hz: null, stride_share: 0.6}
