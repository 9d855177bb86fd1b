"""A Cyclone DDS peer standing in for a real vehicle: publishes
nav_msgs/Odometry and nav_msgs/Path on its own topics (rt/real/odom,
rt/real/path) — our teacher node is remapped onto them — and collects the
oil_msgs/CarControl commands that come back on rt/teacher_1/cmd.

Usage: cyclone_drive.py DOMAIN FRAMES  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import (
    CarControl, Header, Odometry, Path, Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Time, Twist,
    TwistWithCovariance, Vector3,
)


def main(domain, frames):
    dp = DomainParticipant(int(domain))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    odom_w = DataWriter(dp, Topic(dp, "rt/real/odom", Odometry), qos=reliable)
    path_w = DataWriter(dp, Topic(dp, "rt/real/path", Path), qos=reliable)
    cmd_r = DataReader(dp, Topic(dp, "rt/teacher_1/cmd", CarControl), qos=reliable)
    identity = Quaternion(0.0, 0.0, 0.0, 1.0)
    commands = []
    time.sleep(1.5)  # discovery
    for k in range(1, int(frames) + 1):
        stamp = Time(k, 0)
        odom = Odometry(
            Header(stamp, "odom"), "base_link",
            PoseWithCovariance(Pose(Point(0.0, 0.0, 0.0), identity), [0.0] * 36),
            TwistWithCovariance(Twist(Vector3(8.0, 0.0, 0.0), Vector3(0.0, 0.0, 0.0)), [0.0] * 36),
        )
        # The lane bends left: waypoints drift to positive y.
        poses = [PoseStamped(Header(stamp, "base_link"), Pose(Point(4.0 * (i + 1), 0.3 * (i + 1) ** 1.5, 0.0), identity)) for i in range(5)]
        path_w.write(Path(Header(stamp, "base_link"), poses))
        odom_w.write(odom)
        deadline = time.time() + 2.0
        while time.time() < deadline and not any(c.header.stamp.sec == k for c in commands):
            commands.extend(c for c in cmd_r.take(N=10) if isinstance(c, CarControl))
            time.sleep(0.005)
    print(json.dumps({
        "commands": len(commands),
        "stamps": sorted({c.header.stamp.sec for c in commands}),
        "steering": [c.steering for c in commands],
        "throttle": [c.throttle for c in commands],
    }))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
