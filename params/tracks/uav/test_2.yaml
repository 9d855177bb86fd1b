# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_test_2
seed: 402
gates:
  - {position: [42.76, 3.97, 4.83], yaw_deg: 83.1, width_m: 3.00, height_m: 3.00}
  - {position: [27.17, 28.84, 3.52], yaw_deg: 146.6, width_m: 3.30, height_m: 3.30}
  - {position: [-2.13, 32.93, 4.94], yaw_deg: -177.9, width_m: 3.10, height_m: 3.10}
  - {position: [-28.24, 27.31, 4.25], yaw_deg: -132.2, width_m: 2.70, height_m: 2.70}
  - {position: [-31.65, -2.38, 3.81], yaw_deg: -87.2, width_m: 2.70, height_m: 2.70}
  - {position: [-25.29, -31.72, 5.12], yaw_deg: -42.6, width_m: 3.20, height_m: 3.20}
  - {position: [1.88, -34.20, 3.70], yaw_deg: 20.9, width_m: 3.40, height_m: 3.40}
  - {position: [20.29, -14.90, 4.39], yaw_deg: 42.9, width_m: 2.90, height_m: 2.90}
cones:
  - {position: [37.89, 8.52]}
  - {position: [37.84, 25.72]}
  - {position: [22.83, 24.14]}
  - {position: [17.61, 37.06]}
  - {position: [3.60, 26.59]}
  - {position: [-7.41, 37.84]}
  - {position: [-18.06, 25.57]}
  - {position: [-36.37, 27.19]}
  - {position: [-25.84, 10.10]}
  - {position: [-37.84, -1.79]}
  - {position: [-25.84, -15.09]}
  - {position: [-31.80, -32.76]}
  - {position: [-14.80, -29.77]}
  - {position: [-0.45, -39.62]}
  - {position: [2.26, -26.21]}
  - {position: [18.29, -25.21]}
  - {position: [18.49, -8.30]}
  - {position: [36.94, -11.81]}
  - {position: [37.48, 4.83]}
