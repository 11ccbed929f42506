"""`scbw pulse`: send a voluntary pulse (Eqs. 27-28) into a running graph.

    scbw pulse --preset kick|step_over [--at SIM_TIME]
    scbw pulse --leg right --weights w1,...,w9 --duration S [--amplitude A] [--at SIM_TIME]
               [--threshold ANKLE,KNEE,HIP]

The presets are the paper's distributions W_V of Sections 3.2.1 (kicking) and 3.2.2
(stepping over, with its reflex thresholds while the pulse is on), on both legs; their
amplitude (m_PG for the kick, 0.35 m_PG for the step over) and their duration a choice (docs/MODEL.md, C23). Without --at, a preset starts
at the right leg's next swing onset after the spinal node takes it: the node finds it in its own
pattern generator, where u_PG,3 switches on (phase 0.579 in the default, whose epochs are fitted;
0.59 with Table 2's). A custom pulse without --at starts at the spinal node's next window. An --at
that the spinal cord has already computed past is refused. The spinal node answers on
/scbw/status whether it accepted the pulse; this command prints that answer and exits
non-zero on a rejection or when no graph answers.
"""
from __future__ import annotations

import math
import os
import secrets
import sys
import time

PRESETS = {
    # Section 3.2.1: right (swing) leg [0.2 0 0 0 0.2 0 0 0 0], left (stance) leg [0 0 0.4 0 ...]
    "kick": {"W_V": {"right": [0.2, 0, 0, 0, 0.2, 0, 0, 0, 0], "left": [0, 0, 0.4, 0, 0, 0, 0, 0, 0]},
             "duration": 0.15, "theta_th": {},
             # at m_PG the default walk (stage 114's fit) falls within 3.4 s of a kick on flat ground; 0.75-0.85
             # m_PG is absorbed, kicked at 6-13 s, and meets scenarios/kick.toml's ball higher and faster than the
             # ordinary swing (C23)
             "amplitude_over_m_PG": 0.8},
    # Section 3.2.2: right [0.7 0 0.55 0 0.3 0 0 0 0], left [0.2 0 0 0 0.3 0 0 0 0];
    # theta_th of the swing leg [0.35, -0.65, 0.55] while the pulse is on
    "step_over": {"W_V": {"right": [0.7, 0, 0.55, 0, 0.3, 0, 0, 0, 0], "left": [0.2, 0, 0, 0, 0.3, 0, 0, 0, 0]},
                  "duration": 0.25, "theta_th": {"right": [0.35, -0.65, 0.55]},
                  # the fitted walk (C4's activation length scales) makes a unit of u_p strong: at 0.5-0.7 m_PG the
                  # default walk lifts the right toe 50-77 cm and falls on flat ground; 0.3-0.4 m_PG clears
                  # scenarios/step_over.toml's 8-cm box and walks on (C23)
                  "amplitude_over_m_PG": 0.35},
}
WAIT_FOR_GRAPH_S = 20.0


class PulseArgumentError(ValueError):
    pass


def numbers(text: str, n: int, what: str, finite: bool = True) -> list[float]:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    if len(parts) != n:
        raise PulseArgumentError(f"{what}: expected {n} comma-separated numbers, got {len(parts)} ('{text}')")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise PulseArgumentError(f"{what}: expected numbers, got '{text}'") from None
    if finite and not all(math.isfinite(v) for v in vals):
        raise PulseArgumentError(f"{what}: expected finite numbers, got '{text}'")
    return vals


def preset_pulse(preset: str, params, duration: float | None = None, amplitude: float | None = None) -> dict:
    """A preset's W_V, theta_th, duration (s) and amplitude (default its amplitude_over_m_PG x m_PG;
    choice C23) as VoluntaryPulse's fields: for `scbw pulse --preset` and `scbw run --headless
    --pulse` alike."""
    p = PRESETS[preset]
    return {"W_V": p["W_V"], "theta_th": p["theta_th"],
            "duration": p["duration"] if duration is None else duration,
            "amplitude": p["amplitude_over_m_PG"] * params.pattern_generator.m_PG if amplitude is None else amplitude}


def build(args, params):
    """(VoluntaryPulse fields: onset_mode, onset, duration, amplitude, W_V, theta_th) from the command
    line; raises PulseArgumentError."""
    from scbw_spinal.pulse_message import ONSET_AT_TIME, ONSET_NEXT_SWING_RIGHT
    mode = ONSET_AT_TIME
    if args.preset:
        p = preset_pulse(args.preset, params, args.duration, args.amplitude)
        W_V, theta_th, duration, amplitude = p["W_V"], p["theta_th"], p["duration"], p["amplitude"]
        onset = args.at if args.at is not None else -1.0
        if args.at is None:
            mode = ONSET_NEXT_SWING_RIGHT
    else:                                   # check_cli_values has vetted the custom pulse's arguments
        fin = not args.allow_malformed
        W_V = {args.leg: numbers(args.weights, 9, "--weights", fin)}
        theta_th = {args.leg: numbers(args.threshold, 3, "--threshold", fin)} if args.threshold else {}
        duration = args.duration
        amplitude = args.amplitude if args.amplitude is not None else params.pattern_generator.m_PG
        onset = args.at if args.at is not None else -1.0
    return mode, onset, duration, amplitude, W_V, theta_th


def default_pulse_id() -> str:
    """The name of a pulse sent without --id: this process's id and eight random hex digits. The spinal
    node's answer on /scbw/status is matched by that name, so commands sent at once (from one machine or
    several) must not share it; until 2026-12-24 it was the clock's milliseconds, and two commands started
    together could take each other's answers."""
    return f"pulse-{os.getpid()}-{secrets.token_hex(4)}"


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
    pulse_id = args.id or default_pulse_id()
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
        mode, onset, duration, amplitude, W_V, theta_th = build(args, params)
        msg = VoluntaryPulse(id=pulse_id, onset_mode=mode, onset=float(onset), duration=float(duration),
                             amplitude=float(amplitude))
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
    With --allow-malformed, NaN, infinite and non-positive values pass (for the spinal node to
    refuse; a negative --at then means the node's next window, as the message defines it); a leg
    or a list the message cannot carry never does."""
    if not args.preset and (args.leg is None or args.weights is None or args.duration is None):
        raise PulseArgumentError("give --preset kick|step_over, or --leg, --weights and --duration")
    if args.preset:
        given = [f"--{n}" for n in ("leg", "weights", "threshold") if getattr(args, n) is not None]
        if given:
            raise PulseArgumentError(f"--preset {args.preset} sets the legs, weights and thresholds itself; "
                                     f"drop {', '.join(given)} (or give a custom pulse without --preset)")
    if args.leg is not None and args.leg not in ("right", "left"):
        raise PulseArgumentError(f"--leg: expected 'right' or 'left', got '{args.leg}'")
    if args.weights is not None:
        numbers(args.weights, 9, "--weights", not args.allow_malformed)
    if args.threshold is not None:
        numbers(args.threshold, 3, "--threshold", not args.allow_malformed)
    for name in ("duration", "amplitude", "at"):
        v = getattr(args, name)
        if v is not None and not math.isfinite(v) and not args.allow_malformed:
            raise PulseArgumentError(f"--{name}: expected a finite number, got {v}")
    if args.at is not None and args.at < 0 and not args.allow_malformed:
        raise PulseArgumentError(f"--at: expected a simulated time >= 0 s, got {args.at} "
                                 "(without --at a pulse starts at the next window, a preset at the next swing)")
    if args.duration is not None and args.duration <= 0 and not args.allow_malformed:
        raise PulseArgumentError(f"--duration: expected a number of seconds > 0, got {args.duration}")
