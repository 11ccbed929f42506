"""What every SCBW ROS node shares: command line, QoS, status, heartbeats and the watch on
its peers. The nodes themselves (scbw_body.body_node, scbw_spinal.spinal_node,
scbw_supraspinal.supraspinal_node, scbw_bringup.recorder_node) are thin adapters around
the model objects.
"""
from __future__ import annotations

import argparse
import contextlib
import faulthandler
import signal
import sys
import time

import rclpy
import rclpy.executors
import rclpy.signals
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from .params import ParamError, load_scenario
from .topics import CLOCK_DEPTH, HEARTBEAT_DEPTH

# every window matters: reliable, keep everything until delivered
QOS_STREAM = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# statuses: the last ones reach a tool that starts listening late (e.g. `scbw pulse`)
QOS_STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# a tool that only needs the latest simulated time (`scbw pulse`): best effort, so that a tool
# that is slow, or exits without saying goodbye, never holds back the body's reliable writer
QOS_LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
# /clock: reliable, but keeping only the last CLOCK_DEPTH messages per reader, so that a reader
# that dies without leaving (or stops reading) can never block the body's loop, as a keep-all
# writer would until the dead reader's lease ran out. The recorder (reliable, keep all) still
# gets every message: it reads the body's keep-all body_state in the same loop, so it can never
# fall far behind: a reliable keep-all stream to a lagging reader holds its writer back; the
# margin is CLOCK_DEPTH messages, 4 windows each, 60 s of simulated time.
QOS_CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=CLOCK_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# the initial state reaches nodes that start later
QOS_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# heartbeats: best effort. A sign of life must never wait for an older one: on a reliable topic a
# lost sample holds back every later one until the writer's next repair (Fast DDS: a heartbeat
# period of 3 s), longer than PEER_TIMEOUT_S, so a lost beat could make a live node look dead.
# A lost best-effort beat is simply replaced by the next one, HEARTBEAT_PERIOD_S later.
QOS_HEARTBEAT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=HEARTBEAT_DEPTH,
                           reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)


def qos_for(topic: str) -> QoSProfile:
    """The QoS a graph topic is published with (by the nodes and by replay), and recorded with."""
    return {"/scbw/initial_state": QOS_LATCHED, "/clock": QOS_CLOCK, "/scbw/heartbeat": QOS_HEARTBEAT,
            "/scbw/status": QOS_STATUS}.get(topic, QOS_STREAM)


def subscription_qos(topic: str) -> QoSProfile:
    """The QoS the graph's nodes and its recorder read a topic with: reliable and keep all
    (every message), except the latched initial state and the best-effort heartbeats."""
    return {"/scbw/initial_state": QOS_LATCHED, "/scbw/heartbeat": QOS_HEARTBEAT}.get(topic, QOS_STREAM)

HEARTBEAT_PERIOD_S = 0.25       # wall clock
PEER_TIMEOUT_S = 1.5            # a peer silent this long (wall clock) is declared gone
STARTUP_TIMEOUT_S = 60.0        # how long to wait for peers to appear at start
DRAIN_BEFORE_VERDICT_S = 0.05   # wall time spent taking what has arrived before declaring a peer gone
FINAL_DRAIN_S = 0.25            # wall time a node still takes its inputs after the body's last status
RECORDER_DRAIN_S = 1.0          # the recorder keeps recording this long after it, a margin for the other
                                # nodes' last windows (each takes up to FINAL_DRAIN_S, from when it hears
                                # the status, plus its compute time); `scbw run` checks that they are there
TEARDOWN_TRACE_S = 0.8          # a node whose ROS teardown takes longer prints its threads' stacks
TEARDOWN_LIMIT_S = 1.0          # and at this it ends itself (teardown_limit); a teardown here takes 5-50 ms

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
# the exit status (subprocess returncode) of a node that ended itself because its ROS teardown
# outlived TEARDOWN_LIMIT_S, after its work was done (run_node)
EXIT_TEARDOWN_HUNG = -signal.SIGALRM


def node_arguments(prog: str, argv=None, extra=None) -> argparse.Namespace:
    """Our arguments (ROS arguments after --ros-args are left to rclpy)."""
    ap = argparse.ArgumentParser(prog=prog)
    ap.add_argument("--scenario", default="normal_walking", help="scenario name or file")
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    ap.add_argument("--no-recorder", action="store_true", help="do not wait for a recorder")
    if extra:
        extra(ap)
    args = ap.parse_args(remove_ros_args(sys.argv if argv is None else argv)[1:])
    if args.duration is not None and not args.duration > 0:
        ap.error(f"--duration: expected a number of seconds > 0, got {args.duration}")
    return args


def load_or_exit(name_or_path: str, prog: str):
    try:
        return load_scenario(name_or_path)
    except ParamError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


class PeerGone(RuntimeError):
    """A node this one depends on stopped answering."""


class ScbwNode(Node):
    """A node with a status publisher, a heartbeat and a watch on the peers it needs.

    Its publishers and subscriptions take their QoS from the graph's one table (qos_for,
    subscription_qos), and carry no default QoS-event handlers: each one is an
    entity rclpy's executor rebuilds into its wait set at every spin; without them the graph
    ran 3.9 instead of 3.0 times real time here."""

    def create_publisher(self, msg_type, topic: str, qos_profile=None, **kwargs):
        """A publisher with the QoS of the graph's table (qos_for) unless one is given."""
        from rclpy.event_handler import PublisherEventCallbacks
        kwargs.setdefault("event_callbacks", PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(msg_type, topic, qos_for(topic) if qos_profile is None else qos_profile,
                                        **kwargs)

    def create_subscription(self, msg_type, topic: str, callback, qos_profile=None, **kwargs):
        """A subscription with the QoS of the graph's table (subscription_qos) unless one is given."""
        from rclpy.event_handler import SubscriptionEventCallbacks
        kwargs.setdefault("event_callbacks", SubscriptionEventCallbacks(use_default_callbacks=False))
        return super().create_subscription(msg_type, topic, callback,
                                           subscription_qos(topic) if qos_profile is None else qos_profile, **kwargs)

    def __init__(self, name: str, peers: list[str]):
        super().__init__(name)
        from scbw_msgs.msg import RunStatus

        self._RunStatus = RunStatus
        self.peers = list(peers)
        self.last_seen: dict[str, float] = {}
        self.final_status = None            # the body's last word, when it comes
        self.step = 0                       # the simulation step this node has reached
        self.dt_ns = 0                      # a node that steps sets it from simulation.dt; until then (and in
                                            # the recorder, which does not step) statuses are stamped 0
        self.status_pub = self.create_publisher(RunStatus, "/scbw/status")
        self.heartbeat_pub = self.create_publisher(RunStatus, "/scbw/heartbeat")
        self.create_subscription(RunStatus, "/scbw/heartbeat", self._on_heartbeat)
        self.create_subscription(RunStatus, "/scbw/status", self._on_status)
        self.create_timer(HEARTBEAT_PERIOD_S, self._beat)
        self.started = time.monotonic()
        self.peer_state: dict[str, int] = {}
        self.finished_peers: set[str] = set()
        # readiness: {publisher: matched subscriptions needed}, {subscription: matched publishers needed}
        self.ready_pubs: dict = {}
        self.ready_subs: dict = {}

    # --- status and liveness -------------------------------------------------------------
    def _stamp(self, msg):
        t = self.step * self.dt_ns
        msg.header.stamp.sec, msg.header.stamp.nanosec = t // 1_000_000_000, t % 1_000_000_000

    def status(self, state: int, message: str = "") -> None:
        msg = self._RunStatus(node=self.get_name(), state=state, step=self.step, message=message)
        if getattr(self, "t_first", None) is not None:
            msg.wall_time = time.perf_counter() - self.t_first
        self._stamp(msg)
        self.status_pub.publish(msg)
        text = (f"{['starting', 'running', 'finished', 'fell', 'failed', 'pulse accepted', 'pulse rejected'][state]}"
                f"{': ' + message if message else ''}")
        if state in (msg.FAILED, msg.PULSE_REJECTED):   # one call site per severity (rclpy requires it)
            self.get_logger().error(text)
        else:
            self.get_logger().info(text)

    def ready(self) -> bool:
        """All of this node's publishers and subscriptions are matched to their peers (counted on
        both ends, so that a node that is gone but not yet forgotten by discovery cannot pass)."""
        return (all(p.get_subscription_count() >= n for p, n in self.ready_pubs.items())
                and all(s.get_publisher_count() >= n for s, n in self.ready_subs.items()))

    def peers_ready(self) -> bool:
        return all(self.peer_state.get(p) == self._RunStatus.RUNNING for p in self.peers)

    def _beat(self) -> None:
        state = self._RunStatus.RUNNING if self.ready() else self._RunStatus.STARTING
        msg = self._RunStatus(node=self.get_name(), state=state, step=self.step)
        self._stamp(msg)
        self.heartbeat_pub.publish(msg)

    def _on_heartbeat(self, msg) -> None:
        self.last_seen[msg.node] = time.monotonic()
        self.peer_state[msg.node] = msg.state

    def _on_status(self, msg) -> None:
        self.last_seen[msg.node] = time.monotonic()
        if msg.state in (msg.FINISHED, msg.FELL):
            self.finished_peers.add(msg.node)       # it has said its last word: its silence is no fault
        if msg.node == "scbw_body" and msg.state in (msg.FINISHED, msg.FELL, msg.FAILED):
            self.final_status = msg
        elif msg.state == msg.FAILED and self.final_status is None:
            self.final_status = msg

    def missing_peers(self) -> list[str]:
        """Peers not heard from within PEER_TIMEOUT_S (or never, after STARTUP_TIMEOUT_S), except
        those that have finished (a body that finished or fell, then left)."""
        now = time.monotonic()
        gone = []
        for p in self.peers:
            if p in self.finished_peers:
                continue
            seen = self.last_seen.get(p)
            if seen is None:
                if now - self.started > STARTUP_TIMEOUT_S:
                    gone.append(p)
            elif now - seen > PEER_TIMEOUT_S:
                gone.append(p)
        return gone

    def check_peers(self, executor) -> None:
        """Raise PeerGone for peers silent too long. Before a peer is declared gone, what has
        already arrived is taken (this node may itself have been held up, by the scheduler or
        by its own work, with the peer's beats waiting in its queues)."""
        if not self.missing_peers():
            return
        t0 = time.monotonic()
        while time.monotonic() - t0 < DRAIN_BEFORE_VERDICT_S:
            executor.spin_once(timeout_sec=0.0)
        gone = self.missing_peers()
        if gone:
            raise PeerGone(", ".join(gone))

    # --- windows as they arrive -------------------------------------------------------------
    def keep_window(self, kind, store: dict, data: bytes, topic: str) -> None:
        """Store a window's bytes under its first step; a malformed one is logged and dropped."""
        from . import cdr
        try:
            store[cdr.decode(kind, data)["first_step"]] = data
        except cdr.CdrError as exc:
            self.get_logger().error(f"malformed {topic} window ignored: {exc}")



# A debugging aid for rare hangs: with SCBW_STALL_TRACE_S=T in the environment, a node whose
# run loop (spin_until) has not come round for T seconds of wall time prints the Python stack of
# every thread to stderr (faulthandler), showing where it is stuck. Off when unset.
STALL_TRACE_ENV = "SCBW_STALL_TRACE_S"


def _stall_trace_seconds() -> float | None:
    import math
    import os

    text = os.environ.get(STALL_TRACE_ENV)
    if not text:
        return None
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not math.isfinite(v) or v <= 0:
        print(f"scbw: warning: {STALL_TRACE_ENV}={text!r} ignored (expected a number of seconds > 0)",
              file=sys.stderr)
        return None
    return v


STALL_TRACE_S = _stall_trace_seconds()


def arm_stall_trace() -> None:
    if STALL_TRACE_S is not None:
        faulthandler.dump_traceback_later(STALL_TRACE_S, repeat=False, file=sys.stderr)


def disarm_stall_trace() -> None:
    if STALL_TRACE_S is not None:
        faulthandler.cancel_dump_traceback_later()


def spin_until(node: ScbwNode, executor, condition, timeout_s: float | None = None) -> bool:
    """Spin until condition() holds (True); False when another node's final status ends the run
    first and what arrives within FINAL_DRAIN_S does not make it hold. Raises PeerGone if a
    peer disappears meanwhile."""
    t0 = time.monotonic()
    arm_stall_trace()
    while not condition():
        arm_stall_trace()
        executor.spin_once(timeout_sec=0.02)
        node.check_peers(executor)
        if node.final_status is not None and node.final_status.node != node.get_name():
            # the body's last word can overtake data it sent before it (another topic, another
            # callback): take what has arrived before giving up (seen under load: the
            # supraspinal node skipped its last window and the recording lacked its last u_desc)
            t_end = time.monotonic() + FINAL_DRAIN_S
            while not condition() and time.monotonic() < t_end:
                executor.spin_once(timeout_sec=0.01)
            return condition()
        if timeout_s is not None and time.monotonic() - t0 > timeout_s:
            return False
    return True


def run_and_linger(node, executor) -> int:
    """A node's `run(executor)`; a peer that disappears ends it with a FAILED status; then it
    keeps serving for a moment so that its last messages arrive."""
    try:
        code = node.run(executor)
    except PeerGone as exc:
        node.status(node._RunStatus.FAILED, f"stopped answering: {exc}")
        code = EXIT_FAILED
    finally:
        disarm_stall_trace()
    linger(node, executor)
    return code


def linger(node, executor, seconds: float = 0.5) -> None:
    """Keep serving for a moment so the last messages reach their subscribers."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        executor.spin_once(timeout_sec=0.02)


class Interrupted:
    """Ctrl-C or SIGTERM noticed by a flag instead of an exception (see run_node's `on_signal`)."""

    def __init__(self):
        self.set = False

    def __call__(self, *_):
        self.set = True


def run_node(make_node, work, on_signal: Interrupted | None = None) -> int:
    """rclpy boilerplate: init, build, run `work(node, executor)` (returns an exit code), clean up;
    Ctrl-C and SIGTERM end it cleanly: by KeyboardInterrupt, or, with `on_signal`, by setting
    that flag while rclpy keeps running (for a node that must finish its work, the recorder)."""
    import signal

    if on_signal is None:
        rclpy.init()
        signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    else:
        rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
    node = None
    code = EXIT_FAILED
    try:
        node = make_node()
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        code = work(node, executor)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        code = EXIT_INTERRUPTED
        if node is not None:
            try:
                node.status(node._RunStatus.FAILED, "interrupted")
            except Exception:
                pass
    finally:
        # a teardown that hangs (seen in CI: a node stuck after its run until `scbw run` killed
        # it, SIGINT did not help) prints where, then ends the process: its work is done
        faulthandler.dump_traceback_later(TEARDOWN_TRACE_S, repeat=False, file=sys.stderr)
        with teardown_limit(TEARDOWN_LIMIT_S):
            if node is not None:
                node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
        faulthandler.cancel_dump_traceback_later()
    return code


@contextlib.contextmanager
def teardown_limit(seconds: float):
    """Within this block, end this process once `seconds` have passed: SIGALRM with its default
    action, so that the kernel ends it even when the hung call is in C and holds the GIL, where
    neither a Python thread nor SIGINT can act (faulthandler's stack dump, a C thread, still
    prints). `scbw run` reads the exit status EXIT_TEARDOWN_HUNG (graph.verdict). Only in the
    main thread (signals are set there): elsewhere, no limit. The previous SIGALRM handler is
    restored after the block."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        if previous is not None:            # None: a handler set from C, which Python cannot restore
            signal.signal(signal.SIGALRM, previous)
