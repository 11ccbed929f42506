"""The recorder node: every message of the graph's topics, as serialized on the wire, into an
MCAP file that follows rosbag2's conventions (scbw_core.recording). log_time is the
message's header stamp, i.e. simulated time. The file is finalised when the run ends, when a
node fails or disappears, on Ctrl-C and on SIGTERM. Alone:

    python -m scbw_bringup.recorder_node --scenario normal_walking --out run.mcap [--ros-args ...]
"""
from __future__ import annotations

import importlib
import struct
import sys
import time

from scbw_core.node_common import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, Interrupted, PeerGone, ScbwNode, load_or_exit,
                                   RECORDER_DRAIN_S, node_arguments, run_node)
from scbw_core.recording import McapRecorder
from scbw_core.topics import TOPICS

from .graph_io import open_channels


def msg_class(type_name: str):
    pkg, sub, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)


def stamp_ns(data: bytes) -> int:
    """The header stamp (or /clock time) that starts every message of the graph: simulated ns."""
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nsec


class RecorderNode(ScbwNode):
    def __init__(self, params, out: str):
        super().__init__("scbw_recorder", ["scbw_body", "scbw_spinal", "scbw_supraspinal"])
        self.rec = McapRecorder(out, library="scbw recorder")
        open_channels(self.rec)
        self.rec.metadata("scbw", {"scenario": params.scenario_name, "description": params.description,
                                   "source_files": list(params.source_files), "params": params.as_dict()})
        for t in TOPICS:
            sub = self.create_subscription(msg_class(t.type), t.name, lambda data, topic=t.name: self._on(topic, data),
                                           raw=True)              # QoS: node_common.subscription_qos
            if t.windowed:                      # the stream topics must reach the file from the start
                self.ready_subs[sub] = 1

    def _on(self, topic: str, data: bytes) -> None:
        if self.rec.closed:
            return
        try:
            t = stamp_ns(data)
        except struct.error:
            self.get_logger().error(f"{topic}: message too short to carry a stamp; recorded at t = 0")
            t = 0
        self.rec.write(topic, data, t)

    def close(self) -> None:
        if not self.rec.closed:
            self.rec.close()
            print(f"scbw_recorder: recording finalised: {self.rec.path} ({sum(self.rec.counts.values())} messages)",
                  file=sys.stderr, flush=True)


def main(argv=None) -> int:
    args = node_arguments("scbw_recorder", argv,
                          extra=lambda ap: ap.add_argument("--out", required=True, help="MCAP file to write"))
    params = load_or_exit(args.scenario, "scbw_recorder")

    def drain(node, executor, seconds=RECORDER_DRAIN_S):
        """Keep recording a moment: what is in flight, and the other nodes' last statuses."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            executor.spin_once(timeout_sec=0.02)

    interrupted = Interrupted()

    def work(node, executor):
        code = EXIT_OK
        try:
            while node.final_status is None and not interrupted.set:
                executor.spin_once(timeout_sec=0.05)
                node.check_peers(executor)
            drain(node, executor)                   # the run has ended: what is still in flight
            if interrupted.set:
                node.status(node._RunStatus.FAILED, "interrupted")
                return EXIT_INTERRUPTED
            st = node.final_status
            code = EXIT_OK if st.state in (st.FINISHED, st.FELL) else EXIT_FAILED
        except PeerGone as exc:
            node.status(node._RunStatus.FAILED, f"stopped answering: {exc}")
            drain(node, executor)
            code = EXIT_FAILED
        finally:
            node.close()
        return code

    holder = {}

    def make():
        holder["node"] = RecorderNode(params, args.out)
        return holder["node"]

    try:
        return run_node(make, work, on_signal=interrupted)
    finally:
        if "node" in holder:                # Ctrl-C / SIGTERM: still a finalised file
            holder["node"].close()


if __name__ == "__main__":
    sys.exit(main())
