# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres
vehicle: car
name: car_test_4
seed: 204
width_m: 10
checkpoint_spacing_m: 50
control_points:
  - [105.03, 11.78]
  - [104.47, 53.59]
  - [43.99, 117.58]
  - [-13.55, 95.12]
  - [-54.85, 40.65]
  - [-55.52, 2.78]
  - [-42.91, -32.70]
  - [-20.11, -82.17]
  - [24.13, -116.51]
  - [93.34, -68.55]
