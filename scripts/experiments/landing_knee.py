#!/usr/bin/env python3
"""A counterfactual outside the model: land the right knee flexed and at rest, and see what loading does to it.

Eq. 1's lock (theta_max = 0, Appendix C) is shared by both knees in the model. This experiment moves the
right knee's lock alone to --lock-angle (rad, flexion negative) from --lock-from (s) in that leg's swing, so the
swing knee's extension ends there, flexed, and releases it (back to 0) at the end of the first window in which
the right heel carries load. Other values change at their times (--change T KEY=V, as `scbw run --change`).
It prints the right knee, ankle and ground reaction around that heel strike, the knee's flexion after
contact (gait_features.early_knee_bending) over the first 200 ms, and when the toe comes down.

A right-leg-only lock is not part of the model, so the experiment runs on a copy of ros2_ws/src in a temporary
directory with one line of scbw_body/body_model.py changed (the left knee's lock kept at 0); nothing in the
working tree changes. docs/MODEL.md, Findings, "The knee in its lock", "A knee landed flexed and at rest".

    .venv/bin/python scripts/experiments/landing_knee.py normal_walking --lock-angle -0.1 --lock-from 5.9 \\
        --change 5.936 "cerebrocerebellum.W_C[3]=0" --change 5.936 "pattern_generator.W_PG[4][3]=0"
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BODY = Path("ros2_ws/src/scbw_body/scbw_body/body_model.py")
SHARED_LOCK = "coeffs[TH_MIN], coeffs[TH_MAX])"
RIGHT_LOCK = "coeffs[TH_MIN], coeffs[TH_MAX] if leg == 0 else 0.0)"   # leg 0 is the right leg
TIMES_MS = (-60, -40, -20, 0, 10, 20, 40, 60, 80, 100, 150, 200)
WINDOW_S = 0.2          # s after the strike over which the knee's flexion after contact is read
COPY_ENV = "SCBW_LANDING_KNEE_COPY"


def patched_copy() -> Path:
    """A temporary project root whose packages have the right-leg-only lock (params and scenarios linked)."""
    top = Path(tempfile.mkdtemp(prefix="scbw_landing_knee_"))
    shutil.copytree(ROOT / "ros2_ws" / "src", top / "ros2_ws" / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "build", "install", "log"))
    for name in ("params", "scenarios"):
        (top / name).symlink_to(ROOT / name)
    body = top / BODY
    text = body.read_text()
    if text.count(SHARED_LOCK) != 1:
        sys.exit(f"landing_knee: {BODY}: the knee-lock line '{SHARED_LOCK}' is not there once; "
                 "update this experiment to the body model")
    body.write_text(text.replace(SHARED_LOCK, RIGHT_LOCK))
    return top


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--lock-angle", type=float, default=-0.1, help="rad, the right knee's lock in late swing "
                    "(flexion negative; 0 leaves the lock where it is)")
    ap.add_argument("--lock-from", type=float, required=True, help="s, in the right leg's swing, while the knee "
                    "is more flexed than --lock-angle")
    ap.add_argument("--change", nargs=2, action="append", default=[], metavar=("T", "KEY=V"))
    ap.add_argument("--until", type=float, default=None, help="s, end of the run (default: --lock-from + 0.6)")
    args = ap.parse_args(argv)
    if os.environ.get(COPY_ENV) is None:
        top = patched_copy()
        try:
            env = dict(os.environ, **{COPY_ENV: str(top), "NUMBA_CACHE_DIR": str(top / "numba"),
                                      "PYTHONPATH": os.pathsep.join(str(p) for p in
                                                                    sorted((top / "ros2_ws" / "src").glob("scbw_*")))})
            return subprocess.call([sys.executable, __file__, *(argv if argv is not None else sys.argv[1:])], env=env)
        finally:
            shutil.rmtree(top, ignore_errors=True)
    return experiment(args)


def first_landing(heel_y, first: int):
    """The first sample from `first` on at which the right heel carries load after a sample at which it did not
    (a landing, not a heel already down), or None."""
    down = heel_y[first:] > 0
    k = np.flatnonzero(down[1:] & ~down[:-1])
    return None if k.size == 0 else first + int(k[0]) + 1


def experiment(args) -> int:
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics, leg_angles
    from scbw_bringup import gait_features as gf
    from scbw_bringup.cli import run_changes
    from scbw_bringup.headless import Simulation
    from scbw_bringup.knee_loading import knee_loading
    from scbw_core.params import ParamError, load_scenario

    until = args.until if args.until is not None else args.lock_from + 0.6
    try:
        params = load_scenario(args.scenario)
        if not 0.0 < args.lock_from < until:
            raise ParamError(f"--lock-from: expected a time in seconds between 0 and the run's end ({until:g} s), "
                             f"got {args.lock_from:g}")
        if not args.lock_angle <= 0.0:
            raise ParamError(f"--lock-angle: expected a flexed angle in rad (<= 0), got {args.lock_angle:g}")
        events = run_changes(args, params, until, origin="--change")
    except ParamError as e:
        print(f"landing_knee: {e}", file=sys.stderr)
        return 2
    moved = args.lock_angle != 0.0
    if moved:
        events.append((args.lock_from, {"knee_lock.theta_max": args.lock_angle}))
    events.sort(key=lambda e: e[0])
    dt = params.simulation.dt
    first = int(round(args.lock_from / dt))
    sim, now = Simulation(params), 0.0
    for t, values in events:
        sim.run(t - now)
        now = t
        if moved and t == args.lock_from:
            knee_now = leg_angles(sim.rec.arrays()["q"][-1:])[0, 0, 1]
            if knee_now >= args.lock_angle:
                sim.close()
                print(f"landing_knee: at --lock-from {t:g} s the right knee is at {np.degrees(knee_now):+.1f} deg, "
                      f"not more flexed than --lock-angle ({np.degrees(args.lock_angle):+.1f} deg): choose a time "
                      "in that leg's swing", file=sys.stderr)
                return 2
        sim = sim.changed(values, origin=f"landing_knee at {t:g} s")
    released, strike = None, None
    end = until
    while now < end - 1e-9:
        sim.run(sim.N * dt)
        now += sim.N * dt
        if strike is None:
            strike = first_landing(np.concatenate(sim.rec.grf_y)[:, 0], first)   # the heel's load so far
            if strike is not None:
                end = max(until, strike * dt + TIMES_MS[-1] / 1000 + dt)    # the rows after the strike are run
                if moved:
                    sim = sim.changed({"knee_lock.theta_max": 0.0}, origin="landing_knee: the lock released")
                    released = now
    a, weight = sim.rec.arrays(), sim.weight
    sim.close()
    if strike is None:
        print(f"landing_knee: the right heel did not land between {args.lock_from:g} and {until:g} s", file=sys.stderr)
        return 1
    s = strike
    theta = leg_angles(a["q"])
    knee, ankle = np.degrees(theta[:, 0, 1]), np.degrees(theta[:, 0, 0])
    heel_y, toe_y = a["grf_y"][:, 0], a["grf_y"][:, 1]
    toe = s + int(np.flatnonzero(toe_y[s:] > 0)[0]) if (toe_y[s:] > 0).any() else None
    print(f"right heel strike at {s * dt:.3f} s; the lock "
          + (f"released at {released:.3f} s" if released is not None else "as in the model"))
    anth = from_params(params)
    ahead = knee_loading(PlanarKinematics(anth), a["q"], a["qd"], a["grf_x"], a["grf_y"],
                         weight, [(s, None, len(theta))])["grf_ahead_of_knee_m"]
    print("  ms   knee(deg)  ankle(deg)  heel Fy(N)  toe Fy(N)  heel Fx(N)  reaction ahead of the knee (cm)")
    for ms in TIMES_MS:
        j = s + int(round(ms / 1000 / dt))
        if 0 <= j < len(theta):
            line = "" if np.isnan(ahead[j]) else f"{100 * ahead[j]:+.1f}"
            print(f"{ms:5d} {knee[j]:+10.1f} {ankle[j]:+11.1f} {heel_y[j]:11.0f} {toe_y[j]:10.0f} "
                  f"{a['grf_x'][j, 0]:+11.0f}  {line:>8}")
    print("(knee: + past straight; ankle: + dorsiflexed; reaction: + in front of the knee, which it extends)")
    w = theta[s:s + int(round(WINDOW_S / dt)), 0, 1]
    print(f"toe down {1e3 * (toe - s) * dt:.0f} ms after the heel" if toe is not None else "toe not down")
    print(f"flexion after contact in the first {1e3 * WINDOW_S:.0f} ms: {np.degrees(gf.early_knee_bending(w)):.2f} deg "
          f"(knee most flexed {np.degrees(w.min()):+.1f} deg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
