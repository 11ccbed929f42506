"""`scbw replay FILE [--rate R] [--topics ...]`: republish a recording on its topics with its
timing (R times faster), each message's bytes exactly as recorded, with progress shown."""
from __future__ import annotations

import gc
import sys
import time

from .reading import RecordingError, channel_types, read_messages
from .recorder_node import msg_class

PROGRESS_EVERY_S = 2.0
# How long before each message's time the replay stops sleeping and polls the clock instead:
# it absorbs the usual oversleep (~0.1-0.5 ms). Longer polling does not buy punctuality on a
# 2-core machine: measured on this project's VM over ~20 replays each, polling the last 25 ms
# (one core busy) made the subscriber's timing worse (max 10.3 ms vs 2.5 ms), as the poller
# competes with the middleware's threads; so does raising its priority (nice -10, SCHED_FIFO).
SPIN_BEFORE_DUE_S = 0.002
SLEEP_CHUNK_S = 0.01           # longest single sleep while waiting: keeps progress and Ctrl-C timely


def _fields(definition: str | None) -> list[str] | None:
    """A message definition's fields and constants, without comments or blank lines: what decides
    the bytes (a comment edited since the recording does not)."""
    if definition is None:
        return None
    lines = (line.split("#", 1)[0].split() for line in definition.splitlines())
    return [" ".join(words) for words in lines if words]


def _definition_now(msg_definition, type_name: str) -> list[str] | None:
    try:
        return _fields(msg_definition(type_name))
    except Exception:                # a type this installation does not have
        return None


def replay(path, rate: float = 1.0, topics=None, progress: bool = True, wait_for_subscribers: bool = False,
           discovery_s: float = 2.0, wait_limit_s: float = 20.0) -> int:
    """Publish every message at its recorded time / rate. Waits discovery_s for subscribers to
    find the publishers; with wait_for_subscribers, until every topic has one (at most wait_limit_s).
    Sleeps until SPIN_BEFORE_DUE_S before each message is due, then polls the clock."""
    import rclpy
    from scbw_core.node_common import qos_for

    messages, truncated, _ = read_messages(path, topics=topics)
    if not messages:
        raise RecordingError(f"{path}: no messages" + (f" on {', '.join(topics)}" if topics else ""))
    if truncated:
        print(f"scbw replay: {path} is cut short or damaged; replaying the {len(messages)} messages it holds",
              file=sys.stderr)
    from scbw_core.recording import msg_definition
    recorded = channel_types(path)
    types = {t: name for t, (name, _) in recorded.items()}
    # a topic recorded with another definition of its type (an older scbw_msgs) would be sent as bytes
    # today's subscribers decode wrongly: leave it out, and say so
    changed = sorted(t for t, (name, text) in recorded.items() if _definition_now(msg_definition, name) != _fields(text))
    if changed:
        print(f"scbw replay: not replaying {', '.join(changed)}: recorded with another definition of "
              f"{', '.join(sorted({types[t] for t in changed}))} than this scbw_msgs", file=sys.stderr)
        messages = [m for m in messages if m[0] not in changed]
        if not messages:
            raise RecordingError(f"{path}: no messages left to replay")
    missing = sorted({t for t, _, _ in messages} - set(types))
    if missing:
        raise RecordingError(f"{path}: no channel information for {', '.join(missing)} (a truncated file)")
    messages.sort(key=lambda m: m[1])
    rclpy.init()
    node = rclpy.create_node("scbw_replay")
    try:
        pubs = {t: node.create_publisher(msg_class(types[t]), t, qos_for(t))          # as the graph publishes them
                for t in sorted({t for t, _, _ in messages})}
        t_wait = time.monotonic()
        while True:                                                  # let subscribers discover us
            rclpy.spin_once(node, timeout_sec=0.05)
            waited = time.monotonic() - t_wait
            if wait_for_subscribers:
                if all(p.get_subscription_count() > 0 for p in pubs.values()) or waited > wait_limit_s:
                    break
            elif waited > discovery_s:
                break
        gc.freeze()      # the loaded recording stays out of the collector's passes: no pauses while timed
        t0_log = messages[0][1]
        t0 = time.monotonic()
        last_report = t0
        for i, (topic, log_time, data) in enumerate(messages):
            due = t0 + (log_time - t0_log) * 1e-9 / rate
            while True:                                   # sleep, then poll the last moments
                now = time.monotonic()
                if now >= due:
                    break
                if due - now > SPIN_BEFORE_DUE_S:
                    time.sleep(min(due - now - SPIN_BEFORE_DUE_S, SLEEP_CHUNK_S))
            pubs[topic].publish(data)
            if progress and now - last_report >= PROGRESS_EVERY_S:
                last_report = now
                print(f"  replay: t = {(log_time - t0_log) * 1e-9:7.2f} s of {(messages[-1][1] - t0_log) * 1e-9:.2f} s, "
                      f"{i + 1}/{len(messages)} messages", file=sys.stderr, flush=True)
        sent_s = time.monotonic() - t0
        for _ in range(20):                  # let the middleware deliver the last messages before we leave
            rclpy.spin_once(node, timeout_sec=0.05)
        if progress:
            print(f"  replay: done, {len(messages)} messages in {sent_s:.2f} s "
                  f"(the recording's {(messages[-1][1] - t0_log) * 1e-9 / rate:.2f} s at rate {rate:g})", file=sys.stderr)
        return 0
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
