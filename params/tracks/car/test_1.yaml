# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_test_1
seed: 201
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [106.85, 2.27]
  - [84.62, 69.47]
  - [42.82, 70.56]
  - [-21.26, 73.13]
  - [-63.16, 84.98]
  - [-107.79, 21.28]
  - [-106.52, -27.44]
  - [-59.65, -57.55]
  - [-7.38, -103.40]
  - [47.50, -85.43]
  - [62.37, -45.90]
