"""How far the right foot's heel and toe slide on the ground while they carry load (docs/MODEL.md,
Findings: "The stance toe slides back at push-off").

Appendix B's ground (Eqs. 29-31) holds a contact point by static friction until the horizontal force
it must transmit exceeds mu_s times its vertical load, and then lets it slide against kinetic
friction. A human stance foot does not slip; in the model's fits the toe, carrying the foot alone
once the heel has lifted, slides backwards through late push-off as its load falls. `scbw report`
shows these measures (metrics.json's `foot_slip`).

A point's slide is its horizontal velocity (kinematics.contact_points, from the recorded q and qd)
integrated over the samples at which its vertical ground reaction exceeds LOAD_N, split into the
backward and the forward part.
"""
from __future__ import annotations

import numpy as np

from scbw_body.kinematics import POINTS

LOAD_N = 1.0        # N: a contact point carries load while its vertical reaction (Eq. 29) exceeds this


def point_velocities(kin, q: np.ndarray, qd: np.ndarray, rows) -> np.ndarray:
    """(n, 4) horizontal velocity (m/s, + forwards) of [R heel, R toe, L heel, L toe] at the samples `rows`
    (an index array into q), NaN at the others. kin: scbw_body.kinematics.PlanarKinematics; q, qd (n, 9)."""
    v = np.full((len(q), 4), np.nan)
    for k in rows:
        _, vel, _ = kin.contact_points(q[k], qd[k])
        v[k] = vel[:, 0]
    return v


def foot_slip(kin, q: np.ndarray, qd: np.ndarray, grf_y: np.ndarray, dt: float, strides) -> dict | None:
    """Per right stride (heel strike, toe-off, next strike) in `strides`, over [strike, next strike), for the
    right heel and the right toe: back_m and forward_m, how far the point slid backwards and forwards
    while loaded (m, the integral of its horizontal velocity's backward and forward parts over the samples
    whose vertical reaction exceeds LOAD_N, rectangle rule at the run's step dt), and
    peak_back_speed_mps, its fastest backward slide while loaded. Returns each as the mean over the
    strides (`<point>_back_m_per_stride`, ...), or None without a stride. grf_y (n, 4) [R heel, R toe,
    L heel, L toe] (N); dt (s)."""
    if not strides:
        return None
    rows = np.concatenate([np.arange(a, c) for a, _, c in strides])
    v = point_velocities(kin, q, qd, rows)
    out = {}
    for j, point in enumerate(POINTS):              # the right leg's heel (column 0) and toe (column 1)
        back, forward, peak = [], [], []
        for a, _, c in strides:
            loaded = grf_y[a:c, j] > LOAD_N
            vx = v[a:c, j][loaded]
            back.append(float(np.sum(np.clip(-vx, 0.0, None)) * dt))
            forward.append(float(np.sum(np.clip(vx, 0.0, None)) * dt))
            peak.append(float(max(0.0, -vx.min())) if len(vx) else 0.0)
        out[f"{point}_back_m_per_stride"] = float(np.mean(back))
        out[f"{point}_forward_m_per_stride"] = float(np.mean(forward))
        out[f"{point}_peak_back_speed_mps"] = float(np.mean(peak))
    return out
