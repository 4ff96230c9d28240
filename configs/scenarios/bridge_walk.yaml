# The walking command `twin bridge` flies the default walker on (and `twin bench bridge`, the
# chain's test): from standing, walk at 0.5 m/s for a few seconds and stop with both feet down.
name: bridge_walk
description: stand, walk at 0.5 m/s, stop
accel_mps2: 0.5          # as configs/scenarios/walk.yaml
climb_mps: 0.05          # as configs/scenarios/walk.yaml
settle_s: 1.0            # as configs/scenarios/walk.yaml
segments:
  - {name: stand, duration_s: 1.5, speed_mps: 0.0, legs: stand}
  - {name: walk_0.50, duration_s: 5.0, speed_mps: 0.5}
  - {name: stop, duration_s: 3.0, speed_mps: 0.0, legs: stand, height_offset_m: -0.003}
