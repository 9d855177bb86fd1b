# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_5
seed: 105
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [52.52, 5.92]
  - [53.97, 29.84]
  - [38.33, 76.09]
  - [0.08, 86.81]
  - [-33.53, 99.09]
  - [-91.71, 81.12]
  - [-102.18, 33.38]
  - [-135.15, -28.98]
  - [-101.17, -90.00]
  - [-31.98, -126.26]
  - [0.09, -109.59]
  - [67.16, -122.27]
  - [118.85, -75.65]
