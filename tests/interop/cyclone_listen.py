"""A Cyclone DDS peer (PyPI `cyclonedds`) standing in for any ROS 2 node:
subscribes to /odom, /waypoints and /camera/image_raw with the ROS 2 DDS type
names, collects samples for a while and prints what it saw as JSON.

Usage: cyclone_listen.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import Image, Odometry, Path


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(50))
    types = {"odom": Odometry, "waypoints": Path, "image": Image}
    readers = {
        "odom": DataReader(dp, Topic(dp, "rt/odom", Odometry), qos=qos),
        "waypoints": DataReader(dp, Topic(dp, "rt/waypoints", Path), qos=qos),
        "image": DataReader(dp, Topic(dp, "rt/camera/image_raw", Image), qos=qos),
    }
    seen = {k: [] for k in readers}
    end = time.time() + float(seconds)
    while time.time() < end:
        for k, r in readers.items():
            # Data samples only: a writer leaving sends invalid (state-only) samples.
            seen[k].extend(x for x in r.take(N=50) if isinstance(x, types[k]))
        time.sleep(0.01)
    out = {k: len(v) for k, v in seen.items()}
    if seen["odom"]:
        o = seen["odom"][-1]
        out["odom_last"] = {
            "frame_id": o.header.frame_id,
            "child_frame_id": o.child_frame_id,
            "stamp": o.header.stamp.sec + o.header.stamp.nanosec * 1e-9,
            "x": o.pose.pose.position.x,
            "y": o.pose.pose.position.y,
            "qw": o.pose.pose.orientation.w,
            "vx": o.twist.twist.linear.x,
            "covariance_len": len(o.pose.covariance),
        }
    if seen["waypoints"]:
        p = seen["waypoints"][-1]
        out["waypoints_last"] = {"frame_id": p.header.frame_id, "poses": len(p.poses), "x": [q.pose.position.x for q in p.poses]}
    if seen["image"]:
        i = seen["image"][-1]
        out["image_last"] = {"width": i.width, "height": i.height, "encoding": i.encoding, "step": i.step, "bytes": len(i.data), "mean": sum(i.data) / max(1, len(i.data))}
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
