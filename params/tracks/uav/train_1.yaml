# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_1
seed: 301
gates:
  - {position: [38.38, -8.06, 5.18], yaw_deg: 82.3, width_m: 2.90, height_m: 2.90}
  - {position: [44.21, 16.80, 3.90], yaw_deg: 84.0, width_m: 2.90, height_m: 2.90}
  - {position: [43.56, 41.20, 3.37], yaw_deg: 129.6, width_m: 2.80, height_m: 2.80}
  - {position: [19.24, 47.73, 4.52], yaw_deg: 173.2, width_m: 3.20, height_m: 3.20}
  - {position: [-6.33, 47.19, 5.33], yaw_deg: -167.3, width_m: 3.00, height_m: 3.00}
  - {position: [-28.42, 37.23, 4.37], yaw_deg: -122.0, width_m: 2.80, height_m: 2.80}
  - {position: [-27.04, 12.04, 3.34], yaw_deg: -107.2, width_m: 3.20, height_m: 3.20}
  - {position: [-42.21, -8.45, 4.04], yaw_deg: -116.3, width_m: 3.30, height_m: 3.30}
  - {position: [-48.35, -30.99, 5.25], yaw_deg: -70.8, width_m: 3.30, height_m: 3.30}
  - {position: [-27.99, -46.10, 4.83], yaw_deg: -27.5, width_m: 3.00, height_m: 3.00}
  - {position: [-3.83, -54.24, 3.53], yaw_deg: -6.6, width_m: 3.10, height_m: 3.10}
  - {position: [21.13, -51.81, 3.63], yaw_deg: 27.1, width_m: 3.20, height_m: 3.20}
  - {position: [37.82, -32.78, 4.96], yaw_deg: 69.4, width_m: 3.30, height_m: 3.30}
cones:
  - {position: [34.90, -1.00]}
  - {position: [47.75, 8.97]}
  - {position: [39.26, 22.91]}
  - {position: [52.28, 32.26]}
  - {position: [39.07, 39.40]}
  - {position: [29.79, 53.53]}
  - {position: [15.60, 43.28]}
  - {position: [2.48, 53.38]}
  - {position: [-7.75, 40.25]}
  - {position: [-22.63, 48.00]}
  - {position: [-22.85, 33.20]}
  - {position: [-31.29, 18.23]}
  - {position: [-26.07, 2.65]}
  - {position: [-42.98, -2.15]}
  - {position: [-40.98, -16.66]}
  - {position: [-52.50, -22.77]}
  - {position: [-42.91, -30.49]}
  - {position: [-40.45, -45.35]}
  - {position: [-23.49, -42.29]}
  - {position: [-15.94, -57.17]}
  - {position: [-4.21, -47.51]}
  - {position: [4.28, -58.88]}
  - {position: [13.02, -49.61]}
  - {position: [26.49, -55.43]}
  - {position: [26.64, -39.95]}
  - {position: [41.76, -33.85]}
  - {position: [32.41, -18.55]}
  - {position: [43.17, -9.05]}
