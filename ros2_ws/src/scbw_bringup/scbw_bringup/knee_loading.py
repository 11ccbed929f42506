"""How the right stance knee is loaded: where the line of the foot's ground reaction passes the knee,
and how the foot's vertical load is shared between heel and toe (docs/MODEL.md, Findings: the knee in
its lock, "The ground holds the landing knee too"), and what the knee's muscles hold against the load
(knee_torque_budget; "The knee's torque budget at loading"). `scbw report` shows these; the tuner's loading
term (tune.loading_terms) prices the reaction passing in front of the knee in loading response.

A human heel lands first, with the knee 5-11 deg flexed, and through loading response the reaction
passes behind the knee, which flexes it; a reaction in front of the knee extends it, into Eq. 1's lock.
"""
from __future__ import annotations

import numpy as np

from scbw_body.kinematics import STICK_KNEE

LOADING_FRACTION = 0.10     # of the stride from heel strike: loading response (normative: to contralateral toe-off, ~10 %)
FIRST_CONTACT_S = 0.02      # s from heel strike over which the heel's share of the first load is taken
MIN_LOAD_BW = 0.05          # below this vertical load (body weights) the reaction's line is not drawn: Fx/Fy is noise
KNEE_DELTA_RAD = 0.005      # knee-angle step of the muscles' stiffness at the knee (central difference)
HEEL_ROCKER_FRACTION = 0.05 # of the stride from heel strike over which a human heel carries the load alone: the
                            # normative ankle plantarflexes, lowering the forefoot, until 6 % (joint_rotations_deg.csv)


def knee_loading(kin, q: np.ndarray, qd: np.ndarray, grf_x: np.ndarray, grf_y: np.ndarray, weight: float,
                 strides) -> dict:
    """Per sample of the right strides (heel strike, toe-off, next strike) in `strides`, NaN elsewhere and
    where the right foot carries under MIN_LOAD_BW: grf_ahead_of_knee_m, how far ahead of the knee joint
    the line of the right foot's ground reaction passes at the knee's height (m; + in front, so the
    ground extends the knee, - behind, so it flexes it: the sign of the external knee moment), and
    heel_share, the heel's part of the foot's vertical reaction (Eq. 29's heel and toe forces; 1 on the
    heel alone, 0 on the toe alone). kin: scbw_body.kinematics.PlanarKinematics of the body; q, qd
    (n, 9); grf_x, grf_y (n, 4) [R heel, R toe, L heel, L toe] (N); weight (N)."""
    n = len(q)
    ahead, heel = np.full(n, np.nan), np.full(n, np.nan)
    for a, _, c in strides:
        for k in range(a, c):
            fy = grf_y[k, 0:2]
            total = float(fy.sum())
            if total < MIN_LOAD_BW * weight:
                continue
            knee = kin.joint_positions(q[k])[STICK_KNEE[0]]       # the right knee (x, z)
            pos, _, _ = kin.contact_points(q[k], qd[k])          # [R heel, R toe, L heel, L toe]
            x_cop = float(pos[0:2, 0] @ fy) / total
            z_cop = float(pos[0:2, 1] @ fy) / total
            fx = float(grf_x[k, 0:2].sum())
            ahead[k] = x_cop + fx / total * (knee[1] - z_cop) - knee[0]
            heel[k] = float(fy[0]) / total
    return {"grf_ahead_of_knee_m": ahead, "heel_share": heel}


def knee_torque_budget(muscles, anth, q: np.ndarray, act: np.ndarray, grf_x: np.ndarray, grf_y: np.ndarray,
                       strides, delta: float = KNEE_DELTA_RAD) -> dict:
    """What holds the right knee through loading response (docs/MODEL.md, Findings: "The knee's torque
    budget at loading"). Per sample of the first LOADING_FRACTION of each right stride (heel strike, toe-off,
    next strike) in `strides`, NaN elsewhere:
    - muscle_torque_Nm: the right knee's muscle torque, Eqs. 5-11 at the recorded joint angles and
      activations with the joint rates set to 0 (the muscles' static part; + extends the knee);
    - muscle_stiffness_Nm_per_rad: how much that torque falls per rad of knee extension, -d(torque)/d(theta_k)
      by central difference over +-delta with the other joints held (+: the muscles resist flexion more
      the more the knee flexes);
    - load_stiffness_Nm_per_rad: how much the load's flexing moment grows per rad of knee flexion from
      straight, |F| l_th l_sh / (l_th + l_sh), F the right foot's ground reaction taken along the line from
      the ankle to the hip (the knee's distance from that line grows by l_th l_sh / (l_th + l_sh) per rad of
      flexion). A straight leg under load is a strut that buckles at the knee: a flexed knee held by the
      muscles against the load is stable only where muscle_stiffness exceeds this.
    muscles: scbw_body.muscles.MuscleModel of the run's parameters; anth: its Anthropometry; q (n, 9);
    act (n, 2, 9) activations; grf_x, grf_y (n, 4) [R heel, R toe, L heel, L toe] (N)."""
    from scbw_body.kinematics import leg_angles

    n = len(q)
    torque, stiffness, load = (np.full(n, np.nan) for _ in range(3))
    idx = np.concatenate([in_loading(np.arange(n), st) for st in strides]) if len(strides) else np.zeros(0, int)
    if idx.size:
        theta = leg_angles(q[idx])[:, 0, :].copy()              # the right leg's [ankle, knee, hip]
        a_right = act[idx, 0, :]

        def knee(th):
            return muscles.step(th, np.zeros_like(th), a_right)[1][:, 1]

        up, down = theta.copy(), theta.copy()
        up[:, 1] += delta
        down[:, 1] -= delta
        torque[idx] = knee(theta)
        stiffness[idx] = -(knee(up) - knee(down)) / (2.0 * delta)
        l_th, l_sh = anth.thigh.length, anth.shank.length
        F = np.hypot(grf_x[idx, 0:2].sum(axis=1), grf_y[idx, 0:2].sum(axis=1))
        load[idx] = F * l_th * l_sh / (l_th + l_sh)
    return {"muscle_torque_Nm": torque, "muscle_stiffness_Nm_per_rad": stiffness, "load_stiffness_Nm_per_rad": load}


def heel_rocker_miss(heel_share: np.ndarray, stride) -> float:
    """How far one stride's landing is from a heel rocker (docs/MODEL.md, Findings: "The ground holds the
    landing knee too"): the mean, over the first HEEL_ROCKER_FRACTION of the stride, of 1 - heel_share
    (knee_loading's), from the first loaded sample on, with each unloaded sample after it (the foot bounced
    off the ground) counting 1. 0 when the heel alone carries the load throughout, 1 for a foot that lands on
    its toe or bounces off; 1 too when the foot carries no load in the window."""
    a, _, c = stride
    window = heel_share[a:a + max(1, int(HEEL_ROCKER_FRACTION * (c - a)))]
    loaded = np.flatnonzero(np.isfinite(window))
    if not loaded.size:
        return 1.0
    after = window[loaded[0]:]
    return float(np.mean(np.where(np.isfinite(after), 1.0 - after, 1.0)))


def in_loading(signal: np.ndarray, stride) -> np.ndarray:
    """The samples of `signal` over the first LOADING_FRACTION of one stride (heel strike, toe-off, next strike)."""
    a, _, c = stride
    return signal[a:a + max(1, int(LOADING_FRACTION * (c - a)))]
