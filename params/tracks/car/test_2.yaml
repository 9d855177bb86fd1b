# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_test_2
seed: 202
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [126.50, -12.37]
  - [102.73, 77.72]
  - [78.11, 119.02]
  - [-10.09, 137.06]
  - [-46.09, 64.26]
  - [-101.04, 55.29]
  - [-134.69, -0.14]
  - [-76.63, -50.10]
  - [-41.37, -92.14]
  - [2.82, -119.23]
  - [67.42, -85.33]
  - [94.15, -52.08]
