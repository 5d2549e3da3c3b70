# Workplane calibration; corners_camera is the source of truth, the rest derives.
workplane:
  source: aruco_depth
  camera_frame: st_cam_color_optical_frame
  corner_order:
  - lower_left
  - upper_left
  - upper_right
  - lower_right
  corners_camera:
  - - -0.400467
    - 0.423514
    - 1.278
  - - -0.40078
    - 0.12564
    - 1.799
  - - 0.400483
    - 0.125982
    - 1.799
  - - 0.399906
    - 0.42359
    - 1.278
  normal_camera:
  - 0.000227
  - -0.868224
  - -0.496173
  camera_from_workplane:
    translation:
    - -0.400467
    - 0.423464
    - 1.277971
    quaternion_xyzw:
    - 0.864919808
    - 7.73e-05
    - 8.6173e-05
    - 0.501910064
  size_m:
  - 0.800818
  - 0.600076
  planarity_rms_m: 5.8e-05
  planarity_max_m: 5.8e-05
