schema: toeid/video-truth/1
video: toe_vibration_240fps.mp4
sha256: 93e2ca7de4cec3e1376afe5655df28fc84bbb5269cda0f2a713a3c6b0f4fefb5
generator: toeid.video.make_vibration_clip
seed: 20260213
settings:
  omega_n: 60.3324
  zeta: 0.0181
  fps: 240.0
  duration: 5.0
  rest_angle_deg: 3.0
  release_deg: 10.0
  hold_s: 0.5
  noise: 4.0
  blur: 0.25
  polarity: dark
  codec: h264
  distractors: true
  size:
  - 640
  - 480
  crf: 18
truth:
  natural_frequency: 60.3324
  damping_ratio: 0.0181
  damped_frequency: 60.32251644166355
  rest_angle_rad: 0.05235987755982989
  release_angle_rad: 0.17453292519943295
  release_time_s: 0.5
  n_frames: 1200
  marker_radius_px: 12.0
  pivot_px:
  - 192.0
  - 264.0
  marker_distance_px:
  - 128.0
  - 332.8
  blur_px: 3.5451840421747383
  angle_convention: marker 1 (hinge side) -> marker 2, counter-clockwise as seen, image y down
  per_frame: toe_vibration_truth.csv
