"""A Cyclone DDS peer (PyPI `cyclonedds`) reading /rosout as `ros2 topic echo
/rosout` would: rcl_interfaces/msg/Log with ROS 2's QoS for it (reliable,
transient local). Prints every record it saw as JSON lines' list.

Usage: cyclone_rosout.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import Log


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.TransientLocal, Policy.History.KeepLast(1000))
    reader = DataReader(dp, Topic(dp, "rt/rosout", Log), qos=qos)
    seen = []
    end = time.time() + float(seconds)
    while time.time() < end:
        seen.extend(x for x in reader.take(N=100) if isinstance(x, Log))
        time.sleep(0.01)
    print(json.dumps({"logs": [{"level": x.level, "name": x.name, "msg": x.msg, "file": x.file, "line": x.line, "stamp": x.stamp.sec + x.stamp.nanosec * 1e-9} for x in seen]}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
