"""A Cyclone DDS peer that sends what does not decode: on rt/cmd, under
oil_msgs/CarControl's DDS type name, a sample that holds only a header (no
throttle, no steering), at 50 Hz for SECONDS. Prints how many it sent.

Usage: cyclone_malformed.py DOMAIN SECONDS  (CYCLONEDDS_URI keeps it on loopback)
"""
import json
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from ros_idl import Header, Time


@dataclass
class TruncatedCarControl(IdlStruct, typename="oil_msgs::msg::dds_::CarControl_"):
    header: Header


def main(domain, seconds):
    dp = DomainParticipant(int(domain))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    writer = DataWriter(dp, Topic(dp, "rt/cmd", TruncatedCarControl), qos=reliable)
    sent = 0
    end = time.time() + float(seconds)
    while time.time() < end:
        writer.write(TruncatedCarControl(Header(Time(sent, 0), "")))
        sent += 1
        time.sleep(0.02)
    print(json.dumps({"sent": sent}))


if __name__ == "__main__":
    main(*sys.argv[1:3])
