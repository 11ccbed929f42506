"""The ROS 2 graph: same trajectory and bytes as the headless run, a standard recording,
live voluntary pulses, replay, and faults. Each test runs the real node processes."""
from __future__ import annotations

import gc
import json
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("rclpy")
pytest.importorskip("scbw_msgs.msg")

from scbw_bringup.reading import read_messages, windows  # noqa: E402

ZERO_G = str(ROOT / "tests" / "scenarios" / "zero_gravity.toml")
STATE_AND_COMMANDS = ["/scbw/initial_state", "/scbw/body_state", "/scbw/muscle_state", "/scbw/u_alpha",
                      "/scbw/u_desc", "/scbw/spinal_state", "/clock"]


@pytest.fixture(autouse=True, scope="module")
def own_ros_domain():
    """Keep these graphs apart from anything else running on the machine."""
    old = os.environ.get("ROS_DOMAIN_ID")
    old_trace = os.environ.get("SCBW_STALL_TRACE_S")
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(20, 99))
    # a node stuck for 2 s prints its threads' stacks (scbw_core.node_common, STALL_TRACE_ENV):
    # should a graph test ever hang, its stderr says where
    os.environ["SCBW_STALL_TRACE_S"] = "2.0"
    yield
    if old_trace is None:
        os.environ.pop("SCBW_STALL_TRACE_S", None)
    else:
        os.environ["SCBW_STALL_TRACE_S"] = old_trace
    if old is None:
        os.environ.pop("ROS_DOMAIN_ID", None)
    else:
        os.environ["ROS_DOMAIN_ID"] = old


def scbw(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "scbw_bringup.cli", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def finish(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def by_topic(path, topics):
    messages, truncated, _ = read_messages(path)
    assert not truncated
    return {t: sorted((lt, d) for tp, lt, d in messages if tp == t) for t in topics}


BALL = str(ROOT / "tests" / "scenarios" / "ball.toml")      # Section 3.2.1's ball, kicked at about 1.3 s


@pytest.mark.parametrize("scenario, seconds", [("normal_walking", 3.0), (ZERO_G, 4.0), (BALL, 2.0)])
def test_graph_gives_the_headless_trajectory_and_bytes(tmp_path, scenario, seconds):
    g, h = tmp_path / "graph.mcap", tmp_path / "headless.mcap"
    code, out, err = finish(scbw("run", scenario, "--duration", seconds, "--out", g, "--quiet"))
    assert code == 0, err
    graph = json.loads(out)
    code, out, err = finish(scbw("run", scenario, "--headless", "--duration", seconds, "--out", h, "--quiet"))
    assert code == 0, err
    headless = json.loads(out)
    assert abs(graph["distance_m"] - headless["distance_m"]) <= 1e-9
    for k in ("fell", "fall_time_s", "strides", "sim_duration_s", "mean_speed_mps"):
        assert graph[k] == headless[k], k
    if scenario == BALL:             # the graph reads the kick from its recording, headless from its Ball
        assert 1.2 < graph["ball_kick_s"] < 1.4 and graph["ball_kick_s"] == headless["ball_kick_s"]
    else:
        assert "ball_kick_s" not in graph and "ball_kick_s" not in headless
    a, b = by_topic(g, STATE_AND_COMMANDS), by_topic(h, STATE_AND_COMMANDS)
    for t in STATE_AND_COMMANDS:
        assert len(a[t]) > 0 and a[t] == b[t], t


def test_the_graph_runs_with_an_empty_numba_cache(tmp_path):
    """The first run on a fresh machine, or the first after a jitted source file was edited:
    every node compiles its per-step functions before it first answers its peers (warm_up),
    so that no node falls silent for the seconds compiling takes in the middle of the run."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    code, out, err = finish(scbw("run", "normal_walking", "--duration", 1.0, "--out", tmp_path / "g.mcap", "--quiet",
                                 env=env))
    assert code == 0, err
    assert json.loads(out)["sim_duration_s"] == pytest.approx(1.0)
    assert any((tmp_path / "numba").rglob("*.nbi")), "the run did not compile into the given cache"


def test_recording_reads_with_an_independent_reader(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from scbw_core.topics import TOPICS

    path = tmp_path / "run.mcap"
    seconds = 2.0
    code, out, err = finish(scbw("run", ZERO_G, "--duration", seconds, "--out", path, "--quiet"))
    assert code == 0, err
    counts, stamps_ok = {}, True
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, log_time, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.clock if conn.topic == "/clock" else msg.header.stamp
            stamps_ok &= stamp.sec * 1_000_000_000 + stamp.nanosec == log_time
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == "/scbw/body_state":
                assert len(msg.samples) in (30, int(round(seconds / 0.0005)) % 30)
    assert stamps_ok
    n_windows = -(-int(round(seconds / 0.0005)) // 30)
    for t in TOPICS:
        if t.windowed:
            expected = -(-n_windows // t.windows_per_message)
            assert counts.get(t.name) == expected, (t.name, counts.get(t.name), expected)
    assert counts["/scbw/initial_state"] == 1
    assert counts["/scbw/heartbeat"] > 0 and counts["/scbw/status"] > 0


def wait_for_sim_time(seconds, proc, limit=60.0):
    """Block until the running graph's /clock passes `seconds` (a helper ROS node listens)."""
    import rclpy
    from rosgraph_msgs.msg import Clock
    from scbw_core.node_common import QOS_LATEST

    rclpy.init()
    node = rclpy.create_node("test_clock_watch")
    t = {"now": -1.0}
    node.create_subscription(Clock, "/clock", lambda m: t.__setitem__("now", m.clock.sec + 1e-9 * m.clock.nanosec),
                             QOS_LATEST)
    t0 = time.monotonic()
    try:
        while t["now"] < seconds and time.monotonic() - t0 < limit and proc.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return t["now"]


def test_live_pulse_changes_u_alpha_exactly_in_its_window_and_a_malformed_one_changes_nothing(tmp_path):
    """A custom pulse at a given onset, a preset at the right leg's next swing onset (C23), a
    malformed pulse and one whose onset is already past, sent from other processes while the
    graph runs: the graph's u_alpha is the headless run's with the two accepted pulses, bit for bit."""
    from scbw_bringup.headless import Simulation
    from scbw_bringup.pulse import preset_pulse
    from scbw_core import cdr
    from scbw_core.params import load_scenario
    from scbw_core.delay_line import window_steps
    from scbw_spinal.pulse_message import swing_onset
    from scbw_spinal.voluntary import VoluntaryPulse

    path = tmp_path / "pulse.mcap"
    # the custom pulse's onset lies far enough ahead in simulated time (30 s of wall time at the graph's
    # 4x real time, 12 s at the 10x it has reached here, 2026-12-24) for the four pulse commands to start,
    # find the graph and arrive before it, also on a loaded machine
    onset, duration, weights, seconds = 120.0, 0.2, [0.5, 0, 0, 0.4, 0, 0, 0, 0, 0], 122.0
    run = scbw("run", ZERO_G, "--duration", seconds, "--out", path, "--quiet")
    assert wait_for_sim_time(0.5, run) >= 0.5
    # the four commands run at once, so that the last of them arrives one start-up after the first, not four
    cli = [sys.executable, "-m", "scbw_bringup.cli", "pulse"]
    commands = {"bad": ["--leg", "right", "--weights", ",".join(map(str, weights)), "--duration", "nan", "--at",
                        str(onset - 10.0), "--allow-malformed"],           # refused for its duration, not its onset
                "good": ["--leg", "right", "--weights", ",".join(map(str, weights)), "--duration", str(duration),
                         "--at", str(onset)],
                "late": ["--leg", "right", "--weights", ",".join(map(str, weights)), "--duration", "0.1", "--at", "0.2"],
                "preset": ["--preset", "kick", "--scenario", ZERO_G]}
    procs = {k: subprocess.Popen(cli + a, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k, a in commands.items()}
    done = {}
    try:
        for k, proc in procs.items():
            _, err = proc.communicate(timeout=60)
            done[k] = (proc.returncode, err)
    finally:
        for proc in procs.values():              # none left behind if one of them hangs
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    code, err = done["bad"]
    assert code != 0 and "REJECTED" in err and "duration" in err, err
    code, err = done["good"]
    assert code == 0 and "accepted" in err, err
    code, err = done["late"]
    assert code != 0 and "REJECTED" in err and "already past" in err, err
    code, err = done["preset"]
    assert code == 0 and "accepted" in err, err
    code, out, err = finish(run)
    assert code == 0, err

    params = load_scenario(ZERO_G)
    dt = params.simulation.dt
    messages = read_messages(path)[0]
    recorded = np.concatenate([cdr.muscle_values(w["samples"]) for w in windows(messages, "/scbw/u_alpha")])
    spinal = np.concatenate([w["samples"] for w in windows(messages, "/scbw/spinal_state")])
    u_p, u3 = spinal["right"]["voluntary"], spinal["right"]["u3"]
    k_kick = int(np.argmax(u_p != 0))                              # the preset: the first pulse to arrive
    assert 0 < k_kick < int(round(onset / dt)), k_kick
    assert u3[k_kick - 1] == 0 and u3[k_kick] > 0                 # it starts as u_PG,3 switches on: the swing
    kick = preset_pulse("kick", params)                              # as `scbw pulse --scenario ZERO_G` built it

    # the graph's spinal node started the preset at the swing onset itself (pulse_message.swing_onset from the
    # window it arrived in), between two samples, not at the first sample it covers (k_kick dt): from k_kick's
    # window the same onset comes out (to rounding, far below a step), and so the same samples at its end too
    N = window_steps(params)
    t_from = (k_kick - 1) // N * N * dt

    def headless(with_pulse):
        sim = Simulation(params)
        sim.spinal.add_pulse(VoluntaryPulse(onset=swing_onset(sim.spinal, 0, t_from), **kick))
        if with_pulse:
            sim.spinal.add_pulse(VoluntaryPulse(onset=onset, duration=duration, amplitude=params.pattern_generator.m_PG,
                                                W_V={"right": weights}))
        sim.run(seconds)
        u = np.concatenate(sim.rec.u_alpha)
        sim.close()
        return u

    with_pulse, without = headless(True), headless(False)          # both with the preset's kick
    n = min(len(recorded), len(with_pulse))
    assert np.array_equal(recorded[:n], with_pulse[:n])            # the graph ran the two pulses, and only them
    T_sp = params.delays.T_sp[params.delays.muscle_joint.astype(int)]
    diff = with_pulse - without
    first = np.argmax(np.any(diff != 0, axis=(1, 2)))
    assert first == int(round((onset + T_sp.min()) / dt))          # nothing changes before onset + T_sp
    for m, w in enumerate(weights):
        k0 = int(round((onset + T_sp[m]) / dt))
        k_end = k0 + int(round(min(duration, 0.015) / dt))         # before any feedback can arrive
        expect = w * params.pattern_generator.m_PG
        d = diff[k0:k_end, 0, m]
        unclipped = (with_pulse[k0:k_end, 0, m] < params.motoneuron.u_max) & (without[k0:k_end, 0, m] > 0)
        assert np.allclose(d[unclipped], expect), (m, d[:5])
        assert np.all(diff[:k0, 0, m] == 0)


REPLAY_TIMING_BOUND_S = 0.005      # issue 3, acceptance 5: timing within 5 ms at rate 1
REPLAY_TIMING_ATTEMPTS = 3


def replay_and_listen(path, topics):
    """Replay `topics` of `path` at rate 1 into a listener in this process; return what arrived,
    as (arrival time [s, monotonic], topic, bytes) in order of arrival; the replay must exit 0."""
    import rclpy

    from scbw_bringup.recorder_node import msg_class
    from scbw_core.node_common import QOS_STREAM

    rclpy.init()
    node = rclpy.create_node("test_replay_listener")
    got = []
    for t in topics:
        typ = {"/clock": "rosgraph_msgs/msg/Clock", "/scbw/u_alpha": "scbw_msgs/msg/MuscleCommand"}.get(
            t, "scbw_msgs/msg/BodyState")
        node.create_subscription(msg_class(typ), t, lambda d, t=t: got.append((time.monotonic(), t, d)), QOS_STREAM,
                                 raw=True)
    replay = scbw("replay", path, "--rate", "1", "--wait-for-subscribers", "--topics", *topics)
    gc.disable()          # this listener times arrivals: no collector pauses in the test process
    try:
        while replay.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.01)
        for _ in range(50):
            rclpy.spin_once(node, timeout_sec=0.01)
    finally:
        gc.enable()
        node.destroy_node()
        rclpy.shutdown()
    assert replay.returncode == 0, replay.stderr.read()
    return got


def test_replay_sends_the_recorded_bytes_in_order_on_time(tmp_path):
    """Every replay delivers every byte in order; the timing bound must hold in one of
    REPLAY_TIMING_ATTEMPTS replays. A further attempt is allowed because this machine, not the
    replay, is late now and then: on the 2-core VM, a 5-ms sleep of any process overshoots by
    more than 5 ms a few times in ten thousand (up to 27 ms seen), so about one replay in
    twenty to forty met a late wake-up on one side or the other (measured with the middleware's
    source and reception timestamps; README, Replay)."""
    path = tmp_path / "run.mcap"
    code, out, err = finish(scbw("run", ZERO_G, "--duration", 1.5, "--out", path, "--quiet"))
    assert code == 0, err
    topics = ["/scbw/body_state", "/scbw/u_alpha", "/clock"]
    recorded = sorted(((lt, t, d) for t, lt, d in read_messages(path)[0] if t in topics), key=lambda x: x[0])
    log_of = {(t, d): lt for lt, t, d in recorded}
    deviations = []
    for _ in range(REPLAY_TIMING_ATTEMPTS):
        got = replay_and_listen(path, topics)
        for topic in topics:                            # every byte, in order, on each topic
            assert [d for _, t, d in got if t == topic] == [d for _, t, d in recorded if t == topic]
        arrival = np.array([a for a, _, _ in got])
        log = np.array([log_of[(t, d)] for _, t, d in got]) * 1e-9
        error = (arrival - arrival[0]) - (log - log[0])                # delivery vs recorded timing, rate 1
        deviations.append(float(np.max(np.abs(error - np.median(error)))))
        print(f"replay timing: max deviation {1e3 * deviations[-1]:.2f} ms over {len(got)} messages")
        if deviations[-1] < REPLAY_TIMING_BOUND_S:
            break
    assert min(deviations) < REPLAY_TIMING_BOUND_S, [f"{1e3 * d:.2f} ms" for d in deviations]


def node_pid(module, out_path):
    ps = subprocess.run(["ps", "-eww", "-o", "pid,args"], capture_output=True, text=True).stdout   # ww: whole lines
    for line in ps.splitlines():
        if module in line and "--duration" in line:
            return int(line.split()[0])
    return None


@pytest.mark.parametrize("how", ["kill_spinal", "ctrl_c"])
def test_faults_end_the_run_cleanly_with_a_valid_recording(tmp_path, how):
    path = tmp_path / "run.mcap"
    run = scbw("run", ZERO_G, "--duration", 60.0, "--out", path, "--quiet")
    reached = wait_for_sim_time(2.0, run)
    assert reached >= 2.0
    t_fault = time.monotonic()
    if how == "kill_spinal":
        pid = node_pid("scbw_spinal.spinal_node", path)
        assert pid is not None, subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout[-3000:]
        os.kill(pid, signal.SIGKILL)
    else:
        run.send_signal(signal.SIGINT)
    code, out, err = finish(run, timeout=60)
    ended = time.monotonic() - t_fault
    if how == "kill_spinal":
        assert code not in (0, 130) and "scbw_spinal" in err, err
        print(f"the graph ended {ended:.2f} s after the spinal node was killed")
        # the graph's own bound: PEER_NOTICE_S for the body to notice and end, SHUTDOWN_GRACE_S for the rest to
        # exit by themselves, none interrupted (graph._wait_for_end, graph._stop); typically 3-4 s, once 5.1 s on
        # a loaded machine, so a fixed 5-s bound measured the machine, not the graph
        from scbw_bringup.graph import PEER_NOTICE_S, SHUTDOWN_GRACE_S
        assert ended < PEER_NOTICE_S + SHUTDOWN_GRACE_S, err[-6000:]
        assert "had to be stopped" not in err, err[-6000:]
    else:
        assert code == 130
    messages, truncated, _ = read_messages(path)
    assert not truncated                                         # a finalised file
    ws = windows(messages, "/scbw/body_state")
    steps = [w["first_step"] for w in ws]
    assert steps == list(range(0, 30 * len(ws), 30))             # everything up to the failure
    assert len(ws) * 30 * 0.0005 >= 2.0
    statuses = [t for t, _, _ in messages if t == "/scbw/status"]
    assert statuses


# --- shutdown: a node that hangs in its teardown after a complete run (seen once in CI) -------

STUBBORN = "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print('up', flush=True); time.sleep(60)"
# ends on SIGINT (the handler set explicitly: a child of a shell's background job inherits SIGINT ignored)
POLITE = ("import signal, time; signal.signal(signal.SIGINT, signal.default_int_handler); print('up', flush=True); "
          "time.sleep(60)")


def test_the_graph_talks_over_loopback_udp_unless_told_otherwise(monkeypatch):
    from scbw_bringup.graph import graph_environment

    monkeypatch.delenv("FASTDDS_BUILTIN_TRANSPORTS", raising=False)
    assert graph_environment()["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "DEFAULT")
    assert graph_environment()["FASTDDS_BUILTIN_TRANSPORTS"] == "DEFAULT"


def test_stopping_the_graph_interrupts_then_kills_a_node_that_does_not_exit_and_reaps_every_one(monkeypatch):
    from scbw_bringup import graph

    monkeypatch.setattr(graph, "SHUTDOWN_GRACE_S", 0.5)
    procs = {"done": subprocess.Popen([sys.executable, "-c", "pass"]),
             "polite": subprocess.Popen([sys.executable, "-c", POLITE], stdout=subprocess.PIPE),
             "stubborn": subprocess.Popen([sys.executable, "-c", STUBBORN], stdout=subprocess.PIPE)}
    for name in ("polite", "stubborn"):
        assert procs[name].stdout.readline().strip() == b"up"         # its SIGINT handling is in place
    t0 = time.monotonic()
    stuck = graph._stop(procs)
    assert stuck == ["polite", "stubborn"]
    assert procs["done"].returncode == 0
    assert procs["polite"].returncode not in (None, 0)                # interrupted
    assert procs["stubborn"].returncode == -signal.SIGKILL            # killed, and reaped: a code, not None
    assert time.monotonic() - t0 < graph.SHUTDOWN_GRACE_S + graph.INTERRUPT_GRACE_S + 2.0


def test_a_node_stopped_after_a_complete_run_is_reported_and_does_not_fail_it(capsys):
    from scbw_bringup.graph import verdict
    from scbw_core.node_common import EXIT_FAILED, EXIT_OK

    codes = {"scbw_recorder": 0, "scbw_supraspinal": 0, "scbw_spinal": -9, "scbw_body": 0}
    assert verdict(codes, ["scbw_spinal"], incomplete=None) == EXIT_OK
    assert "scbw_spinal did not exit by itself" in capsys.readouterr().err
    # not a complete run (the body failed, a stream ends early, the recording is cut): the run fails
    assert verdict(codes, ["scbw_spinal"], incomplete="the body did not finish") == EXIT_FAILED
    assert "the run failed" in capsys.readouterr().err
    # a node that ended with an error by itself fails the run, complete or not
    assert verdict(dict(codes, scbw_spinal=1), [], incomplete=None) == EXIT_FAILED
    assert verdict(dict(codes, scbw_spinal=1, scbw_supraspinal=-9), ["scbw_supraspinal"], incomplete=None) == EXIT_FAILED
    # every node exited 0, but a node's last windows are missing: the run fails, and says why
    assert verdict(dict(codes, scbw_spinal=0), [], incomplete="/scbw/u_desc ends early") == EXIT_FAILED
    assert "incomplete: /scbw/u_desc ends early" in capsys.readouterr().err


def test_a_node_that_ended_itself_in_a_hung_teardown_after_a_complete_run_is_reported_and_does_not_fail_it(capsys):
    from scbw_bringup.graph import verdict
    from scbw_core.node_common import EXIT_FAILED, EXIT_OK, EXIT_TEARDOWN_HUNG

    codes = {"scbw_recorder": 0, "scbw_supraspinal": EXIT_TEARDOWN_HUNG, "scbw_spinal": 0, "scbw_body": 3}
    assert verdict(codes, [], incomplete=None) == EXIT_OK                  # the body fell: still a complete run
    assert "scbw_supraspinal hung in its ROS teardown" in capsys.readouterr().err
    assert verdict(codes, [], incomplete="/scbw/u_desc ends early") == EXIT_FAILED
    err = capsys.readouterr().err
    assert "hung in its ROS teardown" not in err and "incomplete: /scbw/u_desc ends early" in err
    assert verdict(codes, [], incomplete="x", failed="scbw_supraspinal") == EXIT_FAILED
    assert "scbw_supraspinal ended first (ended itself: its ROS teardown outlived" in capsys.readouterr().err


def test_a_recording_is_complete_only_with_every_nodes_last_window_and_the_bodys_last_word(tmp_path):
    from scbw_bringup.graph import run_incomplete

    path = tmp_path / "h.mcap"
    code, out, err = finish(scbw("run", ZERO_G, "--headless", "--duration", 1.0, "--out", path, "--quiet"))
    assert code == 0, err
    messages, truncated, _ = read_messages(path)
    assert not truncated and run_incomplete(messages) is None
    for topic in ("/scbw/u_desc", "/scbw/u_alpha", "/scbw/spinal_state"):
        last = max(i for i, (t, _, _) in enumerate(messages) if t == topic)
        assert topic in run_incomplete(messages[:last] + messages[last + 1:])
    no_status = [m for m in messages if m[0] != "/scbw/status"]
    assert run_incomplete(no_status) == "the body did not finish"


def test_the_runner_stops_waiting_for_a_body_that_does_not_exit_after_the_others_ended(monkeypatch):
    from scbw_bringup import graph

    monkeypatch.setattr(graph, "SHUTDOWN_GRACE_S", 0.3)
    monkeypatch.setattr(graph, "PEER_NOTICE_S", 0.3)
    sleeper = [sys.executable, "-c", "import time; time.sleep(60)"]
    procs = {"scbw_recorder": subprocess.Popen([sys.executable, "-c", "pass"]), "scbw_body": subprocess.Popen(sleeper)}
    failing = {"scbw_spinal": subprocess.Popen([sys.executable, "-c", "raise SystemExit(1)"]),
               "scbw_body": subprocess.Popen(sleeper)}
    try:
        t0 = time.monotonic()
        assert graph._wait_for_end(procs, lambda: False) is None          # the recorder ended well
        assert time.monotonic() - t0 < 10.0
        assert procs["scbw_body"].poll() is None                          # _wait_for_end only waits
        assert graph._wait_for_end(failing, lambda: False) == "scbw_spinal"
    finally:
        for p in [*procs.values(), *failing.values()]:
            p.kill()
            p.wait()


HANGING_TEARDOWN = """
import ctypes, sys, time
from scbw_core import node_common
node_common.TEARDOWN_TRACE_S = 0.3
node_common.TEARDOWN_LIMIT_S = 1.0
HOW = sys.argv[1]

class Slow(node_common.ScbwNode):
    def destroy_node(self):
        if HOW == "slow":
            time.sleep(0.45)                # slow, but done within the limit
        elif HOW == "hung_in_c":
            ctypes.PyDLL(None).sleep(30)    # a C call that holds the GIL: no Python code runs meanwhile
        return super().destroy_node()

sys.exit(node_common.run_node(lambda: Slow("scbw_teardown_probe", []), lambda node, ex: 0))
"""


@pytest.mark.parametrize("how", ["slow", "hung_in_c"])
def test_a_node_whose_teardown_hangs_prints_where_and_ends_itself_at_the_limit(how):
    from scbw_core.node_common import EXIT_OK, EXIT_TEARDOWN_HUNG

    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-c", HANGING_TEARDOWN, how], capture_output=True, text=True, timeout=60)
    took = time.monotonic() - t0
    assert "most recent call first" in r.stderr and "destroy_node" in r.stderr     # where it was stuck
    if how == "slow":
        assert r.returncode == EXIT_OK, r.stderr                                # the limit is not reached
    else:
        assert r.returncode == EXIT_TEARDOWN_HUNG, r.stderr
        assert took < 20.0                                                      # not the 30 s of the hung call
