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

from scbw_core.node_common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

NODES = [  # (name, module): started in this order, the body last
    ("scbw_recorder", "scbw_bringup.recorder_node"),
    ("scbw_supraspinal", "scbw_supraspinal.supraspinal_node"),
    ("scbw_spinal", "scbw_spinal.spinal_node"),
    ("scbw_body", "scbw_body.body_node"),
]
EXIT_FELL = 3
SHUTDOWN_GRACE_S = 5.0


def graph_environment() -> dict:
    env = dict(os.environ)
    # keep a run on this machine unless the user chose otherwise (multi-machine: see README)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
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
        body, recorder = procs["scbw_body"], procs["scbw_recorder"]
        failed: str | None = None
        recorder_done: float | None = None        # when the recorder ended well (after the body's last word)
        while body.poll() is None and not interrupted:
            for name, p in procs.items():
                if p.poll() is not None and p.returncode not in (EXIT_OK,) and failed is None:
                    failed = name                       # the first node to end abnormally
            if failed:
                # the others notice a dead node within 2 s (heartbeats); give them that long
                deadline = time.monotonic() + 3.0
                while body.poll() is None and time.monotonic() < deadline:
                    time.sleep(0.05)
                break
            if recorder_done is None and recorder.poll() == EXIT_OK:
                recorder_done = time.monotonic()
            if recorder_done is not None and time.monotonic() - recorder_done > SHUTDOWN_GRACE_S:
                break                                   # the body has said its last word but does not exit
            time.sleep(0.05)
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
    summary, messages, body_done = None, None, False
    try:
        messages, truncated, _ = read_messages(out)
        b = body_run(messages)
        from scbw_body.body_model import fall_index       # the rule the body node stopped by
        fall, diverged = fall_index(b["q"], b["qd"], params)
        fell = fall is not None
        fall_time = float(b["step"][fall]) * b["dt"] if fell else None
        body_final = [st for st in _statuses(messages) if st.node == "scbw_body" and st.state in
                      (st.FINISHED, st.FELL, st.FAILED)]
        body_done = bool(body_final) and body_final[-1].state in (body_final[-1].FINISHED, body_final[-1].FELL) and not truncated
        stepping = body_final[-1].wall_time if body_final and body_final[-1].wall_time > 0 else wall
        summary = run_summary(params.scenario_name, b["dt"], b["q"], b["grf_y"], fell, fall_time, diverged, stepping)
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
    return verdict(codes, stuck, body_done, failed), summary


def verdict(codes: dict, stuck: list[str], body_done: bool, failed: str | None = None) -> int:
    """The run's exit code from the nodes' exit codes. A node that had to be stopped after the
    body finished or fell with a whole recording (`body_done`: every window was integrated, so
    every node did its work) hung in its ROS/DDS teardown: its stack is in the log
    (node_common.TEARDOWN_TRACE_S); that is said, and does not fail the run."""
    if body_done and stuck:
        print(f"scbw: warning: {', '.join(stuck)} did not exit within {SHUTDOWN_GRACE_S:g} s after the run ended "
              f"and had to be stopped; the run itself is complete", file=sys.stderr)
        codes = {n: (EXIT_OK if n in stuck else c) for n, c in codes.items()}
    if codes["scbw_body"] in (EXIT_OK, EXIT_FELL) and all(c == EXIT_OK for n, c in codes.items() if n != "scbw_body"):
        return EXIT_OK
    first = f"; {failed} ended first ({_how(codes[failed])})" if failed else ""
    print(f"scbw: the run failed{first} (exit codes: {codes})", file=sys.stderr)
    return EXIT_FAILED


def _stop(procs: dict) -> list[str]:
    """Wait SHUTDOWN_GRACE_S for every process to exit, then interrupt, then kill, and wait for
    each; returns the names of those that had to be interrupted or killed."""
    stuck = []
    deadline = time.monotonic() + SHUTDOWN_GRACE_S
    for name, p in procs.items():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            stuck.append(name)
            p.send_signal(signal.SIGINT)
    for name in stuck:
        try:
            procs[name].wait(timeout=3.0)
        except subprocess.TimeoutExpired:
            procs[name].kill()
            procs[name].wait()
    return stuck


def _how(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        return f"killed by signal {-code}"
    return f"exit code {code}"


def _statuses(messages):
    from rclpy.serialization import deserialize_message
    from scbw_msgs.msg import RunStatus
    return [deserialize_message(d, RunStatus) for t, _, d in messages if t == "/scbw/status"]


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
