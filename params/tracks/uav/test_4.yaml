# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_test_4
seed: 404
gates:
  - {position: [40.08, -5.43, 4.10], yaw_deg: 84.2, width_m: 3.30, height_m: 3.30}
  - {position: [33.29, 22.39, 2.94], yaw_deg: 142.1, width_m: 2.90, height_m: 2.90}
  - {position: [4.79, 24.22, 4.79], yaw_deg: 165.7, width_m: 3.10, height_m: 3.10}
  - {position: [-21.11, 35.93, 4.80], yaw_deg: 175.5, width_m: 3.10, height_m: 3.10}
  - {position: [-48.98, 28.08, 2.94], yaw_deg: -140.1, width_m: 2.60, height_m: 2.60}
  - {position: [-61.19, 2.47, 4.08], yaw_deg: -94.2, width_m: 2.60, height_m: 2.60}
  - {position: [-52.74, -24.21, 5.24], yaw_deg: -52.6, width_m: 2.60, height_m: 2.60}
  - {position: [-28.01, -39.62, 3.39], yaw_deg: -12.9, width_m: 3.10, height_m: 3.10}
  - {position: [-0.82, -36.96, 3.37], yaw_deg: 9.0, width_m: 2.80, height_m: 2.80}
  - {position: [27.67, -30.63, 5.23], yaw_deg: 38.1, width_m: 3.30, height_m: 3.30}
cones:
  - {position: [36.27, 0.48]}
  - {position: [44.83, 11.39]}
  - {position: [31.14, 16.83]}
  - {position: [26.68, 28.82]}
  - {position: [13.53, 18.78]}
  - {position: [1.08, 30.85]}
  - {position: [-15.38, 29.46]}
  - {position: [-23.65, 42.60]}
  - {position: [-35.48, 29.43]}
  - {position: [-48.28, 34.16]}
  - {position: [-47.53, 19.94]}
  - {position: [-64.54, 13.75]}
  - {position: [-55.55, -1.55]}
  - {position: [-64.05, -12.83]}
  - {position: [-49.01, -19.17]}
  - {position: [-46.46, -35.87]}
  - {position: [-32.82, -31.93]}
  - {position: [-22.87, -45.16]}
  - {position: [-10.87, -32.24]}
  - {position: [0.18, -41.45]}
  - {position: [10.48, -30.89]}
  - {position: [25.37, -39.71]}
  - {position: [29.26, -21.52]}
  - {position: [42.85, -17.70]}
