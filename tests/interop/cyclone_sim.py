"""A Cyclone DDS peer calling the simulator's services as `ros2 service call`
does (rmw_fastrtps' mapping: the payload is the request alone) and reading
/sim/events and /sim/step: /sim/pause (std_srvs/srv/SetBool),
/sim/step_frames (oil_msgs/srv/StepFrames), /sim/reset
(oil_msgs/srv/ResetVehicle).

Usage: cyclone_sim.py DOMAIN CALLS_JSON
CALLS_JSON: a list of ["pause", BOOL], ["step", FRAMES], ["reset", {fields}],
["wait", SECONDS]. Prints {"results": [...], "events": [...]}; each result has
the reply's fields, "ms" (the round trip) and "steps" (the /sim/step messages
seen so far). (CYCLONEDDS_URI keeps it on loopback.)
"""
import json
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl.types import float32, float64, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclone_params import struct
from ros_idl import Header, Point, Pose, Quaternion, Time

SimEvent = struct("SimEvent", "oil_msgs::msg::dds_::SimEvent_",
                  [("header", Header), ("kind", str), ("reason", str), ("progress_m", float64), ("position", Point)])
SimStep = struct("SimStep", "oil_msgs::msg::dds_::SimStep_",
                 [("header", Header), ("progress_m", float32), ("error_m", float32), ("forward_speed", float32), ("terminal", bool), ("reason", str), ("rejected", bool)])
SERVICES = {
    "pause": ("sim/pause", "std_srvs::srv::dds_::SetBool", [("data", bool)], [("success", bool), ("message", str)]),
    "step": ("sim/step_frames", "oil_msgs::srv::dds_::StepFrames", [("frames", uint32)],
             [("success", bool), ("message", str), ("stepped", uint32), ("stamp", Time)]),
    "reset": ("sim/reset", "oil_msgs::srv::dds_::ResetVehicle",
              [("track", str), ("progress_m", float64), ("lateral_m", float64), ("heading_offset_rad", float64), ("at_pose", bool), ("pose", Pose)],
              [("success", bool), ("message", str), ("track", str), ("progress_m", float64), ("lap_length_m", float64)]),
}


def main(domain, calls):
    dp = DomainParticipant(int(domain))
    qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepLast(10))
    deep = Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepLast(1000))
    events = DataReader(dp, Topic(dp, "rt/sim/events", SimEvent), qos=deep)
    steps = DataReader(dp, Topic(dp, "rt/sim/step", SimStep), qos=deep)
    ends = {}
    for kind, (name, tn, req, resp) in SERVICES.items():
        Req = struct(f"{kind}Req", f"{tn}_Request_", req)
        Resp = struct(f"{kind}Resp", f"{tn}_Response_", resp)
        ends[kind] = (Req, Resp, DataWriter(dp, Topic(dp, f"rq/{name}Request", Req), qos=qos), DataReader(dp, Topic(dp, f"rr/{name}Reply", Resp), qos=qos))
    seen_events, seen_steps, results = [], [0], []

    def pump():
        seen_events.extend({"kind": e.kind, "reason": e.reason, "stamp": e.header.stamp.sec + e.header.stamp.nanosec * 1e-9}
                           for e in events.take(N=1000) if isinstance(e, SimEvent))
        seen_steps[0] += sum(1 for s in steps.take(N=1000) if isinstance(s, SimStep))

    def call(kind, timeout=60.0, **fields):
        Req, Resp, writer, reader = ends[kind]
        end = time.time() + timeout
        while time.time() < end:
            sent = time.time()
            writer.write(Req(**fields))
            # Until answered; a step request is answered when its frames are stepped (resent only before its reader matched).
            patience = timeout if kind == "step" and writer.get_matched_subscriptions() else 1.0
            while time.time() < min(end, sent + patience):
                pump()
                for r in reader.take(N=10):
                    if isinstance(r, Resp):
                        return r, (time.time() - sent) * 1e3
                time.sleep(0.002)
        raise SystemExit(f"no reply from {kind} in {timeout} s")

    for c in json.loads(calls):
        kind, arg = c[0], c[1]
        if kind == "wait":
            end = time.time() + float(arg)
            while time.time() < end:
                pump()
                time.sleep(0.01)
            results.append({"steps": seen_steps[0]})
            continue
        if kind == "pause":
            r, ms = call("pause", data=bool(arg))
        elif kind == "step":
            r, ms = call("step", frames=int(arg))
        else:
            pose = Pose(position=Point(**arg.get("position", {"x": 0.0, "y": 0.0, "z": 0.0})),
                        orientation=Quaternion(**arg.get("orientation", {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0})))
            r, ms = call("reset", track=arg.get("track", ""), progress_m=float(arg.get("progress_m", 0.0)), lateral_m=float(arg.get("lateral_m", 0.0)),
                         heading_offset_rad=float(arg.get("heading_offset_rad", 0.0)), at_pose=bool(arg.get("at_pose", False)), pose=pose)
        pump()
        out = {k: getattr(r, k) for k, _ in SERVICES[kind][3]}
        if "stamp" in out:
            out["stamp"] = out["stamp"].sec + out["stamp"].nanosec * 1e-9
        results.append({**out, "ms": ms, "steps": seen_steps[0]})
    print(json.dumps({"results": results, "events": seen_events}))


if __name__ == "__main__":
    main(*sys.argv[1:])
