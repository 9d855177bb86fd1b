"""Reads one of our bags with two independent ROS 2 bag readers and
compares every message with what we wrote.

- mcap + mcap-ros2-support: the indexed reader (summary, chunk indexes),
  decoding each message with the ros2msg schema embedded in the bag;
- rosbags: opens the .mcap alone (no metadata.yaml) and deserialises each
  message with a type store built only from the bag's own definitions;
  also reads the offered QoS of every topic.

Usage: check_bag.py BAG [EXPECTED.json]
EXPECTED lists {"topic", "type", "log_time", "value"} in file order; without
it only counts and decodability are checked. Prints `ok N` on success.
"""
import json
import pathlib
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from check_msgs import as_plain, same  # noqa: E402


def read_mcap(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2", f"profile {header.profile!r}"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, "no summary"
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg", f"schema encoding {schema.encoding!r}"
        meta = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert meta, "no rosbag2 metadata record"
        assert "serialized_metadata" in meta[0].metadata and meta[0].metadata.get("ROS_DISTRO"), meta[0].metadata
        out = []
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            out.append((channel.topic, schema.name, message.log_time, as_plain(decoded)))
        assert summary.statistics.message_count == len(out), (summary.statistics.message_count, len(out))
        return out


def read_rosbags(path):
    out = []
    with Reader(path) as reader:
        store = get_typestore(Stores.EMPTY)
        types = {}
        for conn in reader.connections:
            types.update(get_types_from_msg(conn.msgdef.data, conn.msgtype))
            qos = conn.ext.offered_qos_profiles
            assert qos and qos[0].reliability is not None, f"{conn.topic}: no QoS"
        store.register(types)
        for conn, timestamp, raw in reader.messages():
            out.append((conn.topic, conn.msgtype, timestamp, as_plain(store.deserialize_cdr(raw, conn.msgtype))))
    return out


def main(bag, expected_path=None):
    a = read_mcap(bag)
    b = read_rosbags(bag)
    assert len(a) == len(b), f"mcap {len(a)} messages, rosbags {len(b)}"
    for (t1, ty1, l1, v1), (t2, ty2, l2, v2) in zip(a, b):
        assert (t1, ty1, l1) == (t2, ty2, l2), ((t1, ty1, l1), (t2, ty2, l2))
    if expected_path:
        want = json.loads(pathlib.Path(expected_path).read_text())
        assert len(want) == len(a), f"expected {len(want)} messages, the bag has {len(a)}"
        for i, (w, (topic, ty, log, v1), (_, _, _, v2)) in enumerate(zip(want, a, b)):
            assert (w["topic"], w["type"], w["log_time"]) == (topic, ty, log), (i, w["topic"], topic, log)
            same(v1, w["value"], f"mcap_ros2 #{i} {topic}")
            same(v2, w["value"], f"rosbags #{i} {topic}")
    print(f"ok {len(a)}")


if __name__ == "__main__":
    main(*sys.argv[1:])
