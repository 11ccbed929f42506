"""MCAP recordings that follow rosbag2's conventions, so rosbag2, Foxglove and other ROS 2
tools read them: profile "ros2", schemas in "ros2msg" encoding (the root .msg text followed
by each dependency as a line of 80 '=' and 'MSG: pkg/Type'), messages in "cdr", each
channel's offered QoS in its "offered_qos_profiles" metadata, log_time = simulated time.

The graph's recorder node and the headless runner (`--out`) write through this one class;
both hand it the serialized bytes as they travel on the wire.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from mcap.writer import CompressionType, Writer

from .params import PROJECT_ROOT

MSG_DIRS = [PROJECT_ROOT / "ros2_ws" / "src" / "scbw_msgs" / "msg"]
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
              "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


def _msg_file(pkg: str, name: str) -> Path:
    if pkg == "scbw_msgs":
        for d in MSG_DIRS:
            if (d / f"{name}.msg").exists():
                return d / f"{name}.msg"
    for prefix in (Path(sys.prefix), *[Path(p) for p in sys.path if p.endswith("site-packages")]):
        p = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if p.exists():
            return p
    raise FileNotFoundError(f"no definition of {pkg}/msg/{name} found")


def _field_types(text: str, pkg: str) -> list[str]:
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or "=" in line:          # blank, comment or constant
            continue
        t = re.sub(r"\[.*\]$", "", line.split()[0])
        t = re.sub(r"<=\d+$", "", t)
        if t in PRIMITIVES:
            continue
        if t == "Header":
            t = "std_msgs/Header"
        out.append(t if "/" in t else f"{pkg}/{t}")
    return out


def msg_definition(type_name: str) -> str:
    """rosbag2's schema text for e.g. 'scbw_msgs/msg/BodyState'."""
    pkg, _, name = type_name.split("/")
    root = _msg_file(pkg, name).read_text()
    seen: list[str] = []
    stack = _field_types(root, pkg)
    texts = {}
    while stack:
        dep = stack.pop(0)
        dpkg, dname = dep.split("/")[0], dep.split("/")[-1]
        key = f"{dpkg}/{dname}"
        if key in texts:
            continue
        text = _msg_file(dpkg, dname).read_text()
        texts[key] = text
        seen.append(key)
        stack.extend(_field_types(text, dpkg))
    parts = [root.rstrip("\n")]
    for key in seen:
        parts.append(f"{SEPARATOR}\nMSG: {key}\n{texts[key].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


INFINITE = {"sec": 9223372036, "nsec": 854775807}


def qos_yaml(reliability: str = "reliable", durability: str = "volatile", history: str = "keep_all",
             depth: int = 0) -> str:
    """rosbag2's offered_qos_profiles string (rosbag2_storage/qos.cpp, version >= 9 strings)."""
    t = f"\n    sec: {INFINITE['sec']}\n    nsec: {INFINITE['nsec']}"
    return (f"- history: {history}\n  depth: {depth}\n  reliability: {reliability}\n  durability: {durability}\n"
            f"  deadline:{t}\n  lifespan:{t}\n  liveliness: automatic\n  liveliness_lease_duration:{t}\n"
            f"  avoid_ros_namespace_conventions: false\n")


class McapRecorder:
    """Writes one run. `channel(topic, type, qos)` once per topic, then `write(topic, bytes, t_ns)`."""

    def __init__(self, path: str | Path, library: str = "scbw"):
        self.path = Path(path)
        self._fh = open(self.path, "wb")
        self._writer = Writer(self._fh, compression=CompressionType.LZ4)   # fast: the recorder must keep up
        self._writer.start(profile="ros2", library=library)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def channel(self, topic: str, type_name: str, qos: str | None = None) -> None:
        if topic in self._channels:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=msg_definition(type_name).encode())
        self._channels[topic] = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": qos or qos_yaml()})
        self._sequence[topic] = 0
        self.counts[topic] = 0

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        self._writer.add_message(channel_id=self._channels[topic], log_time=int(log_time_ns), data=bytes(data),
                                 publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                                 sequence=self._sequence[topic])
        self._sequence[topic] += 1
        self.counts[topic] += 1

    def metadata(self, name: str, values: dict) -> None:
        """A metadata record of string values (e.g. the scenario, parameters, summary as JSON)."""
        self._writer.add_metadata(name, {k: v if isinstance(v, str) else json.dumps(v) for k, v in values.items()})

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.finish()
            self._fh.close()
