"""What every node shares (scbw_core.node_common): the watch on its peers, and the QoS table
that the nodes, replay and the recordings' metadata agree on."""
from __future__ import annotations

import os
import random
import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("scbw_msgs.msg")

from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy  # noqa: E402

from scbw_core import node_common as NC  # noqa: E402
from scbw_core.topics import TOPICS  # noqa: E402


@pytest.fixture()
def ros():
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(20, 99))
    rclpy.init()
    yield
    rclpy.shutdown()
    if old is None:
        os.environ.pop("ROS_DOMAIN_ID", None)
    else:
        os.environ["ROS_DOMAIN_ID"] = old


def spin_in_thread(node):
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.02)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    return stop, thread


def watcher_and_peer(name):
    """A watcher node (spun by the test) that has heard the heartbeat of a peer `name` (spun in
    a thread until `stop` is set)."""
    watcher = NC.ScbwNode("test_watcher", [name])
    peer = NC.ScbwNode(name, [])
    stop, thread = spin_in_thread(peer)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(watcher)
    t0 = time.monotonic()
    while name not in watcher.last_seen and time.monotonic() - t0 < 20.0:
        executor.spin_once(timeout_sec=0.05)
    assert name in watcher.last_seen, f"{name}'s heartbeats never arrived"
    return watcher, peer, executor, stop, thread


def test_a_node_held_up_past_the_timeout_takes_the_waiting_beats_before_it_declares_a_peer_gone(ros):
    watcher, beater, executor, stop, thread = watcher_and_peer("test_beater")
    try:
        time.sleep(NC.PEER_TIMEOUT_S + 0.5)          # the watcher is held up; the beater keeps beating
        assert watcher.missing_peers() == ["test_beater"]       # by what the watcher has taken so far
        watcher.check_peers(executor)                # takes the beats waiting in its queue: no verdict
        assert watcher.missing_peers() == []
        stop.set()                                   # now the beater really goes silent
        thread.join()
        t_silent = time.monotonic()
        with pytest.raises(NC.PeerGone, match="test_beater"):
            while time.monotonic() - t_silent < NC.PEER_TIMEOUT_S + 2.0:
                executor.spin_once(timeout_sec=0.05)
                watcher.check_peers(executor)
        assert time.monotonic() - t_silent >= NC.PEER_TIMEOUT_S - NC.HEARTBEAT_PERIOD_S
    finally:
        stop.set()
        watcher.destroy_node()
        beater.destroy_node()


def parse_qos_yaml(text: str) -> dict:
    fields = {}
    for line in text.splitlines():
        key, _, value = line.strip().lstrip("- ").partition(":")
        if key in ("history", "depth", "reliability", "durability"):
            fields[key] = value.strip()
    return fields


@pytest.mark.parametrize("topic", [t.name for t in TOPICS])
def test_the_recordings_qos_metadata_is_the_qos_the_topic_is_published_with(topic):
    from scbw_bringup.graph_io import QOS

    q = NC.qos_for(topic)
    recorded = parse_qos_yaml(QOS[topic])
    keep_all = q.history == HistoryPolicy.KEEP_ALL
    assert recorded == {"history": "keep_all" if keep_all else "keep_last",
                        "depth": "0" if keep_all else str(q.depth),
                        "reliability": {ReliabilityPolicy.RELIABLE: "reliable",
                                        ReliabilityPolicy.BEST_EFFORT: "best_effort"}[q.reliability],
                        "durability": {DurabilityPolicy.VOLATILE: "volatile",
                                       DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}[q.durability]}


@pytest.mark.parametrize("topic", [t.name for t in TOPICS])
def test_the_recorders_subscription_matches_the_publisher_and_keeps_everything_it_can(topic):
    pub, sub = NC.qos_for(topic), NC.subscription_qos(topic)
    # DDS matching: a reliable reader needs a reliable writer; a transient-local reader a transient-local writer
    assert not (sub.reliability == ReliabilityPolicy.RELIABLE and pub.reliability == ReliabilityPolicy.BEST_EFFORT)
    assert not (sub.durability == DurabilityPolicy.TRANSIENT_LOCAL and pub.durability == DurabilityPolicy.VOLATILE)
    # what the writer delivers reliably the recorder keeps: every message
    if pub.reliability == ReliabilityPolicy.RELIABLE and topic != "/scbw/initial_state":
        assert sub.reliability == ReliabilityPolicy.RELIABLE and sub.history == HistoryPolicy.KEEP_ALL


class _Status:
    def __init__(self, node):
        self.node = node


class _OvertakingExecutor:
    """The body's last status is taken first; the data it sent before it arrives `late` spins
    later (different topics: the executor takes their callbacks in any order)."""

    def __init__(self, node, late):
        self.node, self.late, self.spins, self.data_arrived = node, late, 0, False

    def spin_once(self, timeout_sec=None):
        self.spins += 1
        if self.spins == 1:
            self.node.final_status = _Status("scbw_body")
        if self.spins == 1 + self.late:
            self.data_arrived = True


class _Node:
    final_status = None

    def get_name(self):
        return "scbw_supraspinal"

    def check_peers(self, executor):
        pass


@pytest.mark.parametrize("late", [1, 5])
def test_a_last_status_that_overtakes_the_data_sent_before_it_does_not_lose_that_data(late):
    node = _Node()
    ex = _OvertakingExecutor(node, late)
    assert NC.spin_until(node, ex, lambda: ex.data_arrived) is True


def test_after_the_last_status_a_node_waits_for_data_only_a_moment():
    node = _Node()
    ex = _OvertakingExecutor(node, late=10**9)              # the data never comes
    t0 = time.monotonic()
    assert NC.spin_until(node, ex, lambda: ex.data_arrived) is False
    assert NC.FINAL_DRAIN_S <= time.monotonic() - t0 < NC.FINAL_DRAIN_S + 0.5
    assert NC.RECORDER_DRAIN_S > NC.FINAL_DRAIN_S           # the recorder is still there to record it


def test_a_peer_that_finished_and_left_is_not_declared_gone(ros):
    """The body leaves about half a second after its last status; a node that comes to look
    later (held up, under load) must end on that status, not on PeerGone."""
    watcher, body, executor, stop, thread = watcher_and_peer("scbw_body")
    try:
        body.status(body._RunStatus.FINISHED, "finished: test")
        t0 = time.monotonic()
        while watcher.final_status is None and time.monotonic() - t0 < 20.0:
            executor.spin_once(timeout_sec=0.05)     # the watcher has the last word ...
        stop.set()                                   # ... the body goes silent for good ...
        thread.join()
        time.sleep(NC.PEER_TIMEOUT_S + 0.5)          # ... and the watcher comes to look late
        assert NC.spin_until(watcher, executor, lambda: False) is False   # ends on the status, no PeerGone
        assert watcher.final_status.state == watcher.final_status.FINISHED
        assert watcher.missing_peers() == []
    finally:
        stop.set()
        watcher.destroy_node()
        body.destroy_node()


def test_a_hung_teardown_prints_before_scbw_run_stops_the_node():
    from scbw_bringup import graph

    assert NC.TEARDOWN_TRACE_S < NC.TEARDOWN_LIMIT_S < graph.SHUTDOWN_GRACE_S


def test_the_teardown_limit_is_disarmed_and_the_previous_alarm_handler_restored_after_its_block():
    import signal

    def mine(*_):
        pass

    old = signal.signal(signal.SIGALRM, mine)
    try:
        with NC.teardown_limit(30.0):
            assert signal.getsignal(signal.SIGALRM) == signal.SIG_DFL     # the kernel's action: end the process
            assert 29.0 < signal.getitimer(signal.ITIMER_REAL)[0] <= 30.0
        assert signal.getitimer(signal.ITIMER_REAL)[0] == 0.0
        assert signal.getsignal(signal.SIGALRM) is mine
    finally:
        signal.signal(signal.SIGALRM, old)


def test_the_teardown_limit_does_nothing_outside_the_main_thread():
    import signal
    import threading

    seen = {}

    def teardown():
        with NC.teardown_limit(30.0):
            seen["timer"] = signal.getitimer(signal.ITIMER_REAL)[0]

    t = threading.Thread(target=teardown)
    t.start()
    t.join()
    assert seen == {"timer": 0.0}
