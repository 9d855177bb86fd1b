# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_test_3
seed: 403
gates:
  - {position: [57.18, 1.13, 4.66], yaw_deg: 85.0, width_m: 2.70, height_m: 2.70}
  - {position: [50.42, 23.38, 4.89], yaw_deg: 135.3, width_m: 3.30, height_m: 3.30}
  - {position: [27.58, 29.56, 4.14], yaw_deg: 167.0, width_m: 3.00, height_m: 3.00}
  - {position: [4.09, 34.29, 3.06], yaw_deg: 176.1, width_m: 3.20, height_m: 3.20}
  - {position: [-18.98, 32.70, 2.58], yaw_deg: -150.7, width_m: 3.10, height_m: 3.10}
  - {position: [-32.11, 13.77, 3.11], yaw_deg: -128.5, width_m: 3.00, height_m: 3.00}
  - {position: [-47.50, -3.28, 4.20], yaw_deg: -118.0, width_m: 3.30, height_m: 3.30}
  - {position: [-52.37, -23.44, 4.90], yaw_deg: -80.2, width_m: 2.60, height_m: 2.60}
  - {position: [-39.19, -43.40, 4.61], yaw_deg: -23.3, width_m: 3.10, height_m: 3.10}
  - {position: [-20.01, -38.95, 3.58], yaw_deg: 22.1, width_m: 3.30, height_m: 3.30}
  - {position: [0.01, -27.36, 2.70], yaw_deg: 15.9, width_m: 3.20, height_m: 3.20}
  - {position: [24.03, -26.84, 2.73], yaw_deg: 8.9, width_m: 3.00, height_m: 3.00}
  - {position: [45.89, -19.74, 3.65], yaw_deg: 39.7, width_m: 3.20, height_m: 3.20}
cones:
  - {position: [51.64, 6.47]}
  - {position: [56.50, 23.97]}
  - {position: [39.95, 22.95]}
  - {position: [28.54, 35.42]}
  - {position: [15.68, 25.31]}
  - {position: [4.74, 40.84]}
  - {position: [-6.81, 29.99]}
  - {position: [-17.94, 39.02]}
  - {position: [-19.39, 21.73]}
  - {position: [-36.35, 17.25]}
  - {position: [-34.20, 2.25]}
  - {position: [-51.73, -1.54]}
  - {position: [-45.64, -15.31]}
  - {position: [-58.03, -23.85]}
  - {position: [-43.55, -33.14]}
  - {position: [-36.96, -48.92]}
  - {position: [-26.79, -35.49]}
  - {position: [-12.61, -42.84]}
  - {position: [-5.71, -25.15]}
  - {position: [8.93, -31.69]}
  - {position: [18.54, -22.23]}
  - {position: [30.01, -32.78]}
  - {position: [38.04, -16.93]}
  - {position: [57.27, -17.10]}
  - {position: [51.64, -0.27]}
