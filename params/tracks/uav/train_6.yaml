# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_6
seed: 306
gates:
  - {position: [33.88, 3.17, 2.76], yaw_deg: 103.4, width_m: 2.80, height_m: 2.80}
  - {position: [22.35, 25.92, 4.74], yaw_deg: 144.8, width_m: 3.30, height_m: 3.30}
  - {position: [-3.31, 29.87, 5.44], yaw_deg: -176.2, width_m: 3.30, height_m: 3.30}
  - {position: [-26.66, 23.14, 3.70], yaw_deg: -139.9, width_m: 3.20, height_m: 3.20}
  - {position: [-37.89, -0.34, 2.40], yaw_deg: -100.4, width_m: 3.10, height_m: 3.10}
  - {position: [-35.67, -25.73, 3.69], yaw_deg: -57.3, width_m: 3.00, height_m: 3.00}
  - {position: [-15.93, -36.39, 5.44], yaw_deg: -4.3, width_m: 3.10, height_m: 3.10}
  - {position: [8.85, -28.46, 4.75], yaw_deg: 16.8, width_m: 2.80, height_m: 2.80}
  - {position: [33.74, -21.44, 2.77], yaw_deg: 52.8, width_m: 3.10, height_m: 3.10}
cones:
  - {position: [28.48, 7.75]}
  - {position: [34.60, 20.54]}
  - {position: [19.82, 22.25]}
  - {position: [14.50, 36.06]}
  - {position: [2.16, 25.62]}
  - {position: [-12.47, 34.53]}
  - {position: [-22.64, 21.08]}
  - {position: [-37.24, 15.45]}
  - {position: [-32.38, -1.48]}
  - {position: [-45.25, -12.80]}
  - {position: [-31.15, -19.66]}
  - {position: [-36.82, -33.76]}
  - {position: [-21.69, -29.52]}
  - {position: [-12.17, -41.26]}
  - {position: [-1.41, -26.75]}
  - {position: [12.06, -33.07]}
  - {position: [23.07, -21.06]}
  - {position: [40.29, -22.86]}
  - {position: [30.22, -10.85]}
  - {position: [39.76, -0.20]}
