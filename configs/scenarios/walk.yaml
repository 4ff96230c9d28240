# The default flight of `twin fly` (issue 4): take off to ride height from standing, walk at 0.5,
# 0.75 and 1.0 m/s, turn, slow down and stop with both feet down.  Segments run in order; speeds
# ramp at accel_mps2 between them.
name: walk
description: take off, walk at 0.5 / 0.75 / 1.0 m/s, turn 90 deg left, slow down, stop
accel_mps2: 0.5          # as `twin legs eval` ramps to its speeds (legs/evaluate.py)
climb_mps: 0.05          # choice: a gentle lift of the last millimetres to ride height
settle_s: 1.0            # choice: a segment's figures leave out the first second after a speed change
segments:
  - {name: takeoff, duration_s: 3.0, speed_mps: 0.0, legs: stand}
  - {name: walk_0.50, duration_s: 8.0, speed_mps: 0.5}
  - {name: walk_0.75, duration_s: 6.0, speed_mps: 0.75}
  - {name: walk_1.00, duration_s: 6.0, speed_mps: 1.0}
  - {name: turn, duration_s: 6.0, speed_mps: 0.5, yaw_rate_dps: 15.0}
  - {name: slow, duration_s: 4.0, speed_mps: 0.25}
  - {name: stop, duration_s: 4.0, speed_mps: 0.0, legs: stand, height_offset_m: -0.003}
