# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_3
seed: 103
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [111.44, 0.91]
  - [90.85, 63.51]
  - [48.65, 110.55]
  - [-31.19, 83.33]
  - [-76.52, 42.39]
  - [-52.09, -8.85]
  - [-85.66, -65.48]
  - [-39.84, -111.22]
  - [12.19, -81.56]
  - [65.27, -55.05]
