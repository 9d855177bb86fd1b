"""Decodes our CDR messages with two independent ROS 2 readers, using only
the definition texts we ship (no built-in message types), and compares every
field with the values we encoded. Every standard type (all but oil_msgs) in
our texts, dependencies included, must also have exactly the fields and
constants ROS 2 Humble defines (rosbags' built-in Humble store), so its CDR
is what a ROS 2 node sends and expects.

Usage: check_msgs.py DIR   (DIR/index.json lists {"type", "stem"}; each stem has
.cdr (CDR with encapsulation header), .msg (full definition text), .json (values)).
"""
import json
import math
import pathlib
import sys

from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import Stores, get_typestore, get_types_from_msg


def as_plain(value):
    """rosbags / mcap_ros2 objects -> plain Python values."""
    if hasattr(value, "tolist"):  # numpy arrays (rosbags)
        return value.tolist()
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, (list, tuple)):
        return [as_plain(v) for v in value]
    if hasattr(value, "__slots__") or hasattr(value, "__dict__") or hasattr(value, "__dataclass_fields__"):
        names = getattr(value, "__dataclass_fields__", None) or getattr(value, "__slots__", None) or vars(value)
        return {n: as_plain(getattr(value, n)) for n in names if not n.startswith("_") and n != "__msgtype__"}
    return value


def same(a, b, path):
    if isinstance(b, dict):
        assert isinstance(a, dict), f"{path}: {a!r} is not a message"
        for k, v in b.items():
            assert k in a, f"{path}.{k} missing (has {sorted(a)})"
            same(a[k], v, f"{path}.{k}")
    elif isinstance(b, list):
        assert len(a) == len(b), f"{path}: {len(a)} elements, expected {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(b, float) or isinstance(a, float):
        assert math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


HUMBLE = get_typestore(Stores.ROS2_HUMBLE)


def fields(defs):
    """A type's constants and fields, comparable across stores."""
    consts, fieldlist = defs
    return sorted((c[0], c[1], c[2]) for c in consts), [(n, repr(t)) for n, t in fieldlist]


def same_as_humble(text, name):
    ours = get_types_from_msg(text, name)
    checked = 0
    for typename, defs in ours.items():
        if typename.startswith("oil_msgs/"):
            continue
        assert typename in HUMBLE.fielddefs, f"{typename} is not a ROS 2 Humble type"
        want = HUMBLE.fielddefs[typename]
        assert fields(defs) == fields(want), f"{typename} differs from ROS 2 Humble:\n ours   {fields(defs)}\n humble {fields(want)}"
        checked += 1
    return checked


def main(folder):
    d = pathlib.Path(folder)
    index = json.loads((d / "index.json").read_text())
    for entry in index:
        name, stem = entry["type"], entry["stem"]
        raw = (d / f"{stem}.cdr").read_bytes()
        text = (d / f"{stem}.msg").read_text()
        want = json.loads((d / f"{stem}.json").read_text())
        # rosbags: register our definition text in an empty store, then decode.
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, name))
        got = as_plain(store.deserialize_cdr(raw, name))
        same(got, want, f"rosbags {name}")
        # mcap-ros2-support: the decoder MCAP readers build from a ros2msg schema.
        decoder = generate_dynamic(name, text)[name]
        got = as_plain(decoder(raw))
        same(got, want, f"mcap_ros2 {name}")
        same_as_humble(text, name)
        print(f"ok {name}")


if __name__ == "__main__":
    main(sys.argv[1])
