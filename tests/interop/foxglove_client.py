"""A Foxglove WebSocket client (PyPI `websockets`) as the Foxglove app is
one: offers subprotocol foxglove.sdk.v1, reads serverInfo and the advertised
channels, subscribes to TOPICS and decodes each message's CDR with the
channel's own ros2msg schema (mcap-ros2-support's decoder, what Foxglove's
readers use), until COUNT messages of each came or TIMEOUT seconds passed.

Usage: foxglove_client.py URL COUNT TIMEOUT TOPIC...
Prints {"subprotocol", "server", "channels": [...], "got": {topic: [summary...]}}.
"""
import asyncio
import json
import struct
import sys
import time

import websockets
from mcap_ros2._dynamic import generate_dynamic


def summary(decoded):
    if hasattr(decoded, "encoding") and hasattr(decoded, "width"):
        return {"frame_id": decoded.header.frame_id, "width": decoded.width, "height": decoded.height,
                "encoding": decoded.encoding, "bytes": len(decoded.data)}
    if hasattr(decoded, "child_frame_id"):
        p = decoded.pose.pose.position
        return {"frame_id": decoded.header.frame_id, "child_frame_id": decoded.child_frame_id, "x": p.x, "y": p.y,
                "stamp": decoded.header.stamp.sec + decoded.header.stamp.nanosec * 1e-9}
    return {"type": type(decoded).__name__}


async def main(url, count, timeout, topics):
    end = time.time() + timeout
    while True:
        try:
            ws = await websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None)
            break
        except OSError:
            if time.time() > end:
                raise
            await asyncio.sleep(0.2)
    channels, subscriptions, decoders, server = {}, {}, {}, None
    got = {t: [] for t in topics}
    async with ws:
        while time.time() < end and any(len(v) < count for v in got.values()):
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=max(0.05, end - time.time()))
            except asyncio.TimeoutError:
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                if m.get("op") == "serverInfo":
                    server = m.get("name")
                elif m.get("op") == "advertise":
                    for c in m["channels"]:
                        channels[c["id"]] = c
                        if c["topic"] in topics and c["id"] not in subscriptions.values():
                            sid = len(subscriptions) + 1
                            subscriptions[sid] = c["id"]
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sid, "channelId": c["id"]}]}))
            elif msg and msg[0] == 1:  # MessageData: opcode, subscription id, log time, CDR
                sid, _log_time = struct.unpack_from("<IQ", msg, 1)
                c = channels[subscriptions[sid]]
                if c["id"] not in decoders:
                    decoders[c["id"]] = generate_dynamic(c["schemaName"], c["schema"])[c["schemaName"]]
                got[c["topic"]].append(summary(decoders[c["id"]](msg[13:])))
        subprotocol = ws.subprotocol
    print(json.dumps({
        "subprotocol": subprotocol,
        "server": server,
        "channels": [{k: c.get(k) for k in ("topic", "encoding", "schemaName", "schemaEncoding")} for c in channels.values()],
        "got": {t: v[:count] for t, v in got.items()},
    }))


if __name__ == "__main__":
    asyncio.run(main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]))
