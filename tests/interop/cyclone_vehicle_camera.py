"""A Cyclone DDS peer standing in for a real car with a camera: publishes
sensor_msgs/Image (rgb8) on rt/real_cam/image and nav_msgs/Odometry on
rt/real_vehicle/odom, both stamped k s for frame k — our perception node and
control node are remapped onto them — and collects the oil_msgs/CarControl
commands that come back on rt/control/cmd.

Frame k: data[i] = (13 i + 29 k) mod 241; the car at (k, 0.5 k, 0) with yaw
0.05 k, driving 6 + 0.5 k m/s forward and turning at 0.02 k rad/s, so the
Rust side can rebuild both inputs and the command they must give.

Usage: cyclone_vehicle_camera.py DOMAIN FRAMES WIDTH HEIGHT  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import math
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import (
    CarControl, Header, Image, Odometry, Point, Pose, PoseWithCovariance, Quaternion, Time, Twist, TwistWithCovariance,
    Vector3,
)


def main(domain, frames, width, height):
    frames, width, height = int(frames), int(width), int(height)
    dp = DomainParticipant(int(domain))
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    image_w = DataWriter(dp, Topic(dp, "rt/real_cam/image", Image), qos=sensor)
    odom_w = DataWriter(dp, Topic(dp, "rt/real_vehicle/odom", Odometry), qos=reliable)
    cmd_r = DataReader(dp, Topic(dp, "rt/control/cmd", CarControl), qos=reliable)
    got = {}
    time.sleep(1.5)  # discovery
    n = width * height * 3
    for k in range(1, frames + 1):
        stamp = Time(k, 0)
        data = [(13 * i + 29 * k) % 241 for i in range(n)]
        yaw = 0.05 * k
        q = Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        odom = Odometry(
            Header(stamp, "odom"), "base_link",
            PoseWithCovariance(Pose(Point(float(k), 0.5 * k, 0.0), q), [0.0] * 36),
            TwistWithCovariance(Twist(Vector3(6.0 + 0.5 * k, 0.0, 0.0), Vector3(0.0, 0.0, 0.02 * k)), [0.0] * 36),
        )
        odom_w.write(odom)
        deadline = time.time() + 3.0
        sent = 0.0
        while time.time() < deadline and k not in got:
            if time.time() - sent > 0.3:  # the camera is best effort: send again until answered
                image_w.write(Image(Header(stamp, "camera"), height, width, "rgb8", 0, width * 3, data))
                sent = time.time()
            for c in cmd_r.take(N=10):
                if isinstance(c, CarControl):
                    got[c.header.stamp.sec] = [c.throttle, c.steering]
            time.sleep(0.005)
    print(json.dumps({"frames": {str(k): v for k, v in sorted(got.items())}}))


if __name__ == "__main__":
    main(*sys.argv[1:])
