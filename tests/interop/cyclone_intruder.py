"""A Cyclone DDS peer without DDS Security trying a graph: subscribes to
sensor_msgs/Image on rt/camera/image_raw and nav_msgs/Odometry on rt/odom,
and publishes oil_msgs/CarControl full throttle on rt/cmd at 50 Hz, for
SECONDS. Prints what it received. Against an open simulator it sees frames
and drives; against a secured one it must see nothing and move nothing.

Usage: cyclone_intruder.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import CarControl, Header, Image, Odometry, Time


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    images = DataReader(dp, Topic(dp, "rt/camera/image_raw", Image), qos=sensor)
    odoms = DataReader(dp, Topic(dp, "rt/odom", Odometry), qos=reliable)
    cmd_w = DataWriter(dp, Topic(dp, "rt/cmd", CarControl), qos=reliable)
    seen = {"images": 0, "odometry": 0, "commands_sent": 0}
    stamp = Time(0, 0)
    end = time.time() + float(seconds)
    while time.time() < end:
        for i in images.take(N=10):
            if isinstance(i, Image):
                seen["images"] += 1
        for o in odoms.take(N=50):
            if isinstance(o, Odometry):
                seen["odometry"] += 1
                stamp = o.header.stamp
        # Answer the newest frame seen (or none): full throttle, hard left.
        cmd_w.write(CarControl(Header(stamp, "base_link"), 1.0, 1.0))
        seen["commands_sent"] += 1
        time.sleep(0.02)
    print(json.dumps(seen))


if __name__ == "__main__":
    main(*sys.argv[1:])
