"""Headless runs: progress lines and the run summary."""
from __future__ import annotations

import sys

from scbw_body.body_model import LEG_JOINTS_IN_Q
from scbw_body.ground import contact_signal

from . import gait
from .headless import Simulation


def summary_of(sim: Simulation) -> dict:
    """The run summary (README: summary keys) of a finished Simulation."""
    a = sim.rec.arrays()
    q = a["q"]
    theta = q[:, LEG_JOINTS_IN_Q].reshape(-1, 2, 3)
    fy = a["grf_y"]
    R_t = contact_signal(fy[:, 0::2], fy[:, 1::2])
    s = {"scenario": sim.params.scenario_name}
    s.update(gait.summarise(sim.dt, q, theta, R_t, sim.fell, sim.fall_time))
    s["diverged"] = sim.diverged
    wall = getattr(sim, "wall_time", None)
    s["wall_time_s"] = wall
    s["real_time_factor"] = (s["sim_duration_s"] / wall) if wall else None
    return s


def progress_line(t: float, wall: float, sim: Simulation, out=sys.stderr) -> None:
    q = sim.rec.q
    x_now = q[-1][-1, 0]
    speed = x_now / t if t > 0 else 0.0
    print(f"  t = {t:6.1f} s   distance {x_now:6.2f} m   mean speed {speed:5.2f} m/s   "
          f"{t / wall:5.1f}x real time", file=out, flush=True)


def run_headless(params, duration: float, progress: bool = True) -> dict:
    sim = Simulation(params, keep_muscles=False)
    try:
        if progress:
            print(f"scbw: {params.scenario_name}, {duration:g} s simulated, headless", file=sys.stderr)
        sim.run(duration, progress=progress_line if progress else None)
        s = summary_of(sim)
        if progress and s["fell"]:
            print(f"scbw: the body fell at t = {s['fall_time_s']:.3f} s (trunk COM below "
                  f"{params.simulation.fall_height} m); run ended", file=sys.stderr)
        return s
    finally:
        sim.close()
