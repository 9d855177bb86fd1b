# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_6
seed: 106
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [98.42, 7.80]
  - [65.09, 32.48]
  - [51.19, 64.85]
  - [-0.28, 113.56]
  - [-48.67, 82.30]
  - [-97.35, 44.13]
  - [-95.74, -9.73]
  - [-67.83, -52.74]
  - [-51.19, -89.29]
  - [5.04, -91.90]
  - [40.26, -82.90]
  - [88.10, -66.52]
