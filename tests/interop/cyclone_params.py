"""A Cyclone DDS peer (PyPI `cyclonedds`) calling a node's ROS 2 parameter
services as `ros2 param` does: rcl_interfaces/srv/{List,Get,Describe,Set}
Parameters on rq/NODE/SERVICERequest and rr/NODE/SERVICEReply, reliable,
keep last 10. With `--mapping cyclone` each request and reply carries
rmw_cyclonedds' header first (client GUID as uint64, sequence number as
int64) and the reply must echo the request's; with `--mapping enhanced`
(rmw_fastrtps, ROS 2's default) the payload is the request alone.

Usage: cyclone_params.py DOMAIN NODE MAPPING CALLS_JSON
CALLS_JSON is a list of calls: ["list"], ["get", NAME...], ["describe", NAME...],
["set", NAME, VALUE] (VALUE a JSON bool, int, float or string). Prints one JSON
object: {"results": [...], "latency_ms": [...]}. (CYCLONEDDS_URI keeps it on loopback.)
"""
import json
import sys
import time
import types
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import int64, sequence, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from ros_idl import ListParametersResult, Parameter, ParameterDescriptor, ParameterValue, SetParametersResult

HEADER = [("client_guid", uint64), ("sequence", int64)]
SERVICES = {
    "list": ("list_parameters", "ListParameters", [("prefixes", sequence[str]), ("depth", uint64)], [("result", ListParametersResult)]),
    "get": ("get_parameters", "GetParameters", [("names", sequence[str])], [("values", sequence[ParameterValue])]),
    "describe": ("describe_parameters", "DescribeParameters", [("names", sequence[str])], [("descriptors", sequence[ParameterDescriptor])]),
    "set": ("set_parameters", "SetParameters", [("parameters", sequence[Parameter])], [("results", sequence[SetParametersResult])]),
}


def struct(name, typename, fields):
    def body(ns):
        ns["__annotations__"] = dict(fields)
    return dataclass(types.new_class(name, (IdlStruct,), {"typename": typename}, body))


def value_of(v):
    empty = dict(bool_value=False, integer_value=0, double_value=0.0, string_value="", byte_array_value=[],
                 bool_array_value=[], integer_array_value=[], double_array_value=[], string_array_value=[])
    if isinstance(v, bool):
        return ParameterValue(type=1, **{**empty, "bool_value": v})
    if isinstance(v, int):
        return ParameterValue(type=2, **{**empty, "integer_value": v})
    if isinstance(v, float):
        return ParameterValue(type=3, **{**empty, "double_value": v})
    return ParameterValue(type=4, **{**empty, "string_value": str(v)})


def plain(v):
    kinds = {1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value"}
    return {"type": v.type, "value": getattr(v, kinds[v.type]) if v.type in kinds else None}


class Service:
    def __init__(self, dp, node, kind, mapping):
        service, srv_type, req, resp = SERVICES[kind]
        head = HEADER if mapping == "cyclone" else []
        self.mapping = mapping
        self.Req = struct(f"{srv_type}Request", f"rcl_interfaces::srv::dds_::{srv_type}_Request_", head + req)
        self.Resp = struct(f"{srv_type}Response", f"rcl_interfaces::srv::dds_::{srv_type}_Response_", head + resp)
        qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepLast(10))
        base = node.strip("/")
        self.writer = DataWriter(dp, Topic(dp, f"rq/{base}/{service}Request", self.Req), qos=qos)
        self.reader = DataReader(dp, Topic(dp, f"rr/{base}/{service}Reply", self.Resp), qos=qos)
        self.sequence = 0

    def call(self, timeout=10.0, **fields):
        self.sequence += 1
        head = {"client_guid": 0x1122334455667788, "sequence": self.sequence} if self.mapping == "cyclone" else {}
        end = time.time() + timeout
        # The service's reader may not have matched yet: send again until answered.
        while time.time() < end:
            sent = time.time()
            self.writer.write(self.Req(**head, **fields))
            while time.time() < min(end, sent + 1.0):
                for r in self.reader.take(N=10):
                    if not isinstance(r, self.Resp):
                        continue
                    if self.mapping == "cyclone" and (r.client_guid, r.sequence) != (head["client_guid"], head["sequence"]):
                        raise SystemExit(f"reply header {r.client_guid:#x}/{r.sequence} does not echo the request's")
                    return r, (time.time() - sent) * 1e3
                time.sleep(0.002)
        raise SystemExit(f"no reply from {self.writer.topic.name} in {timeout} s")


def main(domain, node, mapping, calls):
    dp = DomainParticipant(int(domain))
    services = {k: Service(dp, node, k, mapping) for k in SERVICES}
    results, latency = [], []
    for call in json.loads(calls):
        kind, args = call[0], call[1:]
        if kind == "list":
            r, ms = services["list"].call(prefixes=[], depth=0)
            results.append({"names": list(r.result.names)})
        elif kind == "get":
            r, ms = services["get"].call(names=args)
            results.append({"values": [plain(v) for v in r.values]})
        elif kind == "describe":
            r, ms = services["describe"].call(names=args)
            results.append({"descriptors": [{"name": d.name, "type": d.type, "description": d.description, "read_only": d.read_only} for d in r.descriptors]})
        elif kind == "set":
            r, ms = services["set"].call(parameters=[Parameter(name=args[0], value=value_of(args[1]))])
            results.append({"results": [{"successful": x.successful, "reason": x.reason} for x in r.results]})
        else:
            raise SystemExit(f"unknown call {kind}")
        latency.append(ms)
    print(json.dumps({"results": results, "latency_ms": latency}))


if __name__ == "__main__":
    main(*sys.argv[1:])
