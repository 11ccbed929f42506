"""How the right stance knee is loaded: where the line of the foot's ground reaction passes the knee,
and how the foot's vertical load is shared between heel and toe (docs/MODEL.md, Findings: the knee in
its lock, "The ground holds the landing knee too"). `scbw report` shows these; the tuner's loading term
(tune.loading_terms) prices the reaction passing in front of the knee in loading response.

A human heel lands first, with the knee 5-11 deg flexed, and through loading response the reaction
passes behind the knee, which flexes it; a reaction in front of the knee extends it, into Eq. 1's lock.
"""
from __future__ import annotations

import numpy as np

LOADING_FRACTION = 0.10     # of the stride from heel strike: loading response (normative: to contralateral toe-off, ~10 %)
FIRST_CONTACT_S = 0.02      # s from heel strike over which the heel's share of the first load is taken
MIN_LOAD_BW = 0.05          # below this vertical load (body weights) the reaction's line is not drawn: Fx/Fy is noise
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
            knee = kin.joint_positions(q[k])[2]                   # the right knee (x, z)
            pos, _, _ = kin.contact_points(q[k], qd[k])          # [R heel, R toe, L heel, L toe]
            x_cop = float(pos[0:2, 0] @ fy) / total
            z_cop = float(pos[0:2, 1] @ fy) / total
            fx = float(grf_x[k, 0:2].sum())
            ahead[k] = x_cop + fx / total * (knee[1] - z_cop) - knee[0]
            heel[k] = float(fy[0]) / total
    return {"grf_ahead_of_knee_m": ahead, "heel_share": heel}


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
