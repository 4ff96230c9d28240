# How a run is looked at (twin/flights/view_config.py): the video of `twin fly --video` and the
# Rerun recording of `--rerun` (twin fly, twin legs eval, twin sitl, twin bridge).
video:
  fps: 25                         # 40 ms a frame: a whole number of the robot's 5 ms ticks
  width_px: 640                   # each view's; MuJoCo's default offscreen framebuffer
  height_px: 480
  # the robot's standing height (feet to the airframe's top, 0.63 m) a third of the picture's
  # height: the legs (0.54 m of it) about 0.28 of the picture; the camera's
  # distance follows from this and MuJoCo's 45 deg field of view (2.3 m)
  robot_height_fraction: 0.33
  overlay: true
  overlay_px: 14
  views:
    # the paper's Fig. 5 and 7: from the robot's right side, 8 deg above, walking left to
    # right across the picture
    - {name: side, azimuth_deg: 90, elevation_deg: -8}
    # a second view, side by side with the first: from behind (azimuth 0) or above
    # (elevation -90)
    # - {name: behind, azimuth_deg: 0, elevation_deg: -15}
rerun:
  application_id: quadbiped_twin
  file_hz: 50                     # half the log rate (100 Hz), twice the video's 25 fps
  live_hz: 10                     # 3-4 % of the loop's time at 10 Hz, 8 % at 25 (docs/viewing.md)
  weight_arrow_m: 0.5
  # samples sent in columns every second of simulated time: a call per entity per batch
  # instead of one per sample (about 35 us of Python each); a live viewer lags by as much
  batch_s: 1.0
