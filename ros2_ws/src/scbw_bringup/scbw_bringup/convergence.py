"""How a walk converges with the physics step (numerical soundness; docs/MODEL.md, choice C17).

Two readings. `hip_differences`: the same scenario is run at dt, dt/2, dt/4, ... from Appendix C's
start, and the hip's position (x, z) is compared between consecutive steps at a few instants. Read
with care past a few tenths of a second: the walk's limit cycle is unstable (scbw stability: a small
change grows by about 1.5 per cycle), so a difference of one step's size, once made, grows with the
walk, and the differences then read how much the walk amplifies it as well as the step's own error.

`local_step_error`, the reading tests/test_gait.py's integration test asks for: from states along
the settled walk, copies of one state are run a short while at dt, dt/2, dt/4
(`Simulation.coarsened`), too short for the walk to amplify anything, and the hip's differences give
the observed order of accuracy, log2 of how much each halving shrinks their RMS (Roache's
grid-convergence reading). It is 1 for a first-order scheme, which this one is: the muscle, lock
and ground forces are computed at the start of each step and held over it, and Eq. 29's contact
onsets move by up to a step.
Usage: scripts/scbw convergence SCENARIO [--duration S] [--halvings N] [--json FILE]
       scripts/scbw convergence SCENARIO --local [--settle S] [--points N] [--horizon S] [--halvings N].
"""
from __future__ import annotations

import numpy as np

LAST_SAMPLE_BEFORE_END_S = 1e-3   # s: the last instant compared lies this far before the end of the runs
SAMPLES = 4                       # instants compared, at quarters of the duration

# local_step_error and the integration test (choice C17)
SETTLE_S = 3.0                    # s: the walk first settles from Appendix C's start (about four cycles)
POINTS = 16                       # start states, spread over one pattern-generator cycle after SETTLE_S
HORIZON_S = 0.1                   # s: how long each copy runs; the walk amplifies a difference by about 1.5
                                  # per 0.77-s cycle (scbw stability), so over 0.1 s by about 5 %
ORDER_MIN = 0.75                  # the observed order the test asks: each halving shrinks the RMS
                                  # difference by 40 % or more (a first-order scheme: 50 %)
RMS_MAX_M = 5e-4                  # m: the RMS hip difference between dt and dt/2 after HORIZON_S the test
                                  # allows (the hip moves about 0.13 m in that time)


def sample_times(duration: float) -> list[float]:
    """The instants compared (s): quarters of `duration`, the last LAST_SAMPLE_BEFORE_END_S early
    (for 1 s: 0.25, 0.5, 0.75, 0.999)."""
    t = [duration * k / SAMPLES for k in range(1, SAMPLES + 1)]
    t[-1] -= LAST_SAMPLE_BEFORE_END_S
    return t


def hip_differences(params, duration: float = 1.0, halvings: int = 2) -> dict:
    """Run `params` for `duration` s at dt / 2^k, k = 0 .. halvings, and compare the hip's (x, z).

    Returns {"dt_s": [dt, dt/2, ...], "times_s": sample_times(duration), "fall_s": [per run],
    "max_m": [per halving, the largest |difference| of x or z over the instants (m)],
    "by_time_m": [per halving, per instant, the larger of |dx| and |dz| (m)]}. A run that falls
    before an instant leaves NaN there."""
    from .headless import Simulation

    if duration <= 0 or halvings < 1:
        raise ValueError("duration must be > 0 and halvings >= 1")
    dt0 = params.simulation.dt
    dts = [dt0 / 2 ** k for k in range(halvings + 1)]
    times = sample_times(duration)
    hips, falls = [], []
    for dt in dts:
        sim = Simulation(params.with_values({"simulation.dt": dt}, origin="convergence: the step halved"),
                         keep_muscles=False)
        try:
            sim.run(duration)
            q = sim.rec.arrays()["q"]
            falls.append(sim.fall_time)
        finally:
            sim.close()
        rows = [int(round(t / dt)) for t in times]
        hips.append(np.array([q[r, :2] if r < len(q) else (np.nan, np.nan) for r in rows]))
    by_time = [np.max(np.abs(a - b), axis=1) for a, b in zip(hips, hips[1:])]
    return {"dt_s": dts, "times_s": times, "fall_s": falls,
            "max_m": [float(np.max(d)) for d in by_time],
            "by_time_m": [[float(v) for v in d] for d in by_time]}


def local_converges(r: dict) -> bool:
    """tests/test_gait.py's criterion on a local_step_error result: every start measured, the RMS
    hip difference between dt and dt/2 below RMS_MAX_M, and each observed order above ORDER_MIN."""
    measured = len(r["starts_s"]) == r["points"] and all(np.isfinite(v) for v in r["rms_m"])
    return bool(measured and r["rms_m"][0] < RMS_MAX_M and r["observed_order"]
                and min(r["observed_order"]) > ORDER_MIN)


def local_step_error(params, settle_s: float = SETTLE_S, points: int = POINTS, horizon_s: float = HORIZON_S,
                     halvings: int = 2) -> dict:
    """The step's own error along the settled walk (choice C17). A reference run at dt / 2^halvings
    is stopped at `points` instants spread over one pattern-generator cycle from `settle_s` (each
    a whole number of steps dt); from each, copies of its state (Simulation.coarsened) run
    `horizon_s` at dt, dt/2, ..., dt / 2^halvings, and the hip's (x, z) at the end is compared
    between consecutive steps.

    Returns {"dt_s", "starts_s" (the instants reached before the reference fell), "points",
    "horizon_s", "by_start_m": [per halving, per start, the larger of |dx| and |dz| (m); NaN where a
    copy fell], "rms_m": [per halving, RMS over the starts], "max_m": [per halving],
    "observed_order": [log2 of rms_m[k] / rms_m[k + 1], per consecutive pair], "fall_s": the
    reference's fall time or None}."""
    from .headless import Simulation

    if settle_s < 0 or points < 1 or horizon_s <= 0 or halvings < 1:
        raise ValueError("settle_s must be >= 0, points >= 1, horizon_s > 0 and halvings >= 1")
    dt0 = params.simulation.dt
    r_max = 2 ** halvings
    dts = [dt0 / 2 ** k for k in range(halvings + 1)]
    period = 1.0 / params.pattern_generator.f_PG
    coarse_steps = [int(round((settle_s + j * period / points) / dt0)) for j in range(points)]
    ref = Simulation(params.with_values({"simulation.dt": dts[-1]}, origin="convergence: the finest step"),
                     keep_muscles=False)
    starts, hips = [], []
    try:
        for k_start in coarse_steps:
            ref.run((k_start * r_max - ref.body.step) * ref.dt)
            if ref.fell:
                break
            starts.append(k_start * dt0)
            row = []
            for k in range(halvings + 1):
                copy = ref.coarsened(2 ** (halvings - k))
                try:
                    copy.run(horizon_s)
                    row.append((np.nan, np.nan) if copy.fell else copy.body.body.read()[0][:2])
                finally:
                    copy.close()
            hips.append(np.array(row, dtype=float))
        fall = ref.fall_time
    finally:
        ref.close()
    h = np.array(hips).reshape(len(hips), halvings + 1, 2)
    by_start = np.max(np.abs(np.diff(h, axis=1)), axis=2).T if len(hips) else np.zeros((halvings, 0))
    rms = [float(np.sqrt(np.mean(d ** 2))) if d.size else float("nan") for d in by_start]
    order = [float(np.log2(a / b)) if np.isfinite(a) and np.isfinite(b) and a > 0 and b > 0 else float("nan")
             for a, b in zip(rms, rms[1:])]
    return {"dt_s": dts, "starts_s": starts, "points": points, "horizon_s": horizon_s,
            "by_start_m": [[float(v) for v in d] for d in by_start], "rms_m": rms,
            "max_m": [float(np.max(d)) if d.size else float("nan") for d in by_start],
            "observed_order": order, "fall_s": fall}
