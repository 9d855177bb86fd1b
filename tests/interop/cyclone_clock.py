"""A Cyclone DDS peer that owns the clock: publishes rosgraph_msgs/Clock on
rt/clock (simulated time 4242.5 s) and prints the stamp of the
oil_msgs/ControlModel our node publishes on rt/control_model.

Usage: cyclone_clock.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import Clock, ControlModel, Time


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    clock_w = DataWriter(dp, Topic(dp, "rt/clock", Clock), qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
    latched = Qos(Policy.Reliability.Reliable(0), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
    model_r = DataReader(dp, Topic(dp, "rt/control_model", ControlModel), qos=latched)
    got = []
    end = time.time() + float(seconds)
    while time.time() < end and not got:
        clock_w.write(Clock(Time(4242, 500_000_000)))
        got.extend(m for m in model_r.take(N=5) if isinstance(m, ControlModel))
        time.sleep(0.02)
    out = {"models": len(got)}
    if got:
        m = got[0]
        out.update({"stamp": m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, "version": m.version, "vehicle": m.vehicle, "bytes": len(m.data), "format": m.format})
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
