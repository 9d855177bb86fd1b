# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_3
seed: 303
gates:
  - {position: [39.06, -1.21, 6.20], yaw_deg: 92.9, width_m: 2.70, height_m: 2.70}
  - {position: [23.12, 18.07, 4.78], yaw_deg: 143.6, width_m: 2.90, height_m: 2.90}
  - {position: [1.39, 27.20, 2.88], yaw_deg: 159.1, width_m: 2.60, height_m: 2.60}
  - {position: [-19.45, 34.49, 3.65], yaw_deg: -166.8, width_m: 3.20, height_m: 3.20}
  - {position: [-36.38, 15.87, 5.81], yaw_deg: -109.1, width_m: 3.10, height_m: 3.10}
  - {position: [-34.41, -9.27, 5.79], yaw_deg: -73.6, width_m: 2.70, height_m: 2.70}
  - {position: [-24.37, -27.69, 3.62], yaw_deg: -23.0, width_m: 2.90, height_m: 2.90}
  - {position: [-0.31, -22.96, 2.89], yaw_deg: 8.9, width_m: 2.90, height_m: 2.90}
  - {position: [23.77, -20.63, 4.80], yaw_deg: 27.9, width_m: 2.70, height_m: 2.70}
cones:
  - {position: [31.32, 0.91]}
  - {position: [29.98, 17.98]}
  - {position: [14.13, 15.59]}
  - {position: [5.82, 31.93]}
  - {position: [-8.02, 23.93]}
  - {position: [-15.34, 39.84]}
  - {position: [-22.96, 27.77]}
  - {position: [-39.85, 22.19]}
  - {position: [-33.03, 8.25]}
  - {position: [-42.72, -3.83]}
  - {position: [-28.33, -11.65]}
  - {position: [-30.66, -28.31]}
  - {position: [-16.45, -22.45]}
  - {position: [-1.76, -29.72]}
  - {position: [6.67, -17.23]}
  - {position: [22.37, -27.01]}
  - {position: [26.36, -12.95]}
  - {position: [41.95, -8.83]}
