"""How far the right foot's heel and toe slide on the ground (docs/MODEL.md, Findings: "The stance toe
slides back at push-off").

Appendix B's ground holds a contact point on Eq. 30's horizontal spring (K_gx) and damper (B_gx) about
the place x_o where it stuck, until the force it must transmit exceeds mu_s times its vertical load;
it then slides against Eq. 31's kinetic friction, F_gx = -mu_k F_gy sgn(xdot), until its horizontal
velocity reaches zero (scbw_body.ground.ground_reaction). A stuck point moves too, by the spring's
deflection (a centimetre under 100 N): that is the contact's compliance and comes back, so it is not
counted. A sample slides when its recorded horizontal reaction is Eq. 31's, |F_gx| = mu_k F_gy with
F_gy > 0, which a stuck point's Eq. 30 force is only by coincidence (mu_k < mu_s); tests/test_report.py
checks this against the ground model's own stick/slip state. A human stance foot does not slip; in the
model's fits the toe, carrying the foot alone once the heel has lifted, slides backwards through late
push-off as its load falls. `scbw report` shows these measures (metrics.json's `foot_slip`) and the
tuner prices them (`scbw tune --slip-weight`, tune.slip_terms).
"""
from __future__ import annotations

import numpy as np

from scbw_body.kinematics import POINTS

KINETIC_RTOL = 1e-9     # relative tolerance of |F_gx| = mu_k F_gy (Eq. 31's force, as recorded, to rounding)


def point_velocities(kin, q: np.ndarray, qd: np.ndarray, rows) -> np.ndarray:
    """(n, 4) horizontal velocity (m/s, + forwards) of [R heel, R toe, L heel, L toe] at the samples `rows`
    (an index array into q), NaN at the others. kin: scbw_body.kinematics.PlanarKinematics; q, qd (n, 9)."""
    v = np.full((len(q), 4), np.nan)
    for k in rows:
        _, vel, _ = kin.contact_points(q[k], qd[k])
        v[k] = vel[:, 0]
    return v


def sliding(grf_x: np.ndarray, grf_y: np.ndarray, mu_k) -> np.ndarray:
    """(n, 4) bool: the contact point slides at the sample, its horizontal reaction being Eq. 31's kinetic
    friction (|F_gx| = mu_k F_gy, F_gy > 0). grf_x, grf_y (n, 4) [R heel, R toe, L heel, L toe] (N); mu_k a
    number or (n, 1), per sample (a run that changed it, report.mu_k_per_sample)."""
    return (grf_y > 0.0) & np.isclose(np.abs(grf_x), mu_k * grf_y, rtol=KINETIC_RTOL, atol=0.0)


def foot_slip(kin, q: np.ndarray, qd: np.ndarray, grf_x: np.ndarray, grf_y: np.ndarray, mu_k, dt: float,
              strides) -> dict | None:
    """Per right stride (heel strike, toe-off, next strike) in `strides`, over [strike, next strike), for the
    right heel and the right toe: back_m and forward_m, how far the point slid backwards and forwards on
    the ground (m, its horizontal velocity's backward and forward parts summed over the samples at which
    it slides, `sliding`, times the run's step dt), sliding_s, how long it slid (s), and
    peak_back_speed_mps, its fastest backward slide (m/s). Returns each as the mean over the strides
    (`<point>_back_m_per_stride`, `<point>_forward_m_per_stride`, `<point>_sliding_s_per_stride`,
    `<point>_peak_back_speed_mps`: the mean of the strides' peaks), or None without a stride.
    kin: scbw_body.kinematics.PlanarKinematics; q, qd (n, 9); grf_x, grf_y (n, 4) (N); mu_k: Eq. 31's
    kinetic friction coefficient (params.ground.mu_k), or (n, 1) per sample; dt (s)."""
    if not strides:
        return None
    rows = np.concatenate([np.arange(a, c) for a, _, c in strides])
    v = point_velocities(kin, q, qd, rows)
    slides = sliding(grf_x, grf_y, mu_k)
    out = {}
    for j, point in enumerate(POINTS):              # the right leg's heel (column 0) and toe (column 1)
        back, forward, time, peak = [], [], [], []
        for a, _, c in strides:
            vx = v[a:c, j][slides[a:c, j]]
            back.append(float(np.sum(np.clip(-vx, 0.0, None)) * dt))
            forward.append(float(np.sum(np.clip(vx, 0.0, None)) * dt))
            time.append(len(vx) * dt)
            peak.append(float(max(0.0, -vx.min())) if len(vx) else 0.0)
        out[f"{point}_back_m_per_stride"] = float(np.mean(back))
        out[f"{point}_forward_m_per_stride"] = float(np.mean(forward))
        out[f"{point}_sliding_s_per_stride"] = float(np.mean(time))
        out[f"{point}_peak_back_speed_mps"] = float(np.mean(peak))
    return out
