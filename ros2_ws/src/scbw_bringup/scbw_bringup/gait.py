"""Gait events and summary metrics from sampled body signals (shared by runs and reports)."""
from __future__ import annotations

import numpy as np

from scbw_body.kinematics import PITCH, STICK_KNEE, X

# A heel strike is the heel's first contact (F_gy^heel > 0 rising) once the foot has swung: been off the
# ground (R_t of Eq. 12 at 0) for at least this long in all since the last strike, with no contact of that
# length in between. A heel that lifts in stance and lands again while the toe carries the foot, a heel
# bouncing on the ground, or a swing foot scuffing it, is not a new step. A toe-off is the foot's last
# contact (R_t falling) before at least this long off the ground.
MIN_SWING_S = 0.1


def foot_strikes(heel: np.ndarray, foot: np.ndarray, dt: float, min_swing_s: float = MIN_SWING_S) -> np.ndarray:
    """Sample indices of heel strikes (choice C24): rising edges (0 -> 1) of the heel's contact
    signal `heel`, each the first after the foot's contact signal `foot` (R_t) has been 0 for
    min_swing_s in all since the previous strike (a contact of min_swing_s or longer, a stance,
    starts that count again). Until 2026-12-21 a strike was any rise of the heel's contact after the
    heel alone was off for min_swing_s: a heel lifting for that long in mid-stance while the toe
    carried the foot counted as a strike, and a swing foot scuffing the ground shortly before it landed
    put the strike at the scuff (docs/MODEL.md, Findings: "Heel strikes were misread until 2026-12-21")."""
    H = np.asarray(heel) > 0.5
    R = np.asarray(foot) > 0.5
    min_off = max(1, int(round(min_swing_s / dt)))
    strikes = []
    air = 0                       # samples off the ground since the last strike or stance
    contact = 0                   # samples of the present contact
    swung = False
    for k in range(1, H.size):
        if R[k - 1]:
            contact += 1
            if contact >= min_off:
                air = 0
        else:
            contact = 0
            air += 1
        swung = swung or air >= min_off
        if swung and H[k] and not H[k - 1]:
            strikes.append(k)
            swung, air = False, 0
    return np.array(strikes, dtype=int)


def foot_offs(R_t: np.ndarray, dt: float, min_swing_s: float = MIN_SWING_S) -> np.ndarray:
    """Sample indices where a foot leaves the ground (R_t 1 -> 0) for at least min_swing_s."""
    R = np.asarray(R_t) > 0.5
    min_off = max(1, int(round(min_swing_s / dt)))
    offs = []
    for k in range(1, R.size):
        if R[k - 1] and not R[k] and not R[k:k + min_off].any() and k + min_off <= R.size:
            offs.append(k)
    return np.array(offs, dtype=int)


def complete_strides(strikes: np.ndarray, offs: np.ndarray) -> list[tuple[int, int, int]]:
    """(strike, toe-off, next strike) sample indices of each complete stride of one leg: two
    consecutive strikes with exactly one toe-off between them."""
    out = []
    for a, b in zip(strikes[:-1], strikes[1:]):
        mid = offs[(offs > a) & (offs < b)]
        if len(mid) == 1:
            out.append((int(a), int(mid[0]), int(b)))
    return out


def strikes_alternate(right: np.ndarray, left: np.ndarray) -> bool:
    """True when right and left foot-strikes strictly alternate in time."""
    events = sorted([(int(k), 0) for k in right] + [(int(k), 1) for k in left])
    return all(a[1] != b[1] for a, b in zip(events, events[1:]))


def alternation_errors(right: np.ndarray, left: np.ndarray) -> int:
    """Number of consecutive foot-strike pairs made by the same foot (0 for a walk)."""
    events = sorted([(int(k), 0) for k in right] + [(int(k), 1) for k in left])
    return sum(a[1] == b[1] for a, b in zip(events, events[1:]))


def flight_fraction(R_t: np.ndarray) -> float:
    """Fraction of samples with neither foot on the ground (0 for a walk)."""
    R = np.asarray(R_t) > 0.5
    return float(np.mean(~R[:, 0] & ~R[:, 1])) if len(R) else 0.0


def hip_over_stance_ankle(kin, q: np.ndarray, R_t: np.ndarray, legs=(0, 1)) -> float | None:
    """How far the hip lies ahead of the stance leg's ankle (m, mean over single support on `legs`,
    0 right, 1 left): Section 3.2.3 says that in bent walking "the hip is displaced backwards
    compared with its position of normal walking"; the two legs apart tell a limp. kin: the body's
    PlanarKinematics; R_t: (n, 2) foot contact [right, left] of Eq. 12. None without single support."""
    if len(q) != len(R_t):
        raise ValueError(f"hip_over_stance_ankle: {len(q)} configurations but {len(R_t)} contact samples")
    ahead = []
    for leg in legs:
        single = np.flatnonzero((R_t[:, leg] > 0) & (R_t[:, 1 - leg] == 0))
        ankle = STICK_KNEE[leg] + 1
        ahead += [q[i, X] - kin.joint_positions(q[i])[ankle][X] for i in single]
    return float(np.mean(ahead)) if ahead else None


def time_normalised_cycles(signal: np.ndarray, strikes: np.ndarray, n_points: int = 101) -> np.ndarray:
    """(cycles, n_points, channels): signal (samples, channels) resampled from each strike to the next."""
    signal = np.asarray(signal, dtype=float).reshape(len(signal), -1)
    out = []
    for a, b in zip(strikes[:-1], strikes[1:]):
        x = np.linspace(a, b, n_points)
        k = np.arange(a, b + 1)
        out.append(np.stack([np.interp(x, k, signal[a:b + 1, c]) for c in range(signal.shape[1])], axis=1))
    return np.array(out).reshape(-1, n_points, signal.shape[1])


def limit_cycle_rms_deg(theta: np.ndarray, strikes: np.ndarray, last: int = 5) -> float | None:
    """RMS difference (deg) of the time-normalised joint trajectories between consecutive strides,
    over the last `last` strides (needs last + 1 strikes); None when there are too few."""
    if len(strikes) < last + 1:
        return None
    cycles = time_normalised_cycles(theta.reshape(len(theta), -1), strikes[-(last + 1):])
    diffs = np.diff(cycles, axis=0)
    return float(np.degrees(np.sqrt(np.mean(diffs ** 2))))


def summarise(dt: float, q: np.ndarray, theta: np.ndarray, R_t: np.ndarray, heel: np.ndarray, fell: bool,
              fall_time: float | None, speed_window_s: float = 10.0) -> dict:
    """The gait part of a run summary (see README: summary JSON keys). R_t, heel: (n, 2) foot
    and heel contact of [right, left]. mean_speed_mps and trunk_pitch_deg (the trunk's mean pitch,
    forward +, the lean Eq. 24's reference sets) are over the last speed_window_s."""
    n = len(q)
    duration = n * dt
    x = q[:, 0]
    right = foot_strikes(heel[:, 0], R_t[:, 0], dt)
    left = foot_strikes(heel[:, 1], R_t[:, 1], dt)
    w = min(int(round(speed_window_s / dt)), n - 1)
    mean_speed = float((x[-1] - x[-1 - w]) / (w * dt)) if w > 0 else 0.0
    t_from = duration - speed_window_s
    recent = right[right * dt >= t_from]
    period = float(np.mean(np.diff(recent)) * dt) if len(recent) >= 2 else None
    return {
        "sim_duration_s": round(duration, 9),
        "fell": bool(fell),
        "fall_time_s": fall_time,
        "distance_m": float(x[-1] - x[0]),
        "mean_speed_mps": mean_speed,
        "trunk_pitch_deg": float(np.degrees(q[-1 - w:, PITCH].mean())),
        "strides": int(len(right)),
        "left_strikes": int(len(left)),
        "stride_period_s": period,
        "strikes_alternate": strikes_alternate(right, left),
        "alternation_errors": alternation_errors(right, left),
        "flight_fraction": flight_fraction(R_t),
        "limit_cycle_rms_deg": limit_cycle_rms_deg(theta, right),
    }
