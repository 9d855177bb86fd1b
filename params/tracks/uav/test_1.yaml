# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_test_1
seed: 401
gates:
  - {position: [43.07, 4.95, 2.92], yaw_deg: 91.3, width_m: 2.70, height_m: 2.70}
  - {position: [34.73, 29.99, 4.54], yaw_deg: 137.6, width_m: 3.10, height_m: 3.10}
  - {position: [7.50, 37.14, 4.12], yaw_deg: -163.6, width_m: 3.20, height_m: 3.20}
  - {position: [-12.31, 16.56, 2.92], yaw_deg: -146.7, width_m: 3.00, height_m: 3.00}
  - {position: [-34.76, 7.69, 4.54], yaw_deg: -127.0, width_m: 3.30, height_m: 3.30}
  - {position: [-37.76, -20.69, 4.12], yaw_deg: -56.8, width_m: 2.70, height_m: 2.70}
  - {position: [-11.19, -28.72, 2.92], yaw_deg: -22.1, width_m: 3.20, height_m: 3.20}
  - {position: [14.29, -41.55, 4.54], yaw_deg: 8.3, width_m: 2.70, height_m: 2.70}
  - {position: [34.93, -22.66, 4.12], yaw_deg: 58.0, width_m: 2.80, height_m: 2.80}
cones:
  - {position: [38.30, 10.38]}
  - {position: [44.51, 25.67]}
  - {position: [30.33, 27.02]}
  - {position: [24.68, 42.60]}
  - {position: [10.45, 32.82]}
  - {position: [-4.80, 33.73]}
  - {position: [-2.63, 20.47]}
  - {position: [-16.35, 21.23]}
  - {position: [-21.18, 7.21]}
  - {position: [-36.26, 13.57]}
  - {position: [-31.87, -1.24]}
  - {position: [-45.74, -14.12]}
  - {position: [-32.41, -17.72]}
  - {position: [-23.65, -30.86]}
  - {position: [-9.93, -23.86]}
  - {position: [-6.02, -38.82]}
  - {position: [11.01, -34.92]}
  - {position: [20.87, -44.46]}
  - {position: [25.84, -28.02]}
  - {position: [41.35, -24.68]}
  - {position: [34.18, -7.59]}
