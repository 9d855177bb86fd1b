#!/usr/bin/env bash
# Rebuilds the reference bags in bags/ with the project's own commands:
# the lockstep graph (simulator + five teachers, teacher 1 driving) recorded
# by `oil launch --record`. OIL=path/to/oil picks the binary.
set -euo pipefail
cd "$(dirname "$0")/.."
oil=${OIL:-target/release/oil}
# One full lap of car_test_1 (no camera): odometry, waypoints, all six command topics, /clock, /track.
"$oil" launch --vehicle car --driver teacher:1 --steps 4200 --domain 90 --record bags/car_teacher1.mcap
# Two laps of uav_test_1 (the protocol's run).
"$oil" launch --vehicle uav --driver teacher:1 --steps 7300 --domain 91 --record bags/uav_teacher1.mcap
# Two seconds in real time with the camera (rgb8 320x180 and camera_info).
"$oil" launch --vehicle car --driver teacher:1 --steps 120 --mode realtime --camera --domain 92 --record bags/car_camera.mcap
"$oil" bag info bags/car_teacher1.mcap
