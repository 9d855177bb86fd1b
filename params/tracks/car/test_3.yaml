# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_test_3
seed: 203
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [54.63, 5.27]
  - [86.01, 62.00]
  - [80.80, 102.13]
  - [28.48, 131.45]
  - [-47.77, 94.33]
  - [-70.93, 48.56]
  - [-86.94, 24.42]
  - [-118.34, -28.16]
  - [-100.63, -89.32]
  - [-38.07, -126.07]
  - [2.32, -112.66]
  - [59.93, -68.46]
  - [57.57, -25.52]
