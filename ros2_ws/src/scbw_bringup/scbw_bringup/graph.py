"""`scbw run` without --headless: the ROS 2 graph as separate processes.

Starts the recorder, the supraspinal, spinal and body nodes (each its own Python process
and ROS node), lets them find each other (every publisher and subscriber is matched before
the body takes its first step), waits for the body to finish, fall or fail, and shuts
everything down; Ctrl-C does the same. The summary is computed from the recording, with the
same code as a headless run's.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from scbw_core.node_common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_TEARDOWN_HUNG, TEARDOWN_LIMIT_S

NODES = [  # (name, module): started in this order, the body last
    ("scbw_recorder", "scbw_bringup.recorder_node"),
    ("scbw_supraspinal", "scbw_supraspinal.supraspinal_node"),
    ("scbw_spinal", "scbw_spinal.spinal_node"),
    ("scbw_body", "scbw_body.body_node"),
]
EXIT_FELL = 3
SHUTDOWN_GRACE_S = 5.0      # s: after the run's end, how long every node has to exit by itself
INTERRUPT_GRACE_S = 3.0     # s: then, after SIGINT, before SIGKILL
PEER_NOTICE_S = 3.0         # s: after a node ends abnormally, how long the others get to notice it
                            #    (heartbeats: node_common.PEER_TIMEOUT_S) and end the run
OUTPUT_TOPICS = {"scbw_spinal": ("/scbw/u_alpha", "/scbw/spinal_state"), "scbw_supraspinal": ("/scbw/u_desc",)}


def graph_environment() -> dict:
    env = dict(os.environ)
    # keep a run on this machine unless the user chose otherwise (multi-machine: see README)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    # Fast DDS over loopback UDP, not shared memory: a process that dies (SIGKILL, a crash) can
    # leave its shared-memory segments locked, which can stall the peers that write to it, and
    # leaves files in /dev/shm (Fast DDS issues 1144 and 5469, rmw_fastrtps 531). The graph's
    # windows are small; its speed is the same either way (README, The graph and its topics)
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def run_graph(scenario: str, params, duration: float, out: Path, progress: bool = True) -> tuple[int, dict | None]:
    """Run the graph; returns (exit code, summary or None)."""
    from .reading import RecordingError, body_run, read_messages
    from .run import run_summary

    out.parent.mkdir(parents=True, exist_ok=True)
    common = ["--scenario", scenario, "--duration", repr(duration)]
    env = graph_environment()
    procs: dict[str, subprocess.Popen] = {}
    interrupted = False
    stuck: list[str] = []

    def on_sigint(*_):
        nonlocal interrupted
        interrupted = True

    old = signal.signal(signal.SIGINT, on_sigint)
    t0 = time.perf_counter()
    try:
        for name, module in NODES:
            extra = ["--out", str(out)] if name == "scbw_recorder" else []
            # the nodes' output goes to stderr: stdout carries only the summary
            procs[name] = subprocess.Popen([sys.executable, "-m", module, *common, *extra], env=env,
                                           stdout=sys.stderr, start_new_session=True)
        if progress:
            print(f"scbw: {params.scenario_name}, {duration:g} s simulated, graph of {len(NODES)} processes, "
                  f"recording to {out}", file=sys.stderr)
        failed = _wait_for_end(procs, lambda: interrupted)
        wall = time.perf_counter() - t0
        if interrupted:
            for p in procs.values():
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
        # the body is done: the others finish on its last status; wait, then insist
        stuck = _stop(procs)
    finally:
        signal.signal(signal.SIGINT, old)
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()

    codes = {n: p.returncode for n, p in procs.items()}
    summary, messages, incomplete = None, None, "the recording could not be read"
    try:
        messages, truncated, _ = read_messages(out)
        b = body_run(messages)
        from scbw_body.body_model import fall_index       # the rule the body node stopped by
        fall, diverged = fall_index(b["q"], b["qd"], params)
        fell = fall is not None
        fall_time = float(b["step"][fall]) * b["dt"] if fell else None
        body_final = _body_final_statuses(messages)
        incomplete = "the recording is cut short" if truncated else run_incomplete(messages)
        stepping = body_final[-1].wall_time if body_final and body_final[-1].wall_time > 0 else wall
        summary = run_summary(params.scenario_name, b["dt"], b["q"], b["grf_y"], fell, fall_time, diverged, stepping)
        if params.ball.enabled:      # Section 3.2.1's ball (C29): when the right toe kicked it, as headless
            from scbw_body.ball import kick_step_of
            try:
                kick = kick_step_of(params, b["q"], b["step"])
                summary["ball_kick_s"] = None if kick is None else kick * b["dt"]
            except ValueError as exc:
                summary["ball_kick_s"] = None
                print(f"scbw: ball_kick_s unknown: {exc}", file=sys.stderr)
        summary["wall_time_with_startup_s"] = wall
        summary["recording"] = str(out)
        summary["node_exit_codes"] = codes
        summary["nodes_stopped"] = stuck          # still there SHUTDOWN_GRACE_S after the run: interrupted or killed
    except RecordingError as exc:
        print(f"scbw: the recording could not be read: {exc}", file=sys.stderr)
    final = _final_message(messages) if messages is not None else _final_message_from_file(out)
    if final:
        print(f"scbw: {final}", file=sys.stderr)
    if interrupted:
        return EXIT_INTERRUPTED, summary
    return verdict(codes, stuck, incomplete, failed), summary


def run_incomplete(messages) -> str | None:
    """None when the run in a recording is complete: the body's last status says it finished or
    fell, and the streams of the spinal and supraspinal nodes reach the body's last step (as in
    a headless run); otherwise what is missing."""
    from .reading import windows

    finals = _body_final_statuses(messages)
    if not finals or finals[-1].state == finals[-1].FAILED:
        return "the body did not finish"
    body = windows(messages, "/scbw/body_state")
    if not body:
        return "the recording has no body state"
    end = body[-1]["first_step"] + len(body[-1]["samples"])
    for node, topics in OUTPUT_TOPICS.items():
        for topic in topics:
            ws = windows(messages, topic)
            reached = ws[-1]["first_step"] + len(ws[-1]["samples"]) if ws else 0
            if reached < end:
                return f"{topic} ({node}) ends at step {reached}, the body at step {end}"
    return None


def verdict(codes: dict, stuck: list[str], incomplete: str | None, failed: str | None = None) -> int:
    """The run's exit code from the nodes' exit codes and the recording (`incomplete`: None
    when run_incomplete found every node's work in it, else what is missing). A complete run
    with a node that hung in its ROS/DDS teardown (its stack is in the log,
    node_common.TEARDOWN_TRACE_S) and ended itself (EXIT_TEARDOWN_HUNG) or had to be stopped
    (`stuck`) is said and counts; a recording that lacks a node's last windows fails the run
    even when every node exited 0. (A hung node's own exit code is lost; that its work was done
    is read from the recording: a node that failed before the end leaves the body's last status
    FAILED or a stream short, and the run incomplete.)"""
    hung = [n for n, c in codes.items() if c == EXIT_TEARDOWN_HUNG]
    if incomplete is None:
        if hung:
            print(f"scbw: warning: {', '.join(hung)} hung in its ROS teardown after its work and ended itself after "
                  f"{TEARDOWN_LIMIT_S:g} s (its stack is above); the run itself is complete", file=sys.stderr)
        if stuck:
            print(f"scbw: warning: {', '.join(stuck)} did not exit by itself after the run ended "
                  f"and had to be stopped; the run itself is complete", file=sys.stderr)
        codes = {n: (EXIT_OK if n in stuck or n in hung else c) for n, c in codes.items()}
    nodes_ok = codes["scbw_body"] in (EXIT_OK, EXIT_FELL) and all(c == EXIT_OK for n, c in codes.items() if n != "scbw_body")
    if nodes_ok and incomplete is None:
        return EXIT_OK
    first = f"; {failed} ended first ({_how(codes[failed])})" if failed else ""
    lacking = f"; incomplete: {incomplete}" if incomplete is not None else ""
    print(f"scbw: the run failed{first}{lacking} (exit codes: {codes})", file=sys.stderr)
    return EXIT_FAILED


def _wait_for_end(procs: dict, interrupted) -> str | None:
    """Wait until the body exits, a node ends abnormally (then PEER_NOTICE_S more), Ctrl-C
    (`interrupted()`), or SHUTDOWN_GRACE_S after another node ended well (the spinal,
    supraspinal and recorder nodes exit 0 only once the run is over: a body still there then
    has said its last word but does not exit). Returns the first node that ended abnormally."""
    body = procs["scbw_body"]
    failed: str | None = None
    ended_well: float | None = None
    while body.poll() is None and not interrupted():
        for name, p in procs.items():
            if p.poll() is not None and p.returncode != EXIT_OK and failed is None:
                failed = name                       # the first node to end abnormally
        if failed:
            deadline = time.monotonic() + PEER_NOTICE_S
            while body.poll() is None and time.monotonic() < deadline:
                time.sleep(0.05)
            break
        if ended_well is None and any(p.poll() == EXIT_OK for n, p in procs.items() if n != "scbw_body"):
            ended_well = time.monotonic()
        if ended_well is not None and time.monotonic() - ended_well > SHUTDOWN_GRACE_S:
            break
        time.sleep(0.05)
    return failed


def _stop(procs: dict) -> list[str]:
    """Wait SHUTDOWN_GRACE_S for every process to exit, then interrupt the others and give them
    INTERRUPT_GRACE_S together, then kill and reap what is left; returns the names of those
    that had to be interrupted."""
    stuck = []
    deadline = time.monotonic() + SHUTDOWN_GRACE_S
    for name, p in procs.items():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            stuck.append(name)
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + INTERRUPT_GRACE_S
    for name in stuck:
        try:
            procs[name].wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            procs[name].kill()
            procs[name].wait()
    return stuck


def _how(code: int | None) -> str:
    if code is None:
        return "still running"
    if code == EXIT_TEARDOWN_HUNG:
        return f"ended itself: its ROS teardown outlived {TEARDOWN_LIMIT_S:g} s"
    if code < 0:
        return f"killed by signal {-code}"
    return f"exit code {code}"


def _statuses(messages):
    from rclpy.serialization import deserialize_message
    from scbw_msgs.msg import RunStatus
    return [deserialize_message(d, RunStatus) for t, _, d in messages if t == "/scbw/status"]


def _body_final_statuses(messages):
    """The body's statuses that end a run (finished, fell, failed), in order."""
    return [st for st in _statuses(messages) if st.node == "scbw_body" and st.state in (st.FINISHED, st.FELL, st.FAILED)]


def _final_message(messages) -> str | None:
    for st in reversed(_statuses(messages)):
        if st.state in (st.FINISHED, st.FELL, st.FAILED):
            return f"{st.node}: {['starting', 'running', 'finished', 'fell', 'failed'][st.state]}: {st.message}"
    return None


def _final_message_from_file(path: Path) -> str | None:
    from .reading import RecordingError, read_messages
    try:
        messages, _, _ = read_messages(path, topics=["/scbw/status"])
    except RecordingError:
        return None
    return _final_message(messages)
