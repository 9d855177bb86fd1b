# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_1
seed: 101
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [129.79, -20.73]
  - [82.75, 79.31]
  - [22.29, 97.82]
  - [-28.29, 108.52]
  - [-59.61, 38.19]
  - [-72.73, 8.18]
  - [-104.47, -63.03]
  - [-51.03, -121.00]
  - [27.66, -59.30]
  - [66.66, -56.51]
