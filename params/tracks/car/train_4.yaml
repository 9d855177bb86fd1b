# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_4
seed: 104
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [87.25, 11.90]
  - [100.72, 73.51]
  - [29.81, 99.02]
  - [-8.85, 69.71]
  - [-51.92, 43.38]
  - [-93.66, -2.22]
  - [-106.54, -75.43]
  - [-27.25, -110.45]
  - [56.36, -108.59]
  - [99.59, -61.23]
