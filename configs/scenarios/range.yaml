# The speed range and the turns of a natural walker (issue 29), beside the default flight
# (walk.yaml) in `twin legs check`: take off, walk at 0.25 to 1.5 m/s in steps of 0.25 (the
# paper's Algorithm 2 commands up to 1.8 m/s), slow down, turn left and right at 0.5 m/s, slow
# down and stand, walk off again and turn left and right at 1.0 m/s, slow down and stop with
# both feet down.  Segments run in order; speeds ramp at accel_mps2 between them, the yaw rate
# steps.  The segments `twin legs check` holds to its bars are named in configs/twin_paper.yaml,
# bars.range.segments; the others (slow_down, slow_to_stand, resume, slow_to_stop) carry the
# body from one to the next.
name: range
description: take off, walk at 0.25-1.5 m/s, turn left and right at 0.5 and 1.0 m/s (20 deg/s), stand between, stop
accel_mps2: 0.5          # as walk.yaml and `twin legs eval` ramp
climb_mps: 0.05          # as walk.yaml
settle_s: 1.0            # as walk.yaml: a segment's figures leave out the first second after a change
segments:
  - {name: takeoff, duration_s: 3.0, speed_mps: 0.0, legs: stand}
  # 8 s at the slowest speed, as walk.yaml's first walking segment: at 0.25 m/s the stride of
  # dynamic similarity (0.30 m) takes 1.2 s, the steady 7 s hold about six of each foot
  - {name: walk_0.25, duration_s: 8.0, speed_mps: 0.25}
  - {name: walk_0.50, duration_s: 6.0, speed_mps: 0.5}
  - {name: walk_0.75, duration_s: 6.0, speed_mps: 0.75}
  - {name: walk_1.00, duration_s: 6.0, speed_mps: 1.0}
  - {name: walk_1.25, duration_s: 6.0, speed_mps: 1.25}
  - {name: walk_1.50, duration_s: 6.0, speed_mps: 1.5}
  # 1.5 to 0.5 m/s: 2 s of the ramp, walking straight, and 2 s at 0.5 (a steady part to
  # measure: the estimator's RMSE is held in every segment)
  - {name: slow_down, duration_s: 4.0, speed_mps: 0.5}
  # turns of 20 deg/s, the most the walker is asked for (issue 29): 120 deg each way; the
  # reversal settles for settle_s as a change of speed does (twin/scenario.py)
  - {name: turn_left_0.50, duration_s: 6.0, speed_mps: 0.5, yaw_rate_dps: 20.0}
  - {name: turn_right_0.50, duration_s: 6.0, speed_mps: 0.5, yaw_rate_dps: -20.0}
  # standing between, as walk.yaml stops: down to 0.25 m/s walking, then the legs stand with
  # the rig 3 mm lower (the 0.5 s ramp to rest inside the stand, as walk.yaml's stop)
  - {name: slow_to_stand, duration_s: 3.0, speed_mps: 0.25}
  - {name: stand, duration_s: 3.0, speed_mps: 0.0, legs: stand, height_offset_m: -0.003}
  # off again: 2 s of ramp to 1.0 m/s and 2 s straight before the turns
  - {name: resume, duration_s: 4.0, speed_mps: 1.0}
  - {name: turn_left_1.00, duration_s: 6.0, speed_mps: 1.0, yaw_rate_dps: 20.0}
  - {name: turn_right_1.00, duration_s: 6.0, speed_mps: 1.0, yaw_rate_dps: -20.0}
  - {name: slow_to_stop, duration_s: 4.0, speed_mps: 0.25}
  - {name: stop, duration_s: 4.0, speed_mps: 0.0, legs: stand, height_offset_m: -0.003}
