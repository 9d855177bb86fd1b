# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_4
seed: 304
gates:
  - {position: [18.84, -1.52, 4.14], yaw_deg: 69.2, width_m: 2.70, height_m: 2.70}
  - {position: [30.33, 24.42, 3.05], yaw_deg: 95.4, width_m: 2.90, height_m: 2.90}
  - {position: [16.25, 44.44, 3.67], yaw_deg: 151.3, width_m: 2.60, height_m: 2.60}
  - {position: [-11.79, 46.45, 5.15], yaw_deg: -162.2, width_m: 3.00, height_m: 3.00}
  - {position: [-31.01, 30.30, 5.43], yaw_deg: -108.7, width_m: 2.70, height_m: 2.70}
  - {position: [-25.32, 2.52, 4.14], yaw_deg: -97.1, width_m: 3.00, height_m: 3.00}
  - {position: [-36.70, -23.04, 3.05], yaw_deg: -100.3, width_m: 2.90, height_m: 2.90}
  - {position: [-35.06, -46.04, 3.67], yaw_deg: -44.3, width_m: 3.30, height_m: 3.30}
  - {position: [-7.47, -49.43, 5.15], yaw_deg: 20.6, width_m: 3.00, height_m: 3.00}
  - {position: [10.92, -28.33, 5.43], yaw_deg: 61.2, width_m: 3.10, height_m: 3.10}
cones:
  - {position: [17.71, 5.96]}
  - {position: [32.97, 13.86]}
  - {position: [22.70, 27.19]}
  - {position: [27.93, 42.50]}
  - {position: [10.77, 39.57]}
  - {position: [2.20, 53.88]}
  - {position: [-7.92, 42.26]}
  - {position: [-25.37, 46.83]}
  - {position: [-24.42, 29.92]}
  - {position: [-36.36, 19.16]}
  - {position: [-21.09, 9.85]}
  - {position: [-31.37, 1.24]}
  - {position: [-25.68, -13.47]}
  - {position: [-41.33, -19.37]}
  - {position: [-31.50, -32.38]}
  - {position: [-41.59, -48.06]}
  - {position: [-23.64, -44.04]}
  - {position: [-9.20, -54.63]}
  - {position: [-5.02, -41.26]}
  - {position: [12.40, -39.32]}
  - {position: [7.90, -21.87]}
  - {position: [20.27, -11.32]}
