"""Equilibrium-point calibration of the muscle choices C4 (act_length) and C5 (Theta_eq).

The spinal pattern (Eqs. 13-14) through EC(s) (Eqs. 2-3) gives each muscle an activation
over the cycle; the muscles (Eqs. 5-11) then hold each leg at an equilibrium posture
Theta*(t) where their torques (and the knee lock's) cancel. This module finds the
act_length and Theta_eq for which that commanded equilibrium trajectory of an unloaded leg
is closest to the normative joint angles over the gait cycle: a starting point that makes
the pattern generator command human-like joint excursions, which the full simulation and
`scbw tune` then refine. It uses the model's own muscle and knee-lock functions.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from scbw_body.activation import ExcitationContraction
from scbw_body.knee_lock import knee_lock_torque
from scbw_body.muscles import MuscleModel, muscle_step
from scbw_core.params import PROJECT_ROOT, Params
from scbw_spinal.pattern_generator import PatternGenerator

NORMATIVE = PROJECT_ROOT / "data" / "normative" / "joint_rotations_deg.csv"


def normative_angles(speed_class: str = "Free", path: Path = NORMATIVE) -> np.ndarray:
    """(51, 3) mean normative [ankle, knee, hip] in the model's Eq. 18 convention (rad), per 2 %
    of the cycle: dorsiflexion +, knee flexion -, hip = clinical hip flexion minus pelvic tilt
    (the model's trunk carries the pelvis)."""
    rows: dict[str, list[float]] = {}
    with open(path) as fh:
        for r in csv.DictReader(fh):
            a, b = float(r[f"{speed_class}_band_a"]), float(r[f"{speed_class}_band_b"])
            rows.setdefault(r["angle"], []).append(0.5 * (a + b))
    ankle = np.array(rows["Ankle Dorsi/Plantarflexion"])
    knee = -np.array(rows["Knee Flex/Extension"])
    hip = np.array(rows["Hip Flex/Extension"]) - np.array(rows["Pelvic Ant/Posterior Tilt"])
    return np.radians(np.stack([ankle, knee, hip], axis=1))


def cycle_activations(params: Params, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state activations (n, 9) of one leg over one PG cycle, and their phases (n,)."""
    pg = PatternGenerator(params)
    dt = params.simulation.dt
    period = 1.0 / pg.f_PG
    steps = int(round(3 * period / dt))
    t = np.arange(steps) * dt
    u = pg.spinal_activation(pg.pulses(t))[:, 1]             # left leg: phase = f t + leading phase
    act = ExcitationContraction(params.muscles.rho, dt, 9).run(u)
    last = t >= 2 * period                                    # after two cycles: periodic
    phase = pg.phase(t[last])[:, 1]
    idx = np.linspace(0, last.sum() - 1, n).astype(int)
    return act[last][idx], phase[idx]


def equilibrium(muscles: MuscleModel, act: np.ndarray, lock, theta0: np.ndarray, iters: int = 30) -> np.ndarray:
    """Joint angles [ankle, knee, hip] where the muscles and the knee lock of one unloaded leg
    balance (Newton's method on the torque balance of Eqs. 1, 5-11)."""
    K_A, B_A, dl_act = muscles.activation_terms(act[None, :])
    F = np.empty((1, 9))
    tau = np.empty((1, 3))
    zero = np.zeros((1, 3))

    def torque(th):
        muscle_step(th[None, :], zero, muscles.Theta_eq, muscles.A_T, muscles.K_p, muscles.B_p, K_A, B_A, dl_act,
                    muscles.slack_viscosity, F, tau)
        t = tau[0].copy()
        t[1] += knee_lock_torque(th[1], 0.0, *lock)
        return t

    th = theta0.copy()
    for _ in range(iters):
        r = torque(th)
        J = np.empty((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = 1e-5
            J[:, j] = (torque(th + d) - r) / 1e-5
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            break
        th = th + np.clip(step, -0.2, 0.2)
        if np.max(np.abs(step)) < 1e-7:
            break
    return th


def equilibrium_trajectory(params: Params, n: int = 100):
    """(phases, (n, 3) equilibrium angles) of an unloaded leg over one PG cycle."""
    muscles = MuscleModel(params)
    k = params.knee_lock
    lock = (k.K_k, k.B_k, k.theta_min, k.theta_max)
    act, phase = cycle_activations(params, n)
    th = muscles.Theta_eq.copy()
    out = []
    for a in act:
        th = equilibrium(muscles, a, lock, th)
        out.append(th)
    return phase, np.array(out)


def mismatch_deg(params: Params, target: np.ndarray, phase_at_strike: float) -> float:
    """RMS difference (deg) between the equilibrium trajectory and the normative cycle."""
    phase, traj = equilibrium_trajectory(params)
    pct = (phase - phase_at_strike) % 1.0
    ref = np.stack([np.interp(pct, np.linspace(0, 1, len(target)), target[:, j]) for j in range(3)], axis=1)
    return float(np.degrees(np.sqrt(np.mean((traj - ref) ** 2))))
