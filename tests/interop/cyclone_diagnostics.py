"""A Cyclone DDS peer (PyPI `cyclonedds`) reading /diagnostics as
`rqt_robot_monitor` would: diagnostic_msgs/msg/DiagnosticArray, reliable,
volatile. Prints every status it saw, with the time it arrived, as JSON.

Usage: cyclone_diagnostics.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import DiagnosticArray


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepLast(100))
    reader = DataReader(dp, Topic(dp, "rt/diagnostics", DiagnosticArray), qos=qos)
    seen = []
    start = time.time()
    end = start + float(seconds)
    while time.time() < end:
        for a in reader.take(N=100):
            if not isinstance(a, DiagnosticArray):
                continue
            for s in a.status:
                seen.append({
                    "at": time.time() - start,
                    "level": s.level,
                    "name": s.name,
                    "message": s.message,
                    "hardware_id": s.hardware_id,
                    "values": {kv.key: kv.value for kv in s.values},
                })
        time.sleep(0.01)
    print(json.dumps({"statuses": seen}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
