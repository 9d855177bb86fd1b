# OIL UAV track: gates in flying order (centre of the opening, metres), cones as scenery
vehicle: uav
name: uav_train_5
seed: 305
gates:
  - {position: [57.54, 6.49, 2.40], yaw_deg: 78.7, width_m: 2.60, height_m: 2.60}
  - {position: [52.22, 30.60, 3.81], yaw_deg: 114.1, width_m: 2.90, height_m: 2.90}
  - {position: [37.72, 50.81, 5.40], yaw_deg: 143.2, width_m: 2.70, height_m: 2.70}
  - {position: [14.50, 58.85, 5.97], yaw_deg: 175.2, width_m: 3.30, height_m: 3.30}
  - {position: [-10.16, 54.88, 5.09], yaw_deg: -162.0, width_m: 2.90, height_m: 2.90}
  - {position: [-32.29, 43.63, 3.43], yaw_deg: -134.6, width_m: 2.90, height_m: 2.90}
  - {position: [-42.82, 21.13, 2.23], yaw_deg: -119.3, width_m: 2.80, height_m: 2.80}
  - {position: [-56.93, 0.65, 2.40], yaw_deg: -111.2, width_m: 3.10, height_m: 3.10}
  - {position: [-59.56, -22.17, 3.81], yaw_deg: -74.0, width_m: 3.30, height_m: 3.30}
  - {position: [-43.89, -41.56, 5.40], yaw_deg: -36.1, width_m: 3.20, height_m: 3.20}
  - {position: [-21.39, -50.35, 5.97], yaw_deg: -1.2, width_m: 3.30, height_m: 3.30}
  - {position: [2.25, -42.37, 5.09], yaw_deg: 25.7, width_m: 3.00, height_m: 3.00}
  - {position: [23.25, -28.95, 3.43], yaw_deg: 35.9, width_m: 2.80, height_m: 2.80}
  - {position: [42.68, -13.15, 2.23], yaw_deg: 45.9, width_m: 2.80, height_m: 2.80}
cones:
  - {position: [51.77, 11.87]}
  - {position: [59.62, 28.41]}
  - {position: [45.70, 32.47]}
  - {position: [46.82, 49.73]}
  - {position: [30.78, 48.75]}
  - {position: [24.66, 63.98]}
  - {position: [12.42, 51.99]}
  - {position: [-1.24, 62.94]}
  - {position: [-10.47, 48.43]}
  - {position: [-27.13, 55.64]}
  - {position: [-28.58, 38.75]}
  - {position: [-42.93, 32.41]}
  - {position: [-38.46, 19.47]}
  - {position: [-53.00, 15.13]}
  - {position: [-51.51, 2.43]}
  - {position: [-63.59, -3.67]}
  - {position: [-54.68, -14.28]}
  - {position: [-62.27, -27.49]}
  - {position: [-49.03, -31.40]}
  - {position: [-45.54, -47.02]}
  - {position: [-28.34, -43.56]}
  - {position: [-14.72, -55.14]}
  - {position: [-9.32, -41.91]}
  - {position: [9.50, -46.40]}
  - {position: [10.74, -29.97]}
  - {position: [26.29, -34.10]}
  - {position: [28.12, -19.14]}
  - {position: [45.70, -18.92]}
  - {position: [46.32, -2.91]}
  - {position: [59.83, 0.71]}
