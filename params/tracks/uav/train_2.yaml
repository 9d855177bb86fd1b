# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_2
seed: 302
gates:
  - {position: [40.17, 5.36, 5.47], yaw_deg: 86.0, width_m: 3.30, height_m: 3.30}
  - {position: [33.64, 30.22, 4.09], yaw_deg: 130.6, width_m: 2.60, height_m: 2.60}
  - {position: [11.41, 39.81, 3.85], yaw_deg: -178.9, width_m: 2.80, height_m: 2.80}
  - {position: [-11.16, 29.51, 5.47], yaw_deg: -145.0, width_m: 3.40, height_m: 3.40}
  - {position: [-29.19, 11.28, 4.09], yaw_deg: -123.9, width_m: 3.00, height_m: 3.00}
  - {position: [-37.90, -9.22, 3.85], yaw_deg: -76.7, width_m: 3.10, height_m: 3.10}
  - {position: [-17.45, -25.09, 5.47], yaw_deg: -24.6, width_m: 2.80, height_m: 2.80}
  - {position: [7.41, -30.00, 4.09], yaw_deg: 8.6, width_m: 2.90, height_m: 2.90}
  - {position: [29.82, -18.08, 3.85], yaw_deg: 46.8, width_m: 2.90, height_m: 2.90}
cones:
  - {position: [33.48, 10.89]}
  - {position: [42.24, 24.47]}
  - {position: [26.12, 29.59]}
  - {position: [21.73, 42.85]}
  - {position: [8.60, 34.57]}
  - {position: [-8.40, 39.48]}
  - {position: [-11.82, 22.18]}
  - {position: [-27.29, 21.62]}
  - {position: [-26.43, 3.27]}
  - {position: [-44.01, -3.97]}
  - {position: [-29.31, -12.05]}
  - {position: [-26.47, -27.90]}
  - {position: [-10.96, -22.75]}
  - {position: [-3.92, -34.24]}
  - {position: [6.44, -24.93]}
  - {position: [18.74, -31.50]}
  - {position: [24.76, -14.77]}
  - {position: [40.70, -12.85]}
  - {position: [34.57, 0.06]}
