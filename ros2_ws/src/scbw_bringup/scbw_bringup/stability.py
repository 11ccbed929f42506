"""Stability of a walk's limit cycle, from twin runs: how much a small perturbation grows per
pattern-generator cycle, an estimate of the largest Floquet multiplier of the periodic orbit the
walk follows.

Method. The pattern generator is a clock (Eq. 13), so a periodic gait repeats with its period
T = 1/f_PG, and the stroboscopic map x_k = x(kT) has the orbit as a fixed point. Two runs of the
same scenario are made; in the second, at the window boundary nearest to `at_cycle` cycles, one
generalised coordinate or rate of the body is changed by eps. Both runs are sampled at whole
cycles (linear interpolation between steps) and the distance between their states is reported
cycle by cycle; the geometric mean of its growth is the multiplier estimate. Above 1 the orbit is
unstable: a run that reaches it leaves it again after about ln(D / d0) / ln(multiplier) cycles,
d0 being how close it came and D the size of a fall.

The state compared is q without the forward position (which grows along the walk) and
qdot x VELOCITY_SCALE, so that angles (rad) and rates (rad/s) weigh alike at walking
frequencies. Usage: scripts/scbw stability SCENARIO [--at-cycle K] [--cycles N] [--eps E].
"""
from __future__ import annotations

import numpy as np

from scbw_body.kinematics import ANKLE, HIP, KNEE, LEG_BASE, LEGS, N_Q, PITCH, X, Z

VELOCITY_SCALE = 0.1          # s: rates enter the state distance as qdot x 0.1 s


def coordinate_names() -> list[str]:
    """Names of the 18 body state entries: the 9 generalised coordinates, then their rates."""
    q = [""] * N_Q
    q[X], q[Z], q[PITCH] = "hip_x", "hip_z", "trunk_pitch"
    for leg, b in zip(LEGS, LEG_BASE):
        for joint, j in (("hip", HIP), ("knee", KNEE), ("ankle", ANKLE)):
            q[b + j] = f"{leg}_{joint}"
    return q + [f"{n}_rate" for n in q]


def _strobe(arrays: dict, dt: float, times) -> np.ndarray:
    """The compared state (n_times, 17) at the given times, interpolated; rows after the end
    of the run are NaN."""
    y = np.concatenate([arrays["q"][:, 1:], VELOCITY_SCALE * arrays["qd"]], axis=1)
    out = np.full((len(times), y.shape[1]), np.nan)
    for r, t in enumerate(times):
        x = t / dt
        i = int(np.floor(x))
        if i + 1 < len(y):
            w = x - i
            out[r] = (1.0 - w) * y[i] + w * y[i + 1]
    return out


def growth_per_cycle(deviation) -> float | None:
    """Geometric mean growth per cycle of a deviation sampled once per cycle: (d_j / d_i)^(1/(j-i))
    between the first and the last positive sample i < j; None without two positive samples."""
    idx = [k for k, v in enumerate(deviation) if v > 0.0 and np.isfinite(v)]
    if len(idx) < 2:
        return None
    i, j = idx[0], idx[-1]
    return float((deviation[j] / deviation[i]) ** (1.0 / (j - i)))


def _run(params, switch_step: int, end_s: float, index: int | None, eps: float):
    from .headless import Simulation

    sim = Simulation(params, keep_muscles=False)
    try:
        sim.run(switch_step * sim.dt)
        if index is not None and not sim.fell:
            y = np.array(sim.body.body.read_flat())
            y[index] += eps
            sim.body.body.reset(y[:N_Q], y[N_Q:])
        if not sim.fell:
            sim.run(end_s - sim.t)
        return sim.rec.arrays(), sim.fall_time
    finally:
        sim.close()


def perturbation_growth(params, at_cycle: int = 3, cycles: int = 5, eps: float = 1e-5,
                        coordinate: str = "trunk_pitch_rate") -> dict:
    """Twin-run estimate of the walk's largest Floquet multiplier (see the module docstring).

    Returns {"coordinate", "eps", "perturbed_at_s" (None when the reference fell before),
    "deviation": [distance at cycles at_cycle + 1 .. at_cycle + cycles, before either run fell],
    "multiplier": growth_per_cycle(deviation), "fall_s": [reference, perturbed]}."""
    names = coordinate_names()
    if coordinate not in names:
        raise ValueError(f"unknown coordinate '{coordinate}'; expected one of {', '.join(names)}")
    if at_cycle < 1 or cycles < 2:
        raise ValueError("at_cycle must be >= 1 and cycles >= 2")
    from scbw_core.delay_line import window_steps

    dt = params.simulation.dt
    T = 1.0 / params.pattern_generator.f_PG
    N = window_steps(params)
    switch_step = int(round(at_cycle * T / dt / N)) * N
    times = [k * T for k in range(at_cycle + 1, at_cycle + cycles + 1)]
    end_s = times[-1] + 2 * dt
    ref, fall_ref = _run(params, switch_step, end_s, None, 0.0)
    per, fall_per = _run(params, switch_step, end_s, names.index(coordinate), eps)
    first_fall = min((f for f in (fall_ref, fall_per) if f is not None), default=np.inf)
    standing = [t for t in times if t < first_fall]
    d = np.linalg.norm(_strobe(ref, dt, standing) - _strobe(per, dt, standing), axis=1) if standing else []
    d = [float(v) for v in d if np.isfinite(v)]
    perturbed_at = switch_step * dt if fall_ref is None or fall_ref > switch_step * dt else None
    return {"coordinate": coordinate, "eps": eps, "perturbed_at_s": perturbed_at, "deviation": d,
            "multiplier": growth_per_cycle(d), "fall_s": [fall_ref, fall_per]}
