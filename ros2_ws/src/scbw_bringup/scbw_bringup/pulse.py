"""`scbw pulse`: send a voluntary pulse (Eqs. 27-28) into a running graph.

    scbw pulse --preset kick|step_over [--at SIM_TIME]
    scbw pulse --leg right --weights w1,...,w9 --duration S [--amplitude A] [--at SIM_TIME]
               [--threshold ANKLE,KNEE,HIP]

The presets are the paper's distributions W_V of Sections 3.2.1 (kicking) and 3.2.2
(stepping over, with its reflex thresholds while the pulse is on), on both legs; their
amplitude is m_PG and their duration a choice (docs/MODEL.md, C23). Without --at, a preset starts
at the right leg's next swing onset, where u_PG,3 switches on in the scenario's pattern generator
(phase 0.562 in the default, whose epochs are fitted; 0.59 with Table 2's), a custom pulse at the
spinal node's next window. A scenario whose phase restarts at touch-down (addition A2) needs --at. The spinal node answers on
/scbw/status whether it accepted the pulse; this command prints that answer and exits
non-zero on a rejection or when no graph answers.
"""
from __future__ import annotations

import math
import sys
import time

PRESETS = {
    # Section 3.2.1: right (swing) leg [0.2 0 0 0 0.2 0 0 0 0], left (stance) leg [0 0 0.4 0 ...]
    "kick": {"W_V": {"right": [0.2, 0, 0, 0, 0.2, 0, 0, 0, 0], "left": [0, 0, 0.4, 0, 0, 0, 0, 0, 0]},
             "duration": 0.15, "theta_th": {}},
    # Section 3.2.2: right [0.7 0 0.55 0 0.3 0 0 0 0], left [0.2 0 0 0 0.3 0 0 0 0];
    # theta_th of the swing leg [0.35, -0.65, 0.55] while the pulse is on
    "step_over": {"W_V": {"right": [0.7, 0, 0.55, 0, 0.3, 0, 0, 0, 0], "left": [0.2, 0, 0, 0, 0.3, 0, 0, 0, 0]},
                  "duration": 0.25, "theta_th": {"right": [0.35, -0.65, 0.55]}},
}
SWING_PULSE = 2              # u_PG,3 (IP, BFS, TA, RF: swing flexion): its onset begins the swing
# simulated time a preset's onset lies ahead of the graph's clock, for the message to reach the spinal
# node before its onset: at the graph's 3-5 x real time, 10-17 ms of wall time
PRESET_LEAD_S = 0.05
WAIT_FOR_GRAPH_S = 20.0


class PulseArgumentError(ValueError):
    pass


def numbers(text: str, n: int, what: str) -> list[float]:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    if len(parts) != n:
        raise PulseArgumentError(f"{what}: expected {n} comma-separated numbers, got {len(parts)} ('{text}')")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise PulseArgumentError(f"{what}: expected numbers, got '{text}'") from None
    return vals


def next_swing_onset(params, t_now: float, leg: int = 0) -> float:
    """The first time (s) after t_now + PRESET_LEAD_S at which u_PG,3 switches on in a leg
    (0 right, 1 left) of the scenario's pattern generator (Eq. 13). Raises PulseArgumentError when
    the phase restarts at touch-down (addition A2): the running graph's phase is then not the clock's."""
    from scbw_spinal.pattern_generator import PatternGenerator
    if params.pattern_generator.reset_on_contact:
        raise PulseArgumentError("the scenario's pattern generator restarts its phase at touch-down "
                                 "(pattern_generator.reset_on_contact, addition A2), so the swing onset cannot be "
                                 "read from the clock: give --at SIM_TIME")
    pg = PatternGenerator(params)
    t0 = t_now + PRESET_LEAD_S
    s_now = float(pg.phase([t0])[0, leg])
    dphase = (pg.onset_phase(SWING_PULSE) - s_now) % 1.0
    return t0 + dphase / pg.f_PG


def build(args, params, t_now: float):
    """(VoluntaryPulse fields) from the command line; raises PulseArgumentError."""
    if args.preset:
        p = PRESETS[args.preset]
        W_V, theta_th = p["W_V"], p["theta_th"]
        duration = args.duration if args.duration is not None else p["duration"]
        amplitude = args.amplitude if args.amplitude is not None else params.pattern_generator.m_PG
        onset = args.at if args.at is not None else next_swing_onset(params, t_now)
    else:                                   # check_cli_values has vetted the custom pulse's arguments
        W_V = {args.leg: numbers(args.weights, 9, "--weights")}
        theta_th = {args.leg: numbers(args.threshold, 3, "--threshold")} if args.threshold else {}
        duration = args.duration
        amplitude = args.amplitude if args.amplitude is not None else params.pattern_generator.m_PG
        onset = args.at if args.at is not None else -1.0
    return onset, duration, amplitude, W_V, theta_th


def send(args, params) -> int:
    import rclpy
    from rosgraph_msgs.msg import Clock
    from scbw_msgs.msg import RunStatus, VoluntaryPulse
    from scbw_core.node_common import QOS_LATEST, QOS_STATUS, QOS_STREAM
    from scbw_spinal.pulse_message import MUSCLE_FIELDS

    rclpy.init()
    node = rclpy.create_node("scbw_pulse")
    latest = {}
    answers = []
    node.create_subscription(Clock, "/clock", lambda m: latest.__setitem__("t", m.clock.sec + 1e-9 * m.clock.nanosec),
                             QOS_LATEST)
    pub = node.create_publisher(VoluntaryPulse, "/scbw/voluntary_pulse", QOS_STREAM)
    pulse_id = args.id or f"pulse-{int(time.time() * 1000) % 100000}"
    node.create_subscription(RunStatus, "/scbw/status",
                             lambda m: answers.append(m) if f"'{pulse_id}'" in m.message else None, QOS_STATUS)
    def spinal_matched() -> bool:
        """The spinal node subscribes, and every subscriber in the graph is matched to us."""
        subs = node.get_subscriptions_info_by_topic("/scbw/voluntary_pulse")
        return (any(s.node_name == "scbw_spinal" for s in subs)
                and pub.get_subscription_count() >= len(subs))

    try:
        t0 = time.monotonic()
        while ("t" not in latest or not spinal_matched()) and time.monotonic() - t0 < WAIT_FOR_GRAPH_S:
            rclpy.spin_once(node, timeout_sec=0.05)
        if "t" not in latest or not spinal_matched():
            print("scbw pulse: error: no running graph answered (no /clock, or no scbw_spinal node "
                  "subscribing to /scbw/voluntary_pulse)", file=sys.stderr)
            return 1
        onset, duration, amplitude, W_V, theta_th = build(args, params, latest["t"])
        msg = VoluntaryPulse(id=pulse_id, onset=float(onset), duration=float(duration), amplitude=float(amplitude))
        t = latest["t"]
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9)) % 1_000_000_000
        for leg, w in W_V.items():
            setattr(msg, f"{leg}_active", True)
            for m, v in zip(MUSCLE_FIELDS, w):
                setattr(getattr(msg, f"{leg}_weights"), m, float(v))
        for leg, th in theta_th.items():
            setattr(msg, f"{leg}_threshold_override", True)
            j = getattr(msg, f"{leg}_threshold")
            j.ankle, j.knee, j.hip = th
        pub.publish(msg)
        t0 = time.monotonic()
        while not answers and time.monotonic() - t0 < 5.0:
            rclpy.spin_once(node, timeout_sec=0.05)
        if not answers:
            print(f"scbw pulse: sent {pulse_id} at t = {t:.3f} s; the spinal node did not answer", file=sys.stderr)
            return 1
        a = answers[0]
        ok = a.state == a.PULSE_ACCEPTED
        print(f"scbw pulse: {'accepted' if ok else 'REJECTED'} by {a.node} at t = {a.step * params.simulation.dt:.3f} s: "
              f"{a.message}", file=sys.stderr)
        return 0 if ok else 1
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


def check_cli_values(args) -> None:
    """Every check of the command line, before any ROS node starts; raises PulseArgumentError.
    With --allow-malformed, NaN and non-positive values pass (for the spinal node to refuse);
    a leg or a list the message cannot carry never does."""
    if not args.preset and (args.leg is None or args.weights is None or args.duration is None):
        raise PulseArgumentError("give --preset kick|step_over, or --leg, --weights and --duration")
    if args.leg is not None and args.leg not in ("right", "left"):
        raise PulseArgumentError(f"--leg: expected 'right' or 'left', got '{args.leg}'")
    if args.weights is not None:
        numbers(args.weights, 9, "--weights")
    if args.threshold is not None:
        numbers(args.threshold, 3, "--threshold")
    for name in ("duration", "amplitude", "at"):
        v = getattr(args, name)
        if v is not None and not math.isfinite(v) and not args.allow_malformed:
            raise PulseArgumentError(f"--{name}: expected a finite number, got {v}")
    if args.duration is not None and args.duration <= 0 and not args.allow_malformed:
        raise PulseArgumentError(f"--duration: expected a number of seconds > 0, got {args.duration}")
