intrinsics:
  width: 1280
  height: 720
  fx: 920.0
  fy: 920.0
  ppx: 639.5
  ppy: 359.5
  model: inverse_brown_conrady
  coeffs:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
depth_scale_m: 0.001
frame_id: st_cam_color_optical_frame
