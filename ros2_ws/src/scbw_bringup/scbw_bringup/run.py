"""Headless runs: progress lines and the run summary."""
from __future__ import annotations

import sys
import time

from scbw_body.body_model import end_message
from scbw_body.kinematics import leg_angles
from scbw_body.ground import contact_signal

from . import gait
from .headless import Simulation


def run_summary(scenario: str, dt: float, q, grf_y, fell: bool, fall_time, diverged: bool, wall) -> dict:
    """The run summary (README: summary keys) from a run's samples, however they were obtained
    (a headless run's arrays or a recording)."""
    theta = leg_angles(q)
    R_t = contact_signal(grf_y[:, 0::2], grf_y[:, 1::2])
    heel = (grf_y[:, 0::2] > 0.0).astype(float)
    s = {"scenario": scenario}
    s.update(gait.summarise(dt, q, theta, R_t, heel, fell, fall_time))
    s["diverged"] = bool(diverged)
    s["wall_time_s"] = wall
    s["real_time_factor"] = (s["sim_duration_s"] / wall) if wall else None
    return s


def summary_of(sim: Simulation, arrays: dict | None = None) -> dict:
    """The run summary of a finished headless Simulation; `arrays`: its sim.rec.arrays(), if
    the caller has them already (they are concatenated afresh otherwise)."""
    a = sim.rec.arrays() if arrays is None else arrays
    return run_summary(sim.params.scenario_name, sim.dt, a["q"], a["grf_y"], sim.fell, sim.fall_time, sim.diverged,
                       getattr(sim, "wall_time", None))


def progress_line(t: float, wall: float, sim: Simulation, out=sys.stderr) -> None:
    q = sim.rec.q
    x_now = q[-1][-1, 0]
    speed = x_now / t if t > 0 else 0.0
    print(f"  t = {t:6.1f} s   distance {x_now:6.2f} m   mean speed {speed:5.2f} m/s   "
          f"{t / wall:5.1f}x real time", file=out, flush=True)


WARM_UP_S = 0.1      # simulated time of the throwaway run that compiles (or loads) the per-step functions


def warm_up(params) -> None:
    """numba compiles the per-step functions at their first call, or loads them from its cache
    (scbw_core.jit): a throwaway run of WARM_UP_S makes that happen before a run's wall time
    starts, so the summary's real-time factor is the stepping's (as `scbw bench` measures it)."""
    sim = Simulation(params, keep_muscles=False)
    try:
        sim.run(WARM_UP_S)
    finally:
        sim.close()


def add_preset_pulse(sim: Simulation, preset: str) -> dict:
    """A voluntary pulse preset (scbw_bringup.pulse.PRESETS: Sections 3.2.1-3.2.2, choice C23) into
    a headless run, at the right leg's first swing onset (u_PG,3 on) from the run's present time on,
    as the spinal node places `scbw pulse --preset` in the graph. Returns what the summary lists."""
    from scbw_spinal.pulse_message import swing_onset
    from scbw_spinal.voluntary import VoluntaryPulse
    from .pulse import preset_pulse
    p = preset_pulse(preset, sim.params)
    onset = swing_onset(sim.spinal, 0, sim.t)
    sim.spinal.add_pulse(VoluntaryPulse(onset=onset, **p))
    return {"preset": preset, "from_t_s": sim.t, "onset_s": onset, "duration_s": p["duration"]}


def run_headless(params, duration: float, progress: bool = True, out=None, changes=(), pulses=()) -> dict:
    """A headless run; with `out`, its MCAP recording (the graph's topics, byte for byte).
    `changes`: (t, {"section.key": value, ...}) pairs, in time order: at t (s) the run goes on with
    those values (Simulation.changed); `pulses`: (t, preset) pairs: from t (s) on, the preset's
    voluntary pulse at the right leg's next swing onset (add_preset_pulse). The summary and the
    recording's metadata list both."""
    changes = [(float(t), dict(values)) for t, values in changes]
    listed = [{"t_s": t, "values": values} for t, values in changes]
    events = sorted([(t, 0, "change", values) for t, values in changes]
                    + [(float(t), 1, "pulse", preset) for t, preset in pulses], key=lambda e: (e[0], e[1]))
    placed = []
    t0 = time.perf_counter()
    warm_up(params)                         # before the recording opens: nothing to clean up
    if progress and time.perf_counter() - t0 > 2.0:
        print(f"scbw: compiled the model's per-step functions in {time.perf_counter() - t0:.0f} s (once per machine "
              "and source; not counted in the run's wall time)", file=sys.stderr)
    recorder = None
    if out is not None:
        from scbw_core.recording import McapRecorder
        recorder = McapRecorder(out, library="scbw headless")
        recorder.metadata("scbw", {"scenario": params.scenario_name, "description": params.description,
                                   "source_files": list(params.source_files), "params": params.as_dict(),
                                   **({"changes": listed} if listed else {}),
                                   **({"pulses": [{"t_s": float(t), "preset": p} for t, p in pulses]} if pulses else {})})
    sim = Simulation(params, keep_muscles=False, recorder=recorder)
    try:
        if progress:
            print(f"scbw: {params.scenario_name}, {duration:g} s simulated, headless", file=sys.stderr)
        sim.final_step = int(round(duration / sim.dt))
        shown = progress_line if progress else None
        wall = 0.0
        for t, _, kind, what in events:
            sim.run(t - sim.t, progress=shown)
            wall += sim.wall_time
            if sim.fell:
                break
            if kind == "pulse":
                placed.append(add_preset_pulse(sim, what))
                if progress:
                    print(f"scbw: t = {sim.t:.3f} s: {what} pulse at {placed[-1]['onset_s']:.4f} s (the right leg's "
                          f"swing onset)", file=sys.stderr)
                continue
            if sim.spinal.voluntary_pending:            # cli.run_pulses keeps changes clear of pulses
                from scbw_core.params import ParamError
                raise ParamError(f"the change at t = {t:g} s comes while a voluntary pulse is on its way; move one")
            sim = sim.changed(what, origin=f"the change at t = {t:g} s")
            if progress:
                print(f"scbw: t = {sim.t:.3f} s: " + ", ".join(f"{k} = {v:g}" for k, v in what.items()),
                      file=sys.stderr)
        if not sim.fell:
            sim.run(duration - sim.t, progress=shown)
            wall += sim.wall_time
        sim.wall_time = wall                    # the whole run's, for the summary's real-time factor
        s = summary_of(sim)
        if listed:
            s["changes"] = listed
        if pulses:
            s["pulses"] = placed
        ball = sim.body.ball
        if ball.enabled:                        # Section 3.2.1's ball (choice C29): when the right toe kicked it
            s["ball_kick_s"] = None if ball.kick_step is None else ball.kick_step * sim.dt
        if progress and s["fell"]:
            print(f"scbw: the body fell at t = {s['fall_time_s']:.3f} s (trunk COM below "
                  f"{params.simulation.fall_height} m); run ended", file=sys.stderr)
        return s
    finally:
        sim.close()
        if recorder is not None:
            _record_final_status(recorder, sim)
            recorder.close()


def _record_final_status(recorder, sim) -> None:
    """The body's last status, as the body node publishes it."""
    from rclpy.serialization import serialize_message
    from scbw_msgs.msg import RunStatus

    st = RunStatus(node="scbw_body", step=sim.body.step)
    t = sim.body.step * round(sim.dt * 1e9)
    st.header.stamp.sec, st.header.stamp.nanosec = t // 1_000_000_000, t % 1_000_000_000
    st.state = RunStatus.FELL if sim.fell else RunStatus.FINISHED
    st.message = end_message(sim.fall_time if sim.fell else None, sim.diverged, sim.t)
    recorder.write("/scbw/status", serialize_message(st), t)
