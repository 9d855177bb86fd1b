# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_train_2
seed: 102
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [129.67, -11.45]
  - [111.29, 80.79]
  - [72.56, 91.62]
  - [20.06, 92.80]
  - [-31.58, 99.46]
  - [-67.50, 77.37]
  - [-103.73, 41.09]
  - [-95.74, -29.00]
  - [-101.87, -75.59]
  - [-47.51, -102.32]
  - [6.55, -47.82]
  - [21.66, -36.06]
  - [61.50, -37.90]
