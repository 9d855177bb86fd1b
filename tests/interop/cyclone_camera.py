"""A Cyclone DDS peer standing in for a real camera: publishes
sensor_msgs/Image (rgb8, or the encoding given) on its own topic rt/real_cam/image — our perception
node is remapped onto it — and collects the nav_msgs/Path waypoints that come
back on rt/perception/waypoints.

Frame k (stamp k s) has data[i] = (31 i + 17 k) mod 251, so the Rust side can
compute the same image and the waypoints it must predict.

Usage: cyclone_camera.py DOMAIN FRAMES WIDTH HEIGHT [ENCODING]  (3 bytes a pixel; CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import Header, Image, Path, Time


def main(domain, frames, width, height, encoding="rgb8"):
    frames, width, height = int(frames), int(width), int(height)
    dp = DomainParticipant(int(domain))
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    image_w = DataWriter(dp, Topic(dp, "rt/real_cam/image", Image), qos=sensor)
    path_r = DataReader(dp, Topic(dp, "rt/perception/waypoints", Path), qos=reliable)
    got = {}
    time.sleep(1.5)  # discovery
    n = width * height * 3
    for k in range(1, frames + 1):
        data = [(31 * i + 17 * k) % 251 for i in range(n)]
        deadline = time.time() + 2.0
        sent = 0.0
        while time.time() < deadline and k not in got:
            if time.time() - sent > 0.3:  # best effort: send again until answered
                image_w.write(Image(Header(Time(k, 0), "camera"), height, width, encoding, 0, width * 3, data))
                sent = time.time()
            for p in path_r.take(N=10):
                if isinstance(p, Path):
                    got[p.header.stamp.sec] = [[q.pose.position.x, q.pose.position.y, q.pose.position.z] for q in p.poses]
            time.sleep(0.005)
    print(json.dumps({"frames": {str(k): v for k, v in sorted(got.items())}}))


if __name__ == "__main__":
    main(*sys.argv[1:])
