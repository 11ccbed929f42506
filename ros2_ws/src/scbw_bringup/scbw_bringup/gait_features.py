"""The gait features of the paper's Section 3.1, measured per stride of the right leg.

The walking issue's acceptance 2 asks for: a vertical ground reaction with two peaks per stance
(loading, then push-off), a horizontal one that brakes then propels, an ankle push-off
plantarflexion valley, small knee flexion in early stance and large knee flexion in swing.
tests/test_gait.py asserts these thresholds on a fresh run, and the tuner's feature term
(tune.evaluate, feature_weight) penalises by how much a run misses them: one implementation of
each feature for both. Forces are in body weights (BW), angles in rad, times in samples.
"""
from __future__ import annotations

import numpy as np

from . import gait

# --- thresholds of acceptance 2 (walking issue), as tests/test_gait.py asserts them ---
VGRF_SMOOTH_S = 0.010          # s: moving average before peaks are counted (the contact model's ripple)
VGRF_PEAK_PROMINENCE = 0.05    # BW: a peak stands this far above the valleys around it
VGRF_PEAKS = 2                 # loading peak in the first half of stance, push-off peak in the second
BRAKING_FRACTION = 0.35        # of stance: the early part, where the ground pushes back
PROPULSION_FRACTION = 0.65     # of stance: the late part starts here, where it pushes forward
HORIZONTAL_MIN = 0.02          # BW: mean |F_x| of braking and of propulsion
PUSH_OFF_TIMING = 0.15         # of the stride: the deepest plantarflexion is this close to toe-off
PUSH_OFF_DEPTH = np.radians(10.0)      # rad: below the stance mean of the ankle angle
EARLY_STANCE_FRACTION = 0.4    # of stance: where the loading-response knee flexion is looked for
EARLY_KNEE_MIN = np.radians(3.0)       # rad: the early-stance knee bending (early_knee_bending) lies between these two
EARLY_KNEE_MAX = np.radians(30.0)
KNEE_STRAIGHT = 0.0            # rad: the straight knee (Eq. 18's angles), where Eq. 1's lock engages (theta_max, App. C)
SWING_KNEE_MIN = np.radians(40.0)      # rad: swing knee flexion exceeds this
EXTRA_PEAK_MISS = 0.1          # BW-equivalent miss per vertical peak more or fewer than two (tuner only)
FEATURES = ("vgrf_two_peaks", "braking_then_propulsion", "push_off_valley", "early_stance_knee", "swing_knee")


def moving_average(y: np.ndarray, dt: float) -> np.ndarray:
    """y (samples dt s apart) averaged over VGRF_SMOOTH_S, centred, the same length: what the ground
    reactions are read through, past the contact model's ripple."""
    width = max(1, int(round(VGRF_SMOOTH_S / dt)))
    return np.convolve(y, np.ones(width) / width, mode="same")


def right_strides(grf_y: np.ndarray, dt: float, last: int = 3) -> list[tuple[int, int, int]]:
    """The last `last` right strides as sample indices (heel strike, toe-off, next heel strike);
    a stride counts only when the foot leaves the ground once between the two strikes."""
    from scbw_body.ground import contact_signal

    R_t = contact_signal(grf_y[:, 0], grf_y[:, 1])
    strikes = gait.foot_strikes((grf_y[:, 0] > 0).astype(float), R_t, dt)
    offs = gait.foot_offs(R_t, dt)
    strides = gait.complete_strides(strikes, offs)
    return strides[-last:] if last else strides


def peaks(y: np.ndarray, min_prominence: float) -> list[int]:
    """Indices of local maxima whose prominence is at least min_prominence."""
    return [k for k in range(1, len(y) - 1)
            if y[k] >= y[k - 1] and y[k] > y[k + 1] and prominence(y, k) >= min_prominence]


def prominence(y: np.ndarray, k: int) -> float:
    """How far y[k], a local maximum, stands above the higher of the two minima that separate it
    from higher ground on either side (or from the ends of y)."""
    left, right = y[:k][::-1], y[k + 1:]
    lm = np.min(left[:np.argmax(left > y[k])]) if np.any(left > y[k]) else np.min(left)
    rm = np.min(right[:np.argmax(right > y[k])]) if np.any(right > y[k]) else np.min(right)
    return float(y[k] - max(lm, rm))


def propulsion_timing(fx: np.ndarray) -> tuple[float, float]:
    """When one stance's horizontal ground reaction fx (BW, samples from heel strike to toe-off)
    turns from braking to propulsion, and when it propels most, each as a fraction of stance:
    (onset, peak). onset: the first sample after the braking trough (the most negative sample of
    the first half of stance) at which fx >= 0, 1.0 when it never turns; peak: the largest sample.
    A human stance turns at about half of stance and propels most near its end (`scbw report`
    gives the normative values of the run's speed class, from data/normative)."""
    n = len(fx)
    trough = int(np.argmin(fx[:max(1, n // 2)]))
    forward = np.nonzero(fx[trough:] >= 0.0)[0]
    onset = (trough + int(forward[0])) / n if forward.size else 1.0
    return float(onset), float(np.argmax(fx) / n)


def stride_features(Fy: np.ndarray, Fx: np.ndarray, ankle: np.ndarray, knee: np.ndarray, dt: float,
                    stride: tuple[int, int, int]) -> dict:
    """One right stride's Section 3.1 features. Fy, Fx: the right foot's ground reaction (BW),
    ankle, knee: its joint angles (rad; knee flexion negative), over the whole run; stride:
    (heel strike, toe-off, next strike) sample indices.
    Returns vgrf_peaks (indices into stance), braking_bw / propulsion_bw (mean F_x of the early /
    late stance), propulsion_onset_stance / propulsion_peak_stance (propulsion_timing of F_x, moving
    average as for the vertical peaks), push_off_from_toe_off (|deepest plantarflexion - toe-off| / stride),
    push_off_depth_rad, push_off_excess_rad (how much deeper, rad, the stride's deepest plantarflexion is
    than the deepest within PUSH_OFF_TIMING of a stride around toe-off: 0 when the valley lies there; unlike
    push_off_from_toe_off it changes smoothly as a late-swing drop of the foot and the toe-off valley trade
    places), early_knee_flexion_rad (early_knee_bending over the first EARLY_STANCE_FRACTION of stance),
    early_knee_lowest_after_peak_rad (knee_lowest_after_peak over the same samples),
    swing_knee_flexion_rad (the deepest flexion from toe-off to the next strike),
    swing_knee_extension_rate (the fastest extension of the knee from that deepest flexion to the next
    strike, rad per stride: d(knee)/d(fraction of the stride); docs/MODEL.md, Findings: "The swing knee
    whips")."""
    a0, off, a1 = stride
    fy = Fy[a0:off]
    smooth = moving_average(fy, dt)
    fx = Fx[a0:off]
    n = len(fx)
    onset, peak = propulsion_timing(moving_average(fx, dt))
    ank = ankle[a0:a1]
    k_min = int(np.argmin(ank))
    window = int(PUSH_OFF_TIMING * (a1 - a0))        # samples either side of toe-off
    near_toe_off = ank[max(0, off - a0 - window):off - a0 + window + 1]
    stance_knee = knee[a0:off]
    p = peaks(smooth, VGRF_PEAK_PROMINENCE)
    early = lambda fraction: max(1, int(fraction * n))   # samples; a stance of a few samples still has one
    early_knee = stance_knee[:early(EARLY_STANCE_FRACTION)]
    swing_knee = knee[off:a1]
    extending = swing_knee[int(np.argmin(swing_knee)):]          # from the deepest swing flexion to the strike
    extension_rate = float(np.max(np.diff(extending))) * (a1 - a0) if len(extending) > 1 else 0.0
    return {
        "vgrf_peaks": p,
        "vgrf_peak_values_bw": [float(smooth[k]) for k in p],
        "vgrf_peak_prominences_bw": [prominence(smooth, k) for k in p],
        "stance_samples": n,
        "braking_bw": float(fx[:early(BRAKING_FRACTION)].mean()),
        "propulsion_bw": float(fx[int(PROPULSION_FRACTION * n):].mean()),
        "propulsion_onset_stance": onset,
        "propulsion_peak_stance": peak,
        "push_off_from_toe_off": abs((a0 + k_min) - off) / (a1 - a0),
        "push_off_depth_rad": float(ank[:off - a0].mean() - ank[k_min]),
        "push_off_excess_rad": float(near_toe_off.min() - ank[k_min]),
        "early_knee_flexion_rad": early_knee_bending(early_knee),
        "early_knee_lowest_after_peak_rad": knee_lowest_after_peak(early_knee),
        "swing_knee_flexion_rad": float(-swing_knee.min()),
        "swing_knee_extension_rate": extension_rate,
    }


def early_knee_bending(knee: np.ndarray) -> float:
    """The knee's bending after contact (rad, >= 0): how far it flexes below the most extended
    angle it has reached since heel strike, that angle taken at most straight (KNEE_STRAIGHT)
    (knee: its angles from heel strike on, flexion negative). The paper's "small knee bending
    motion at transition from swing to stance" is a flexion the knee makes after it lands.
    A knee still extending from swing as the heel strikes, then straight, has none, however
    flexed it is at the strike (the deepest flexion of early stance would count that as the
    feature); nor has a knee pressed past straight into its lock (Eq. 1's spring, choice C6)
    that eases back towards straight, which is how every fit's stance knee moves (docs/MODEL.md,
    Findings: the knee in its lock). Human walking at free speed lands at 5-11 deg and bends to
    19-26 deg by 12 % of the cycle (data/normative)."""
    knee = np.asarray(knee, dtype=float)
    most_extended = np.minimum(np.maximum.accumulate(knee), KNEE_STRAIGHT)
    return float(np.max(most_extended - knee, initial=0.0))      # initial: 0 for no sample


def knee_lowest_after_peak(knee: np.ndarray) -> float:
    """The knee's most flexed angle (rad, flexion negative) after its most extended sample (knee:
    its angles from heel strike on; KNEE_STRAIGHT for no sample). Below straight it is minus the
    flexion early_knee_bending measures from straight; above straight (a knee that stays in its
    lock, docs/MODEL.md, Findings) it says how far from flexing the knee stays, where
    early_knee_bending is 0 whatever that distance: the tuner's knee term (tune.knee_terms)."""
    knee = np.asarray(knee, dtype=float)
    if knee.size == 0:
        return KNEE_STRAIGHT
    return float(knee[int(np.argmax(knee)):].min())


def feature_checks(f: dict) -> dict:
    """Whether one stride's features (stride_features) meet acceptance 2: a bool per feature."""
    p, n = f["vgrf_peaks"], f["stance_samples"]
    return {
        "vgrf_two_peaks": len(p) == VGRF_PEAKS and p[0] < 0.5 * n < p[1],
        "braking_then_propulsion": f["braking_bw"] < -HORIZONTAL_MIN and f["propulsion_bw"] > HORIZONTAL_MIN,
        "push_off_valley": f["push_off_from_toe_off"] < PUSH_OFF_TIMING and f["push_off_depth_rad"] > PUSH_OFF_DEPTH,
        "early_stance_knee": EARLY_KNEE_MIN < f["early_knee_flexion_rad"] < EARLY_KNEE_MAX,
        "swing_knee": f["swing_knee_flexion_rad"] > SWING_KNEE_MIN,
    }


def feature_misses(f: dict) -> dict:
    """By how much one stride's features miss acceptance 2, per feature, 0 when met: the tuner's
    feature term. vgrf: EXTRA_PEAK_MISS per peak more or fewer than two, plus, with two peaks,
    the fraction of stance by which each is on the wrong side of mid-stance; horizontal: BW short
    of braking and of propulsion; push-off: stride fraction beyond PUSH_OFF_TIMING plus rad short
    of PUSH_OFF_DEPTH; knee: rad outside the early-stance band, rad short of swing flexion."""
    p, n = f["vgrf_peaks"], f["stance_samples"]
    vgrf = EXTRA_PEAK_MISS * abs(len(p) - VGRF_PEAKS)
    if len(p) == VGRF_PEAKS:
        vgrf += max(0.0, p[0] / n - 0.5) + max(0.0, 0.5 - p[1] / n)
    early = f["early_knee_flexion_rad"]
    return {
        "vgrf_two_peaks": vgrf,
        "braking_then_propulsion": max(0.0, f["braking_bw"] + HORIZONTAL_MIN)
                                   + max(0.0, HORIZONTAL_MIN - f["propulsion_bw"]),
        "push_off_valley": max(0.0, f["push_off_from_toe_off"] - PUSH_OFF_TIMING)
                           + max(0.0, PUSH_OFF_DEPTH - f["push_off_depth_rad"]),
        "early_stance_knee": max(0.0, EARLY_KNEE_MIN - early) + max(0.0, early - EARLY_KNEE_MAX),
        "swing_knee": max(0.0, SWING_KNEE_MIN - f["swing_knee_flexion_rad"]),
    }


def run_features(theta: np.ndarray, grf_x: np.ndarray, grf_y: np.ndarray, weight: float, dt: float,
                 last: int = 3, kinematics=None, q=None, qd=None) -> list[dict]:
    """stride_features of the last `last` right strides of a run. theta: (n, 2, 3) leg angles
    [ankle, knee, hip]; grf_x, grf_y: (n, 4) heel/toe ground reactions [R heel, R toe, L heel,
    L toe] (N); weight: body weight (N). With `kinematics` (scbw_body.kinematics.PlanarKinematics)
    and the run's q, qd, each stride also has heel_strike_velocity_mps: the right heel's
    [horizontal, vertical] velocity at its strike (m/s; a heel landing while the leg retracts
    faster than the body moves has a negative horizontal velocity, docs/MODEL.md, Findings)."""
    Fy = (grf_y[:, 0] + grf_y[:, 1]) / weight
    Fx = (grf_x[:, 0] + grf_x[:, 1]) / weight
    out = []
    for s in right_strides(grf_y, dt, last):
        f = stride_features(Fy, Fx, theta[:, 0, 0], theta[:, 0, 1], dt, s)
        if kinematics is not None:
            _, vel, _ = kinematics.contact_points(q[s[0]], qd[s[0]])
            f["heel_strike_velocity_mps"] = [float(vel[0, 0]), float(vel[0, 1])]
        out.append(f)
    return out


MEASURES = ("braking_bw", "propulsion_bw", "propulsion_onset_stance", "propulsion_peak_stance", "push_off_from_toe_off",
            "push_off_depth_rad", "push_off_excess_rad", "early_knee_flexion_rad", "swing_knee_flexion_rad",
            "swing_knee_extension_rate")


def features_summary(theta: np.ndarray, grf_x: np.ndarray, grf_y: np.ndarray, weight: float, dt: float,
                     last: int = 3, kinematics=None, q=None, qd=None) -> dict | None:
    """What `scbw report` and `scbw sweep` say of a run's Section 3.1 features (run_features'
    arguments): strides (how many of the last `last` right strides were measured),
    fraction_of_strides_with (per feature, the fraction that meet acceptance 2), means (of each
    measure behind the checks, MEASURES, and vgrf_peaks: the number of vertical peaks) and, with
    kinematics, heel_strike_velocity_mps (mean [horizontal, vertical], m/s). None without a
    complete stride."""
    feats = run_features(theta, grf_x, grf_y, weight, dt, last, kinematics, q, qd)
    if not feats:
        return None
    checks = [feature_checks(f) for f in feats]
    means = {"vgrf_peaks": float(np.mean([len(f["vgrf_peaks"]) for f in feats]))}
    means.update({k: float(np.mean([f[k] for f in feats])) for k in MEASURES})
    out = {"strides": len(feats),
           "fraction_of_strides_with": {k: float(np.mean([c[k] for c in checks])) for k in FEATURES},
           "means": means}
    if kinematics is not None:
        out["heel_strike_velocity_mps"] = np.mean([f["heel_strike_velocity_mps"] for f in feats], axis=0).tolist()
    return out
