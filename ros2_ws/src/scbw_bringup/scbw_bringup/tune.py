"""Tuning of the parameters the paper leaves open, with CMA-ES (package `cma`).

The scenario file's [free] table names the parameters and their bounds. Every candidate is
a full headless run through the same objects as any other run. The objective rewards a
long walk without falling, the target speed and a periodic gait; it never adds anything
to the model. Usage: scripts/scbw tune SCENARIO [--duration S] [--generations G] ...
"""
from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from scbw_core.params import Params


KNEE_STANCE_MAX = 0.35       # rad: normative stance knee flexion peaks near 20 deg (data/normative)
TRUNK_PITCH_MAX = 0.15       # rad: a trunk held at its reference strays less than ~9 deg from it (upright: leans < 9 deg)
LIMIT_MARGIN = 0.035         # rad: within 2 deg of the ankle range limit (A1) counts as resting on it
DIVERGED_PENALTY = 1e4       # added to the cost a run that blew up numerically has as a fall: it ranks below that fall
BROKEN_COST = 1e6            # a candidate whose cost cannot be computed (an exception, a NaN): below every run
RMS_CAP_DEG = 30.0           # deg: the limit-cycle RMS counts up to this (a gait with no repeating stride)
FEATURE_STRIDES = 3          # the last right strides the stride-based terms read, unless the search says (--feature-strides)
NO_STRIDE_MISS = 1.0         # each feature and normative term of a run without a complete right stride
LOOP_TEST_S = 15.0           # s: the ablation runs of loop_terms (tests/test_gait.py's walk)
LOOP_KEYS = ("cerebrocerebellum.output_scale", "vestibulospinal.output_scale")   # u_d, u_ves (Eq. 25)
NEIGHBOURS = 8               # neighbour_terms' settings per candidate, unless the search says (--neighbours)
NEIGHBOUR_SIGMA = 0.02       # their spread in the search's coordinates (--neighbour-sigma), stage 101's --sigma
NEIGHBOUR_DURATION_S = 10.0  # s each runs (--neighbour-duration): most falls of a fit's neighbours come by then
                             # (the default's 24 draws of `scbw sweep --random 24 --sigma 0.02`: 20 fall within 12 s,
                             # all of them within 10 s)
NEIGHBOUR_SEED = 1           # the draws' seed when evaluate_robust is not given one (tune() gives its --seed)


def posture_terms(params: Params, q: np.ndarray, grf_y: np.ndarray) -> dict:
    """Human-likeness of a run's posture, for the tuner's optional posture term:
    knee_excess = mean over stance samples of the knee flexion beyond KNEE_STANCE_MAX (rad),
    trunk_excess = mean |trunk pitch - theta_tr,ref| beyond TRUNK_PITCH_MAX (rad): the lean away from
    the vestibulospinal reference of Eq. 24 (upright in normal walking, 0.7 rad in bent walking, App. C.2),
    ankle_at_limit = fraction of leg samples with the ankle within LIMIT_MARGIN of a limit of A1."""
    from scbw_body.kinematics import PITCH, leg_angles
    from scbw_body.ground import contact_signal

    theta = leg_angles(q)
    stance = contact_signal(grf_y[:, 0::2], grf_y[:, 1::2]) > 0.0
    flex = np.clip(-theta[..., 1] - KNEE_STANCE_MAX, 0.0, None)
    knee_excess = float(flex[stance].mean()) if stance.any() else 0.0
    away = np.abs(q[:, PITCH] - params.vestibulospinal.theta_tr_ref)
    trunk_excess = float(np.clip(away - TRUNK_PITCH_MAX, 0.0, None).mean())
    lim = params.ankle_limit
    ankle = theta[..., 0]
    at_limit = (ankle > lim.theta_max - LIMIT_MARGIN) | (ankle < lim.theta_min + LIMIT_MARGIN)
    return {"knee_excess_rad": knee_excess, "trunk_excess_rad": trunk_excess,
            "ankle_at_limit": float(at_limit.mean()) if lim.enabled else 0.0}


def timing_terms(params: Params, grf_y: np.ndarray, target_speed: float) -> dict:
    """How the gait's events sit in the pattern generator's cycle, for the tuner's optional
    timing term (Section 2.2.1: the five epochs are "almost, but not precisely synchronous with
    each phase in a gait"; heel strike ends FOW and starts LOA, weight acceptance).
    strike_phase_error = mean distance (cycles, 0..0.5) of each heel strike's phase from the end
    of FOW (PatternGenerator.forward_end_phase), stance_fraction_error = |stance fraction of the
    feet - the normative foot-off (data/normative, cycle_events.csv, at target_speed's class)|.
    The first pattern-generator cycle (the start's transient) is left out; a run with no heel
    strike after it has the worst strike error, 0.5."""
    from scbw_spinal.pattern_generator import PatternGenerator
    from scbw_body.ground import contact_signal
    from . import gait
    from .report import cycle_events, leg_length, speed_class

    if params.pattern_generator.reset_on_contact:
        raise ValueError("the timing term measures strikes against the free-running pattern generator; "
                         "with the phase reset (addition A2) on it means nothing")
    dt = params.simulation.dt
    pg = PatternGenerator(params)
    first = int(round(1.0 / (pg.f_PG * dt)))
    phase = pg.phase(np.arange(grf_y.shape[0]) * dt)
    target_phase = pg.forward_end_phase()
    R_t = contact_signal(grf_y[:, 0::2], grf_y[:, 1::2])     # (n, 2): each foot's contact, Eq. 12
    errors = []
    for leg in range(2):
        strikes = gait.foot_strikes(grf_y[:, 2 * leg] > 0.0, R_t[:, leg], dt)
        strikes = strikes[strikes >= first]
        errors += list(np.abs((phase[strikes, leg] - target_phase + 0.5) % 1.0 - 0.5))
    normative = cycle_events(speed_class(target_speed, leg_length(params)))["Ipsilateral Foot Off [% cycle]"]
    settled = R_t[first:]                                    # after the first cycle, as the strikes
    stance = float(settled.mean()) if settled.size else 1.0
    return {"strike_phase_error": float(np.mean(errors)) if errors else 0.5,
            "stance_fraction_error": abs(stance - normative)}


def hip_correlation(q: np.ndarray) -> float:
    """Correlation of the right and left hip angles over a run: -1 for legs swinging in
    antiphase (walking), +1 for legs moving together (hopping); 0 for a run too short to tell."""
    from scbw_body.kinematics import leg_angles

    theta = leg_angles(q)
    r, l = theta[:, 0, 2], theta[:, 1, 2]
    if r.size < 2 or r.std() == 0.0 or l.std() == 0.0:
        return 0.0
    return float(np.corrcoef(r, l)[0, 1])


def feature_terms(strides: list[dict], fell: bool = False) -> dict:
    """By how much a run misses the paper's Section 3.1 gait features (gait_features.feature_misses),
    each the mean over its last three right strides (strides: gait_features.run_features of the run);
    a run with no complete stride, or one that fell when fell is passed (evaluate's
    falls_miss_features), misses each by NO_STRIDE_MISS."""
    from . import gait_features as gf

    misses = [] if fell else [gf.feature_misses(f) for f in strides]
    return {k: float(np.mean([m[k] for m in misses])) if misses else NO_STRIDE_MISS for k in gf.FEATURES}


def count_terms(strides: list[dict], fell: bool = False) -> dict:
    """Which of the paper's Section 3.1 gait features a run lacks, as acceptance 2 counts them
    (gait_features.feature_checks): per feature, the fraction of the strides given (strides:
    gait_features.run_features of the run's last three right strides, or of evaluate's feature_strides)
    that fail the check, 0 to 1. The feature term
    (feature_terms) adds up misses in BW, rad and stride fractions, so a search can trade a feature
    it has for a smaller miss of another (docs/MODEL.md, Tuning: stage 44 gave up the two
    ground-reaction features for the knee's, as then measured); this term counts each feature alike. A run that falls
    when fell is passed, or has no complete stride, lacks each (1)."""
    from . import gait_features as gf

    if fell or not strides:
        return {k: 1.0 for k in gf.FEATURES}
    checks = [gf.feature_checks(f) for f in strides]
    return {k: float(np.mean([not c[k] for c in checks])) for k in gf.FEATURES}


def knee_terms(strides: list[dict], fell: bool = False) -> dict:
    """How far the early-stance knee stays from the flexion Section 3.1's feature needs (docs/MODEL.md,
    Findings: the knee in its lock): knee_above_flexion_rad, the mean over the last three right strides
    (strides: gait_features.run_features of the run) of max(0, the knee's most flexed angle after its
    most extended one in early stance + EARLY_KNEE_MIN) (rad; gait_features.knee_lowest_after_peak).
    It equals the feature term's early-stance miss for a knee that flexes from straight or from its lock,
    and, unlike that miss, shrinks as a knee held past straight in its lock eases towards flexing. A run
    that falls, or has no complete stride, misses it by NO_STRIDE_MISS."""
    from . import gait_features as gf

    if fell or not strides:
        return {"knee_above_flexion_rad": NO_STRIDE_MISS}
    return {"knee_above_flexion_rad": float(np.mean([max(0.0, f["early_knee_lowest_after_peak_rad"] + gf.EARLY_KNEE_MIN)
                                                      for f in strides]))}


def lock_terms(params: Params, q: np.ndarray, qd: np.ndarray, grf_y: np.ndarray, weight: float, leg_length: float,
               fell: bool = False) -> dict:
    """How hard the right stance knee is pressed into Eq. 1's lock (docs/MODEL.md, Findings: the knee in
    its lock): knee_lock_load, the mean over the stance samples (heel strike to toe-off) of the last three
    right strides of |tau_lock| (Eq. 1, scbw_body.knee_lock.knee_lock_torque, Nm) over weight (N) x
    leg_length (m). A knee held off its lock, as a human stance knee is, has 0; normal_walking_d3's VA presses
    it past straight with 100-456 Nm (0.27 on average, 10 s). Unlike the knee term's angle, which the lock's
    stiff spring holds within a few degrees whatever the press, this falls as VA's press eases, so a
    search has a gradient out of the lock. A run that falls, or has no complete stride, misses it by
    NO_STRIDE_MISS, more than any walk's."""
    from scbw_body.kinematics import leg_angles
    from scbw_body.knee_lock import knee_lock_torque
    from . import gait_features as gf

    strides = gf.right_strides(grf_y, params.simulation.dt, FEATURE_STRIDES)
    if fell or not strides:
        return {"knee_lock_load": NO_STRIDE_MISS}
    k = params.knee_lock
    theta, theta_dot = leg_angles(q)[:, 0, 1], leg_angles(qd)[:, 0, 1]     # the right knee (rad, rad/s)
    stance = np.concatenate([np.arange(s0, off) for s0, off, _ in strides])
    tau = [abs(knee_lock_torque(theta[i], theta_dot[i], k.K_k, k.B_k, k.theta_min, k.theta_max)) for i in stance]
    return {"knee_lock_load": float(np.mean(tau)) / (weight * leg_length)}


def loading_terms(strides: list, loading: dict | None, fell: bool = False) -> dict:
    """How far in front of the right knee the ground reaction passes in loading response (docs/MODEL.md,
    Findings: the knee in its lock, "The ground holds the landing knee too"): grf_ahead_of_knee_in_loading_m,
    the mean over the last three right strides of the mean, over the first knee_loading.LOADING_FRACTION of
    the stride, of max(0, the reaction's line ahead of the knee) (m; knee_loading.knee_loading, samples with
    a load). A reaction in front of the knee extends it into its lock; a human's passes behind, which
    flexes it, so the term is 0 then, and unlike the knee's angle, which the lock's stiff spring holds
    within a few degrees, it falls continuously as the foot rolls more on its heel. A stride without a
    loaded sample in that window, a run that falls, or one without a complete stride misses it by
    NO_STRIDE_MISS (1 m, more than any walk's). strides: the last three right strides
    (gait_features.right_strides); loading: knee_loading.knee_loading over them (None without strides)."""
    from . import knee_loading as kl

    if fell or not strides:
        return {"grf_ahead_of_knee_in_loading_m": NO_STRIDE_MISS}
    ahead = loading["grf_ahead_of_knee_m"]
    per_stride = []
    for st in strides:
        window = kl.in_loading(ahead, st)
        loaded = window[np.isfinite(window)]
        per_stride.append(float(np.mean(np.maximum(loaded, 0.0))) if loaded.size else NO_STRIDE_MISS)
    return {"grf_ahead_of_knee_in_loading_m": float(np.mean(per_stride))}


def landing_terms(params: Params, q: np.ndarray, strides: list, loading: dict | None, target_speed: float,
                  fell: bool = False) -> dict:
    """How far the right foot's landing is from a heel rocker (docs/MODEL.md, Findings: "The ground holds
    the landing knee too": normal_walking_d3's foot lands 16 deg plantarflexed and flat within 10 ms,
    normal_walking_d5's heel lands first but bounces off), means over the last three right strides:
    heel_rocker_miss, of knee_loading.heel_rocker_miss (0 when the heel alone carries the load over the
    first knee_loading.HEEL_ROCKER_FRACTION of the stride, 1 on the toe or off the ground), and
    ankle_at_strike_rad, how far the ankle's dorsiflexion at heel strike lies outside the normative band
    at 0 % of the cycle (rad; data/normative's joint_rotations_deg.csv, the speed class of target_speed:
    -2.1 to 3.5 deg at free speed). Where the loading term prices the reaction's line at the knee, this
    prices the landing that puts it there. A run that falls, or has no complete stride, misses each by
    NO_STRIDE_MISS. q: the run's (n, 9) coordinates; strides, loading: as for loading_terms."""
    from . import knee_loading as kl

    if fell or not strides:
        return {"heel_rocker_miss": NO_STRIDE_MISS, "ankle_at_strike_rad": NO_STRIDE_MISS}
    heel = loading["heel_share"]
    return {"heel_rocker_miss": float(np.mean([kl.heel_rocker_miss(heel, st) for st in strides])),
            "ankle_at_strike_rad": outside_normative_at_strike(params, "ankle", q, strides, target_speed)}


def outside_normative_at_strike(params: Params, joint: str, q: np.ndarray, strides: list, target_speed: float,
                                until: float = 0.0) -> float:
    """Mean over strides (gait_features.right_strides: (strike, toe-off, next strike) sample indices) of how
    far the right leg's clinical angle of joint ("ankle" or "knee", report.clinical_angles) at heel strike lies
    outside the normative band at 0 % of the cycle (data/normative's joint_rotations_deg.csv, the speed class of
    target_speed), rad. With until > 0 (a fraction of the cycle), each stride's is the mean over the band's samples
    (every 2 % of the cycle) from the strike to until, each read at that fraction of the stride."""
    from .report import JOINTS, clinical_angles, leg_length, normative_joint, speed_class

    pct, lo, hi, _ = normative_joint(joint, speed_class(target_speed, leg_length(params)))
    inside = pct <= 100.0 * until                                   # at 0: the strike's sample alone
    per_stride = []
    for a0, _, a1 in strides:
        rows = [a0 + int(round(x / 100.0 * (a1 - a0))) for x in pct[inside]]
        angle = clinical_angles(q[rows])[:, 0, JOINTS.index(joint)]    # deg
        per_stride.append(np.mean(np.maximum(lo[inside] - angle, 0.0) + np.maximum(angle - hi[inside], 0.0)))
    return float(np.radians(np.mean(per_stride)))


def strike_knee_terms(params: Params, q: np.ndarray, strides: list, target_speed: float, fell: bool = False) -> dict:
    """How far the right knee at heel strike is from a human's (docs/MODEL.md, Findings: "The swing knee whips":
    normal_walking_d3's knee reaches its lock 9 % of a stride before the strike and lands past straight, and
    normal_walking_d5's reaches it 12 ms after, where the normative knee lands 5.6-11.2 deg flexed at free
    speed, the flexion a loading response starts from):
    knee_at_strike_rad, the mean over the last three right strides of outside_normative_at_strike for the
    knee. Where the whip term prices how fast the knee extends, this prices where the extension ends. A run
    that falls, or has no complete stride, misses it by NO_STRIDE_MISS. q: the run's (n, 9) coordinates;
    strides: gait_features.right_strides of the run."""
    if fell or not strides:
        return {"knee_at_strike_rad": NO_STRIDE_MISS}
    return {"knee_at_strike_rad": outside_normative_at_strike(params, "knee", q, strides, target_speed)}


LOADING_RESPONSE_SEARCH = 30.0   # % of the cycle: where the normative knee's loading-response flexion peak is looked for


def loading_response_window(speed: str) -> float:
    """The loading response as a fraction of the gait cycle: from heel strike to the normative mean knee's
    first flexion peak (data/normative's joint_rotations_deg.csv, the speed class speed; the largest mean
    knee flexion within the first LOADING_RESPONSE_SEARCH % of the cycle: 0.12 at free speed). Over it a
    human's knee flexes from 5-11 deg to 19-26 deg under the load."""
    from .report import normative_joint

    pct, _, _, mean = normative_joint("knee", speed)
    early = pct <= LOADING_RESPONSE_SEARCH
    return float(pct[early][int(np.argmax(mean[early]))] / 100.0)


def loading_response_terms(params: Params, q: np.ndarray, strides: list, target_speed: float,
                           fell: bool = False) -> dict:
    """How far the right knee's trajectory through loading response lies from a human's (docs/MODEL.md,
    Findings: "A knee landed flexed and at rest is extended by the load", "The knee's torque budget at
    loading"): knee_outside_loading_band_rad, the mean over the last three right strides of the mean, over
    the normative band's samples from heel strike to the end of loading response (loading_response_window;
    every 2 % of the cycle), of how far the knee's clinical flexion lies outside the normative band there
    (rad; outside_normative_at_strike up to that window, the speed class of target_speed). Where the
    strike-knee term prices one instant and the knee term the flexion after the knee's most extended angle,
    this prices the whole flexing curve:
    0 for a knee that lands flexed and flexes further under the load as a human's does; 0.29 rad (16.5 deg)
    for the default (10 s), whose knee rests in its lock through loading; a knee that lands flexed but snaps
    into its lock within 40 ms earns the first samples only. A run that falls, or has no complete stride,
    misses it by NO_STRIDE_MISS. q: the run's (n, 9) coordinates; strides: gait_features.right_strides of the run."""
    from .report import leg_length, speed_class

    if fell or not strides:
        return {"knee_outside_loading_band_rad": NO_STRIDE_MISS}
    until = loading_response_window(speed_class(target_speed, leg_length(params)))
    return {"knee_outside_loading_band_rad": outside_normative_at_strike(params, "knee", q, strides, target_speed, until)}


def normative_single_support(params: Params, target_speed: float) -> tuple[float, float]:
    """(floor, contact): the least vertical reaction a human's leg carries in single support (BW),
    the lower edge of the normative band of one foot's vertical ground reaction at its lowest between the
    opposite foot's off and its contact, and that contact as a fraction of the cycle (data/normative,
    ground_reaction_forces.csv and cycle_events.csv, the speed class of target_speed; 0.70 BW at 28 % of the
    cycle and 0.50 at free speed). Over that span one foot carries all of the body's weight."""
    from .report import cycle_events, leg_length, normative_band, speed_class

    speed = speed_class(target_speed, leg_length(params))
    events = cycle_events(speed)
    off, contact = events["Opposite Foot Off [% cycle]"], events["Opposite Foot Contact [% cycle]"]
    pct, lo, _, _ = normative_band("ground_reaction_forces.csv", "Vertical", speed)
    return float(lo[(pct >= 100.0 * off) & (pct <= 100.0 * contact)].min()), contact


def support_terms(params: Params, grf_y: np.ndarray, weight: float, strides: list, target_speed: float,
                  fell: bool = False) -> dict:
    """How far the body comes off the ground between the right heel strike and the stride's middle
    (docs/MODEL.md, Findings: "The vertical humps are the body ringing on the ground": the straight leg
    lands as a strut, and 94-101 ms after the impact both feet together carry 0.05-0.07 BW, where a human's
    one stance foot carries at least 0.70 BW): support_shortfall_bw, the mean over the last three right
    strides of max(0, the floor - the least vertical reaction of both feet between the strike and
    the normative opposite foot's contact, as a fraction of the stride (normative_single_support; BW;
    gait_features.moving_average, past the contact model's ripple)).
    0 for a leg that takes the weight and keeps it, as a human's does; 0.64 for normal_walking_d3 (10 s). A run
    that falls, or has no complete stride, misses it by NO_STRIDE_MISS. grf_y: (n, 4) vertical reactions
    of [R heel, R toe, L heel, L toe] (N); weight: body weight (N); strides: gait_features.right_strides
    of the run."""
    from .gait_features import moving_average

    if fell or not strides:
        return {"support_shortfall_bw": NO_STRIDE_MISS}
    floor, contact = normative_single_support(params, target_speed)
    both = moving_average(grf_y.sum(axis=1) / weight, params.simulation.dt)
    least = [both[a0:a0 + max(1, int(contact * (a1 - a0)))].min() for a0, _, a1 in strides]
    return {"support_shortfall_bw": float(np.mean(np.maximum(floor - np.array(least), 0.0)))}


def symmetry_terms(kin, q: np.ndarray, grf_y: np.ndarray, fell: bool = False) -> dict:
    """How much the body limps (bent walking's search 7, docs/MODEL.md "Bent-walking searches": its fit
    leans 39 deg but its hip lies 13.8 cm behind the right stance ankle and 18.4 cm ahead of the left):
    hip_asymmetry_m = |hip over the right stance ankle - hip over the left| (m), each gait.hip_over_stance_ankle
    over the single support of the run's second half (the walk has formed; tests/test_bent_walking.py reads the
    same from 10 s of 20). 0 for legs that carry the body alike. A run that falls, or in whose second half a leg
    never stands alone, misses it by NO_STRIDE_MISS (1 m, more than any limp). kin: the body's PlanarKinematics;
    grf_y: (n, 4) vertical reactions of [R heel, R toe, L heel, L toe] (N)."""
    from scbw_body.ground import contact_signal
    from .gait import hip_over_stance_ankle

    if fell:
        return {"hip_asymmetry_m": NO_STRIDE_MISS}
    n0 = len(q) // 2
    R_t = contact_signal(grf_y[n0:, 0::2], grf_y[n0:, 1::2])
    ahead = [hip_over_stance_ankle(kin, q[n0:], R_t, legs=(leg,)) for leg in (0, 1)]
    if None in ahead:
        return {"hip_asymmetry_m": NO_STRIDE_MISS}
    return {"hip_asymmetry_m": abs(ahead[0] - ahead[1])}


def whip_terms(params: Params, strides: list[dict], target_speed: float, fell: bool = False) -> dict:
    """How much faster than a human's the swing knee extends into the strike (docs/MODEL.md, Findings:
    "The swing knee whips": normal_walking_d3's knee extends three times as fast as the normative one's, into its
    lock 9 % of a stride before the strike, and the stretch of GC drops the foot; normal_walking_d5's is
    still whipping as the heel lands, and the heel bounces off): swing_knee_whip, the mean over the last
    three right strides (strides: gait_features.run_features of the run) of max(0, 1 - normative / rate),
    where rate is the stride's swing_knee_extension_rate and normative report.
    normative_swing_knee_extension_rate of the speed class of target_speed. 0 for a knee that extends no
    faster than a human's; it rises towards 1 as the extension gets faster (0.69 at three times). A run
    that falls, or has no complete stride, misses it by NO_STRIDE_MISS."""
    from .report import leg_length, normative_swing_knee_extension_rate, speed_class

    if fell or not strides:
        return {"swing_knee_whip": NO_STRIDE_MISS}
    normative = normative_swing_knee_extension_rate(speed_class(target_speed, leg_length(params)))
    return {"swing_knee_whip": float(np.mean([max(0.0, 1.0 - normative / max(f["swing_knee_extension_rate"], 1e-9))
                                              for f in strides]))}


def strike_terms(strides: list[dict]) -> dict:
    """How fast the right heel slides backwards as it strikes (docs/MODEL.md, Findings: the heel lands
    while the leg retracts faster than the body moves, and the ground then pushes it forwards, the
    opposite of braking): heel_retraction_mps, the mean over the last three right strides of
    max(0, -v_x) (m/s) of the heel's horizontal velocity at its strike (strides: gait_features.run_features
    of the run, with its kinematics). A human heel lands moving forwards or at rest, so the term is 0
    then. A run with no complete stride misses it by NO_STRIDE_MISS."""
    if not strides:
        return {"heel_retraction_mps": NO_STRIDE_MISS}
    return {"heel_retraction_mps": float(np.mean([max(0.0, -f["heel_strike_velocity_mps"][0]) for f in strides]))}


def slip_terms(params: Params, kin, a: dict, dt: float, right, fell: bool = False) -> dict:
    """How far the right foot slides backwards on the ground (docs/MODEL.md, Findings: "The stance toe slides
    back at push-off"; foot_slip.foot_slip, Eq. 31's kinetic friction acting): heel_back_m and toe_back_m, the
    mean over the right strides `right` (gait_features.right_strides) of how far each point slid backwards
    (m per stride; the default's toe 0.080, its heel 0.001, over a 20-s run). A stance foot held by static
    friction (Eq. 30's spring) costs 0. A run that falls, or has no complete stride, misses each by
    NO_STRIDE_MISS. a: the run's recorded arrays (q, qd, grf_x, grf_y)."""
    from . import foot_slip as fs

    slip = None if fell else fs.foot_slip(kin, a["q"], a["qd"], a["grf_x"], a["grf_y"], params.ground.mu_k, dt, right)
    if slip is None:
        return {"heel_back_m": NO_STRIDE_MISS, "toe_back_m": NO_STRIDE_MISS}
    return {"heel_back_m": slip["heel_back_m_per_stride"], "toe_back_m": slip["toe_back_m_per_stride"]}


def valley_terms(strides: list[dict], fell: bool = False) -> dict:
    """How far the ankle's deepest plantarflexion lies from the push-off valley of Section 3.1
    (docs/MODEL.md, Findings: with Eq. 7 as printed the swing foot drops in late swing, deeper than it
    plantarflexes at toe-off; with D5 it slaps down after heel strike): push_off_excess_rad, the mean over the last three right strides (strides:
    gait_features.run_features of the run) of gait_features' push_off_excess_rad (rad the stride's
    deepest plantarflexion lies below the deepest around toe-off). 0 when each stride's valley is at
    toe-off; it shrinks smoothly as the toe-off valley deepens or the late-swing drop lifts, where the
    feature term's stride-fraction miss jumps. A run that falls, or has no complete stride, misses it by
    NO_STRIDE_MISS, more than a walk's (normal_walking_d3's, stage 39's fit's, 0.357; normal_walking_d5's 0.31): the strides before a fall, a stumble, must not
    earn the term."""
    if fell or not strides:
        return {"push_off_excess_rad": NO_STRIDE_MISS}
    return {"push_off_excess_rad": float(np.mean([f["push_off_excess_rad"] for f in strides]))}


def hump_terms(strides: list[dict], fell: bool = False) -> dict:
    """How far the vertical reaction lies from two humps by peaks too many (docs/MODEL.md, Tuning: stage 114):
    extra_peak_bw, the mean over the right strides (strides: gait_features.run_features of the run) of how far
    each peak beyond the two most prominent stands above gait_features.VGRF_PEAK_PROMINENCE (BW): how much it
    must flatten to stop counting. 0 with two peaks or fewer (the feature and count terms price too few); it
    shrinks smoothly as an extra peak flattens, where the feature term's EXTRA_PEAK_MISS and the count term
    jump. A run that falls, or has no complete stride, misses it by NO_STRIDE_MISS."""
    from . import gait_features as gf

    if fell or not strides:
        return {"extra_peak_bw": NO_STRIDE_MISS}
    extra = [sum(p - gf.VGRF_PEAK_PROMINENCE for p in sorted(f["vgrf_peak_prominences_bw"], reverse=True)[2:])
             for f in strides]
    return {"extra_peak_bw": float(np.mean(extra))}


def propulsion_timing_terms(params: Params, strides: list[dict], target_speed: float) -> dict:
    """How far in stance the run's propulsion lies from the normative one (docs/MODEL.md, Findings:
    normal_walking_d3's horizontal force turns forwards and peaks half a stance early): propulsion_onset and
    propulsion_peak, the mean over the last three right strides (strides: gait_features.run_features
    of the run) of |the stride's - the normative stance's| (fractions of stance; gait_features.
    propulsion_timing, report.normative_propulsion_timing of the speed class of target_speed).
    A run with no complete stride misses each by NO_STRIDE_MISS."""
    from .report import leg_length, normative_propulsion_timing, speed_class

    if not strides:
        return {"propulsion_onset": NO_STRIDE_MISS, "propulsion_peak": NO_STRIDE_MISS}
    onset, peak = normative_propulsion_timing(speed_class(target_speed, leg_length(params)))
    return {"propulsion_onset": float(np.mean([abs(f["propulsion_onset_stance"] - onset) for f in strides])),
            "propulsion_peak": float(np.mean([abs(f["propulsion_peak_stance"] - peak) for f in strides]))}


def normative_terms(params: Params, a: dict, weight: float, target_speed: float) -> dict:
    """How far a run's mean right-leg gait cycle lies from the normative one (data/normative, the
    speed class of target_speed; Fig. 4c and 4e make this comparison by eye): a tracking term in
    the manner of SCONE's, smoother than the feature term (feature_terms), whose push-off timing
    jumps when the deepest plantarflexion moves from one part of the stride to another. Each is an
    RMS over the 51 points (heel strike to heel strike, the grid of report.mean_cycle) of the mean
    of the last three right strides: grf_bw = of the vertical and the horizontal ground reaction
    together (BW), joints_rad = of the hip, knee and ankle angles together (rad, in the clinical
    convention of report.clinical_angles). A run with no complete stride misses each by NO_STRIDE_MISS."""
    from . import gait_features as gf
    from .report import JOINTS, clinical_angles, leg_length, mean_cycle, normative_band, normative_joint, speed_class

    strides = gf.right_strides(a["grf_y"], params.simulation.dt, FEATURE_STRIDES)
    if not strides:
        return {"grf_bw": NO_STRIDE_MISS, "joints_rad": NO_STRIDE_MISS}
    speed = speed_class(target_speed, leg_length(params))
    grf = {"Vertical": a["grf_y"], "Anterior/Posterior": a["grf_x"]}
    grf_err = [mean_cycle((f[:, 0] + f[:, 1]) / weight, strides) - normative_band("ground_reaction_forces.csv", label,
                                                                                    speed)[3]
               for label, f in grf.items()]
    clin = clinical_angles(a["q"])
    joint_err = [np.radians(mean_cycle(clin[:, 0, j], strides) - normative_joint(joint, speed)[3])
                 for j, joint in enumerate(JOINTS)]
    return {"grf_bw": float(np.sqrt(np.mean(np.square(grf_err)))),
            "joints_rad": float(np.sqrt(np.mean(np.square(joint_err))))}


def loop_terms(params: Params, duration: float) -> dict:
    """Whether the supraspinal loops carry the walk (Section 2.2.3; tests/test_gait.py): the run
    repeated without the cerebro-cerebellar channel (u_d = 0) and without the vestibulospinal
    reflex (u_ves = 0), for min(duration, LOOP_TEST_S). Each term is the fraction of that time the
    ablated body stays up beyond half of it (0 when it falls in the first half, 0.5 when it never falls)."""
    from .headless import Simulation

    d = min(duration, LOOP_TEST_S)
    out = {}
    for key in LOOP_KEYS:
        sim = Simulation(params.with_values({key: 0.0}, origin="tuning: a supraspinal loop switched off"),
                         keep_muscles=False)
        try:
            sim.run(d)
            t = sim.fall_time if sim.fell else d
        finally:
            sim.close()
        out[key] = max(0.0, t / d - 0.5)
    return out


def neighbour_terms(params: Params, n: int, sigma: float, seed: int | list[int], duration: float) -> dict:
    """How much of a candidate's neighbourhood walks (docs/MODEL.md, Tuning: stage 104): n settings
    around params, each moving every value of its [free] table at once by sigma in the search's
    coordinates (sweep.random_settings, the draws of `scbw sweep --random N --sigma S --seed SEED`;
    the same seed gives every candidate of a search the same directions, so their costs compare; an
    int, or a list of them, as numpy's default_rng takes: generation_weights), each run headless for
    `duration` s from Appendix C's start, at the candidate's dt (not at dt/2 under --dt-halving).
    neighbour_falls: the fraction of the n runs that fall; neighbour_features_missing: the mean over
    the n of the fraction of Section 3.1's five features (gait_features.FEATURES) missing on their
    last three right strides, counted per stride (sweep.run_setting, as `scbw sweep` reports them),
    all five for a run that falls or has no complete stride. A fit on a narrow peak (stage 101's: 20
    of 24 draws at sigma 0.02 fall) pays for it; one whose values can be moved as a user would move
    them, and still walks, does not."""
    from .sweep import random_settings, run_setting

    falls, missing = [], []
    for values in random_settings(params, n, sigma, seed):
        run = run_setting(params.with_values(values, origin="tuning: a neighbour of the candidate"), duration)
        features = None if run["fell"] else run["gait_features"]      # a fall misses all five
        falls.append(1.0 if run["fell"] else 0.0)
        missing.append(1.0 - float(np.mean(list(features["fraction_of_strides_with"].values()))) if features
                       else NO_STRIDE_MISS)
    return {"neighbour_falls": float(np.mean(falls)), "neighbour_features_missing": float(np.mean(missing))}


def evaluate(params: Params, duration: float, target_speed: float,
             posture_weight: float = 0.0, timing_weight: float = 0.0, speed_weight: float = 10.0,
             rms_weight: float = 1.0, feature_weight: float = 0.0, loop_weight: float = 0.0,
             normative_weight: float = 0.0, strike_weight: float = 0.0,
             propulsion_timing_weight: float = 0.0, valley_weight: float = 0.0,
             count_weight: float = 0.0, knee_weight: float = 0.0, lock_weight: float = 0.0,
             loading_weight: float = 0.0, landing_weight: float = 0.0, whip_weight: float = 0.0,
             strike_knee_weight: float = 0.0, support_weight: float = 0.0, flight_weight: float = 100.0,
             loading_response_weight: float = 0.0, symmetry_weight: float = 0.0, slip_weight: float = 0.0,
             hump_weight: float = 0.0, falls_miss_features: bool = False,
             feature_strides: int = FEATURE_STRIDES) -> tuple[float, dict]:
    """Run one candidate; return (cost, summary). Lower cost is better.

    cost = 10 x (distance short of target_speed x duration, m) + 10 x (time lost by a fall, s)
         + flight_weight (100 unless given, as stages 1-79 ran) x the fraction of time with both feet off
           the ground + 5 x each foot-strike
           that follows one of the same foot (a walk, not hopping) + 10 x (1 + the correlation of the
           two hip angles: legs in antiphase) + 5 x each heel strike
           fewer than the pattern generator's two per cycle, less two, over the time walked
         + for a run that does not fall: speed_weight x |mean speed - target| (m/s) + rms_weight x the
           limit-cycle RMS (deg, capped at 30) + 10 x the stride period's relative mismatch with 1/f_PG
           (the gait should be entrained by the pattern generator) + 10 if strikes do not alternate
         + posture_weight x (knee_excess + trunk_excess (rad) + ankle_at_limit) of posture_terms
         + timing_weight x (strike_phase_error (cycles) + stance_fraction_error) of timing_terms
         + feature_weight x the sum of feature_terms (BW, rad and stride fractions short of Section 3.1's
           gait features)
         + normative_weight x the sum of normative_terms (BW and rad of RMS from the normative gait cycle)
         + strike_weight x strike_terms (m/s of backward heel velocity at the right heel's strikes)
         + propulsion_timing_weight x the sum of propulsion_timing_terms (stance fractions by which the
           horizontal force turns forwards and peaks away from the normative stance's)
         + valley_weight x valley_terms (rad by which the deepest plantarflexion lies below the deepest
           around toe-off)
         + hump_weight x hump_terms (BW by which the vertical reaction's peaks beyond two stand above the
           prominence that makes them count)
         + count_weight x the sum of count_terms (per feature, the fraction of the last three right strides
           without it; a run that falls lacks each)
         + knee_weight x knee_terms (rad by which the early-stance knee stays above the flexion the
           feature needs, after its most extended moment)
         + lock_weight x lock_terms (the right stance knee's mean lock torque, Eq. 1, over weight x leg length)
         + loading_weight x loading_terms (m by which the ground reaction passes in front of the right knee
           in loading response)
         + landing_weight x the sum of landing_terms (the heel's missing share of the first load, and rad of
           the ankle at heel strike outside the normative band)
         + whip_weight x whip_terms (how much faster than a human's the swing knee extends into the strike)
         + strike_knee_weight x strike_knee_terms (rad of the knee at heel strike outside the normative band)
         + support_weight x support_terms (BW by which both feet's vertical reaction drops, in the first half
           of the right stride, below the least a human's stance leg carries)
         + loading_response_weight x loading_response_terms (rad by which the right knee lies outside the
           normative band from heel strike to the end of loading response)
         + symmetry_weight x symmetry_terms (m by which the hip's place over the stance ankle differs between
           the legs: a limp)
         + slip_weight x the sum of slip_terms (m per stride by which the right heel and toe slide backwards
           on the ground, Eq. 31 acting)
         + loop_weight x the sum of loop_terms (the walk goes on without a supraspinal loop; two more runs).
    The feature, strike, propulsion-timing, valley, hump, count, knee and whip terms read the last feature_strides right
    strides (FEATURE_STRIDES, 3, as stages 1-97 ran; more prices a feature that comes and goes over the walk,
    stage 96's fit). With falls_miss_features a run that falls misses each feature term by NO_STRIDE_MISS: the strides
    before a fall earn nothing (without it, as stages 1-42 ran, a body that falls in two seconds with
    good-looking strides can cost less than a walk that misses a feature by much).
    A run that blew up numerically (docs/MODEL.md, C18) is priced as the fall it also is, plus
    DIVERGED_PENALTY, so it ranks below that fall (until 2026-12-20 it cost DIVERGED_COST = 1e4 flat,
    less than a fall once the term weights were heavy); a cost that is not a number is BROKEN_COST.
    """
    from scbw_body.kinematics import leg_angles
    from . import gait_features as gf
    from . import knee_loading as kl
    from .headless import Simulation
    from .run import summary_of

    sim = Simulation(params, keep_muscles=False)
    try:
        sim.run(duration)
        a = sim.rec.arrays()
        s = summary_of(sim, a)
        s["hip_correlation"] = hip_correlation(a["q"])
        if posture_weight:
            s["posture"] = posture_terms(params, a["q"], a["grf_y"])
        if timing_weight:
            s["timing"] = timing_terms(params, a["grf_y"], target_speed)
        if any((feature_weight, strike_weight, propulsion_timing_weight, valley_weight, hump_weight, count_weight,
                knee_weight, whip_weight)):   # the terms of the last feature_strides right strides, measured once
            strides = gf.run_features(leg_angles(a["q"]), a["grf_x"], a["grf_y"], sim.weight, sim.dt,
                                      last=feature_strides, kinematics=sim.body.kin, q=a["q"], qd=a["qd"])
        if feature_weight:
            s["features"] = feature_terms(strides, falls_miss_features and s["fell"])
        if normative_weight:
            s["normative"] = normative_terms(params, a, sim.weight, target_speed)
        if strike_weight:
            s["strike"] = strike_terms(strides)
        if propulsion_timing_weight:
            s["propulsion_timing"] = propulsion_timing_terms(params, strides, target_speed)
        if valley_weight:
            s["valley"] = valley_terms(strides, s["fell"])
        if hump_weight:
            s["humps"] = hump_terms(strides, s["fell"])
        if count_weight:
            s["counts"] = count_terms(strides, s["fell"])
        if knee_weight:
            s["knee"] = knee_terms(strides, s["fell"])
        if lock_weight:
            s["lock"] = lock_terms(params, a["q"], a["qd"], a["grf_y"], sim.weight, sim.body.anth.leg_length, s["fell"])
        if whip_weight:
            s["whip"] = whip_terms(params, strides, target_speed, s["fell"])
        if loading_weight or landing_weight or strike_knee_weight or support_weight or loading_response_weight \
                or slip_weight:
            # the last FEATURE_STRIDES right strides, found once (these terms do not take feature_strides)
            right = gf.right_strides(a["grf_y"], sim.dt, FEATURE_STRIDES)
        if loading_weight or landing_weight:   # how the stance knee is loaded, measured once for both terms
            loading = kl.knee_loading(sim.body.kin, a["q"], a["qd"], a["grf_x"], a["grf_y"], sim.weight,
                                      right) if right else None
        if loading_weight:
            s["loading"] = loading_terms(right, loading, s["fell"])
        if landing_weight:
            s["landing"] = landing_terms(params, a["q"], right, loading, target_speed, s["fell"])
        if strike_knee_weight:
            s["strike_knee"] = strike_knee_terms(params, a["q"], right, target_speed, s["fell"])
        if support_weight:
            s["support"] = support_terms(params, a["grf_y"], sim.weight, right, target_speed, s["fell"])
        if loading_response_weight:
            s["loading_response"] = loading_response_terms(params, a["q"], right, target_speed, s["fell"])
        if symmetry_weight:
            s["symmetry"] = symmetry_terms(sim.body.kin, a["q"], a["grf_y"], s["fell"])
        if slip_weight:
            s["slip"] = slip_terms(params, sim.body.kin, a, sim.dt, right, s["fell"])
    finally:
        sim.close()
    t_end = s["fall_time_s"] if s["fell"] else duration
    walked = min(max(s["distance_m"], 0.0), 2.0 * target_speed * t_end)   # a diverging run earns nothing
    cost = 10.0 * max(target_speed * duration - walked, 0.0) + 10.0 * (duration - t_end)
    cost += flight_weight * s["flight_fraction"] + 5.0 * s["alternation_errors"]    # walking, not hopping
    cost += 10.0 * (1.0 + s["hip_correlation"])                               # legs in antiphase, not hopping
    expected = 2.0 * params.pattern_generator.f_PG * t_end - 2.0           # heel strikes of both feet
    cost += 5.0 * max(expected - (s["strides"] + s["left_strikes"]), 0.0)  # steps, not shuffling
    priced = (("posture", posture_weight), ("timing", timing_weight), ("features", feature_weight),
              ("normative", normative_weight), ("strike", strike_weight), ("propulsion_timing", propulsion_timing_weight),
              ("valley", valley_weight), ("counts", count_weight), ("knee", knee_weight),
              ("lock", lock_weight), ("loading", loading_weight), ("landing", landing_weight),
              ("whip", whip_weight), ("strike_knee", strike_knee_weight), ("support", support_weight),
              ("loading_response", loading_response_weight), ("symmetry", symmetry_weight),
              ("slip", slip_weight), ("humps", hump_weight))
    for key, weight in priced:          # each term that was measured above, in this order
        if weight:
            cost += weight * sum(s[key].values())
    if loop_weight:
        s["loops"] = loop_terms(params, duration)
        cost += loop_weight * sum(s["loops"].values())
    if not s["fell"]:
        cost += speed_weight * abs(s["mean_speed_mps"] - target_speed)
        rms = s["limit_cycle_rms_deg"]
        cost += rms_weight * (RMS_CAP_DEG if rms is None else min(rms, RMS_CAP_DEG))
        period = s["stride_period_s"]
        T_PG = 1.0 / params.pattern_generator.f_PG
        cost += 10.0 if period is None else 10.0 * min(abs(period - T_PG) / T_PG, 1.0)
        cost += 0.0 if s["strikes_alternate"] else 10.0
    if s["diverged"]:   # it fell (sim.fell): priced as that fall, and below it
        cost += DIVERGED_PENALTY
    if not math.isfinite(cost):   # CMA-ES ranks costs: a NaN would rank anywhere, and max() of dt_halving drops it
        return BROKEN_COST, dict(s, error=f"cost {cost}")
    return cost, s


def perturbed_starts(params: Params, delta: float) -> list[Params]:
    """The starts a candidate is run from: Appendix C's initial state and, for delta > 0 (rad),
    three more with one hip angle changed: the right hip by +delta and by -delta, the left by +delta."""
    if delta <= 0.0:
        return [params]
    r, l = params.initial_state.theta_right, params.initial_state.theta_left
    changes = [{"initial_state.theta_right[2]": float(r[2] + delta)}, {"initial_state.theta_right[2]": float(r[2] - delta)},
               {"initial_state.theta_left[2]": float(l[2] + delta)}]
    return [params] + [params.with_values(c, origin=f"--start-perturbation {delta:g}: the start with a hip angle "
                                                    f"changed by {delta:g} rad") for c in changes]


def evaluate_robust(params: Params, duration: float, target_speed: float, dt_halving: bool,
                    start_perturbation: float = 0.0, **weights) -> tuple[float, dict]:
    """evaluate(), made to count what a gait is rather than what one run happened to do.

    With dt_halving, also at half the physics step, and the worse of the two counts (a gait that
    only exists at one step size is a numerical accident, not a gait: acceptance test 4 of the
    walking issue). With start_perturbation delta > 0, also from the three starts of
    perturbed_starts, and the mean cost of the four runs counts: an unstable gait can be fitted
    to walk long from one start (a 1e-4-rad change of a hip angle halved an earlier default's walk,
    docs/MODEL.md), so the mean rewards gaits that walk from every start. The summary is the
    one of Appendix C's start, with its cost ("cost_nominal_start") and "perturbed_starts": the
    other starts' costs and fall times. `weights`: evaluate()'s keyword weights; the loop term is
    computed (at dt) on Appendix C's start only, or with loop_all_starts on each of the starts and
    averaged ("loops_by_start" has each), and added to the mean: a gait that needs a loop from one
    start can walk on without it from another (tuning stage 81). With neighbour_weight, plus that
    weight x the sum of neighbour_terms(params, neighbours, neighbour_sigma, neighbour_seed,
    neighbour_duration) (its defaults NEIGHBOURS, NEIGHBOUR_SIGMA, NEIGHBOUR_SEED,
    NEIGHBOUR_DURATION_S): a gait that walks only on a narrow peak of the parameters pays for it
    (tuning stage 104)."""
    loop_weight = weights.pop("loop_weight", 0.0)
    loop_all_starts = weights.pop("loop_all_starts", False)
    neighbour_weight = weights.pop("neighbour_weight", 0.0)
    neighbours = weights.pop("neighbours", NEIGHBOURS)
    neighbour_sigma = weights.pop("neighbour_sigma", NEIGHBOUR_SIGMA)
    neighbour_seed = weights.pop("neighbour_seed", NEIGHBOUR_SEED)
    neighbour_duration = weights.pop("neighbour_duration", NEIGHBOUR_DURATION_S)
    runs = []
    starts = perturbed_starts(params, start_perturbation)
    for p in starts:
        cost, s = evaluate(p, duration, target_speed, **weights)
        if dt_halving and not s.get("diverged") and cost < BROKEN_COST:
            half = p.with_values({"simulation.dt": p.simulation.dt / 2.0}, origin="tuning candidate at dt/2")
            cost2, s2 = evaluate(half, duration, target_speed, **weights)
            s = dict(s, dt_half=s2)
            cost = max(cost, cost2)
        runs.append((cost, s))
    cost, s = runs[0]
    if len(runs) > 1:
        s = dict(s, cost_nominal_start=cost,
                 perturbed_starts=[{"cost": c, "fall_time_s": x["fall_time_s"]} for c, x in runs[1:]])
        cost = sum(c for c, _ in runs) / len(runs)
    if loop_weight and not any(x.get("diverged") for _, x in runs) and cost < BROKEN_COST:
        by_start = [loop_terms(p, duration) for p in (starts if loop_all_starts else starts[:1])]
        s = dict(s, loops={k: sum(t[k] for t in by_start) / len(by_start) for k in LOOP_KEYS})
        if loop_all_starts:
            s["loops_by_start"] = by_start
        cost += loop_weight * sum(s["loops"].values())
    if neighbour_weight and not any(x.get("diverged") for _, x in runs) and cost < BROKEN_COST:
        s = dict(s, neighbours=neighbour_terms(params, neighbours, neighbour_sigma, neighbour_seed,
                                               neighbour_duration))
        cost += neighbour_weight * sum(s["neighbours"].values())
    return cost, s


def _worker(args):
    params, changes, duration, target, dt_halving, start_perturbation, weights = args
    try:
        cost, s = evaluate_robust(params.with_values(changes, origin="tuning candidate"), duration, target, dt_halving,
                                  start_perturbation, **weights)
    except Exception as exc:  # a candidate that breaks the simulation is simply a bad candidate
        return BROKEN_COST, {"error": repr(exc)}
    if not math.isfinite(cost):   # a backstop to evaluate()'s own check
        return BROKEN_COST, dict(s, error=f"cost {cost}")
    return cost, s


def toml_value(v) -> str:
    """A parameter value (number, bool, string or nested list) in TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)          # TOML's basic string; no surrogate-pair escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def scenario_text(params: Params, values: dict, name: str, description: str, header: str = "") -> str:
    """A scenario file (TOML) of `params` with `values` ({"section.key[i]": number}) applied: every
    key the scenario file sets or whose value differs from the base parameter file's, and params'
    [free] table, with `header`'s lines as comments on top. load_scenario of it gives
    params.with_values(values), and keeps giving the scenario's own keys if the base file changes."""
    from scbw_core.params import PARAMS_FILE, ParamError, load_params, read_toml
    tuned = params.with_values(values).as_dict()
    pinned: set = set()
    for source in params.source_files[1:]:      # the scenario and any it extends
        try:
            pinned |= {(sec, k) for sec, table in read_toml(Path(source)).items()
                       if isinstance(table, dict) and sec != "free" for k in table}
        except ParamError:           # a scenario file has gone since it was loaded: its values are all here
            pass
    base_path = Path(params.source_files[0]).resolve() if params.source_files else PARAMS_FILE.resolve()
    base = load_params(base_path).as_dict()
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += [f"name = {toml_value(name)}", f"description = {toml_value(description)}"]
    if base_path != PARAMS_FILE.resolve():
        lines.append(f"base = {toml_value(str(base_path))}")
    if params.duration_s is not None:
        lines.append(f"duration_s = {toml_value(params.duration_s)}")
    for section, table in tuned.items():
        changed = {k: v for k, v in table.items() if v != base[section].get(k) or (section, k) in pinned}
        if changed:
            lines += ["", f"[{section}]"] + [f"{k} = {toml_value(v)}" for k, v in changed.items()]
    if params.free:
        lines += ["", "[free]"] + [f"{toml_value(k)} = [{toml_value(lo)}, {toml_value(hi)}]"
                                   for k, (lo, hi) in params.free.items()]
    return "\n".join(lines) + "\n"


WRITTEN_BY = "Written by scbw tune (scbw_bringup.tune.write_best)"     # the first line of the scenario it writes


MEAN_SUFFIX = "_mean"         # write_best: OUT_mean.toml, the scenario of the search's mean


def best_scenario_path(params: Params, out: Path, mean: bool = False) -> Path:
    """Where write_best puts the scenario of the best candidate: `out` with .toml (with mean, of the
    search's mean: OUT_mean.toml). Raises ValueError when that would overwrite the tuned scenario or
    a file scbw tune did not write."""
    path = out.with_name(out.stem + MEAN_SUFFIX + ".toml") if mean else out.with_suffix(".toml")
    what = "the search's mean" if mean else "the best candidate"
    if path.resolve() in {Path(f).resolve() for f in params.source_files}:
        raise ValueError(f"--out {out}: {what}'s scenario would go to {path}, the scenario being "
                         "tuned; give another --out")
    if path.exists() and not path.read_text(errors="replace").startswith(f"# {WRITTEN_BY}"):
        raise ValueError(f"--out {out}: {what}'s scenario would overwrite {path}, which scbw tune did "
                         "not write; give another --out")
    return path


def write_best(params: Params, best: dict, out: Path) -> None:
    """The best candidate so far: `out` (JSON: cost, values, summary, generation, and the search's
    mean_values after mean_generation) and, beside it with .toml, a scenario that runs it (`scbw run
    OUT.toml`) and can be tuned on; and one of the mean, OUT_mean.toml (best_scenario_path)."""
    out.write_text(json.dumps(best, indent=2))
    gen = best.get("generation")
    source = params.source_files[-1] if params.source_files else params.scenario_name
    best_scenario_path(params, out).write_text(scenario_text(
        params, best["values"], f"{params.scenario_name}_best",
        f"the best of scbw tune on {params.scenario_name}: cost {best['cost']:.2f}"
        + (f" in generation {gen + 1}" if gen is not None else ""),
        header=f"{WRITTEN_BY} beside {out.name}, from the scenario\n{source}."))
    if "mean_values" in best:
        best_scenario_path(params, out, mean=True).write_text(scenario_text(
            params, best["mean_values"], f"{params.scenario_name}{MEAN_SUFFIX}",
            f"the search's mean of scbw tune on {params.scenario_name} after generation "
            f"{best['mean_generation'] + 1} (not itself run by the search)",
            header=f"{WRITTEN_BY} beside {out.name}, from the scenario\n{source}."))


def generation_weights(weights: dict, seed: int, gen: int, neighbour_redraw: bool = False) -> dict:
    """evaluate_robust's weights for generation `gen` (from 0) of a search with `seed`: with a
    neighbour_weight, its neighbour_seed, the search's seed (one set of draws for the whole search) or,
    with neighbour_redraw, [seed, gen + 1] (new draws each generation, the same for all its candidates;
    not [seed, gen]: numpy pads a seed list with zeros, so [seed, 0] would draw as seed does)."""
    if not weights.get("neighbour_weight"):
        return weights
    return dict(weights, neighbour_seed=[seed, gen + 1] if neighbour_redraw else seed)


def tune(params: Params, duration: float, generations: int, popsize: int, sigma0: float, seed: int,
         target_speed: float, out: Path, workers: int = 2, dt_halving: bool = False,
         start_perturbation: float = 0.0, log=print, **weights) -> dict:
    """CMA-ES over the scenario's [free] parameters (each mapped to [0, 1], log-scaled when its
    range spans a factor of 20 or more); every candidate is evaluate_robust(..., **weights).
    After every generation the best so far is written to `out`, and as a scenario beside it (`out`
    with .toml, write_best), with mean_values, the search's mean after that generation
    (mean_generation; OUT_mean.toml), so a search stopped at any point leaves its last mean (under
    neighbour_redraw the lowest cost seen is partly a lucky draw, and the mean is the better estimate).
    With a neighbour_weight, the neighbours' draws take `seed` (neighbour_terms): the same directions
    for every candidate of the search; with neighbour_redraw, new ones each generation, seeded with
    [seed, generation + 1], the same for every candidate of that generation (stage 104's fit, searched
    with one set of 6, had none of its 6 fall and 11 of 24 other draws)."""
    import cma

    neighbour_redraw = weights.pop("neighbour_redraw", False)

    names = list(params.free)
    if not names:
        raise ValueError("the scenario has no [free] parameters to tune")
    to_x, z0 = unit_coordinates(params)
    es = cma.CMAEvolutionStrategy(z0.tolist(), sigma0, {"bounds": [0.0, 1.0], "popsize": popsize,
                                                        "seed": seed, "verbose": -9})
    best = {"cost": math.inf}
    history = []
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(workers) as pool:
        for gen in range(generations):
            zs = es.ask()
            cands = [dict(zip(names, to_x(z).tolist())) for z in zs]
            w = generation_weights(weights, seed, gen, neighbour_redraw)
            results = pool.map(_worker, [(params, c, duration, target_speed, dt_halving, start_perturbation, w)
                                         for c in cands])
            costs = [r[0] for r in results]
            es.tell(zs, costs)
            i = int(np.argmin(costs))
            improved = costs[i] < best["cost"]
            if improved:
                best = {"cost": costs[i], "values": cands[i], "summary": results[i][1], "generation": gen}
            # the search's mean after this generation, mapped into the bounds as cma maps candidates
            # (xfavorite): under a cost that is redrawn (neighbour_redraw) the lowest cost seen is partly
            # luck, and the mean is CMA-ES's estimate of the best
            best["mean_values"] = dict(zip(names, to_x(np.asarray(es.result.xfavorite)).tolist()))   # in bounds
            best["mean_generation"] = gen
            write_best(params, best, out)
            history.append({"generation": gen, "best": costs[i], "median": float(np.median(costs))})
            s = best.get("summary", {})
            log(f"gen {gen + 1}/{generations}  best {best['cost']:.2f}  this {costs[i]:.2f}  "
                f"speed {s.get('mean_speed_mps', float('nan')):.2f} m/s  fell {s.get('fell')}  "
                f"({time.perf_counter() - t0:.0f} s)")
            if es.stop():
                break
    best["history"] = history
    if "values" in best:
        write_best(params, best, out)
    else:
        out.write_text(json.dumps(best, indent=2))
    return best


LOG_SCALE_RATIO = 20.0     # a [free] range from lo > 0 to hi >= this x lo is searched in log scale


def unit_coordinates(params: Params):
    """The search's coordinates of the scenario's [free] values (in table order), each mapped to
    [0, 1]: linearly, or in log scale when its range runs from lo > 0 to hi >= LOG_SCALE_RATIO lo
    (an activation length in [0.02, 1.2] m, a gain in [0.1, 100]), so that a step of sigma moves a
    small value by as large a fraction as a large one. Returns (to_x, z0): the map from coordinates
    z (array) to values, and the scenario's own values' coordinates, clipped to [0, 1]."""
    names = list(params.free)
    lo = np.array([params.free[n][0] for n in names])
    hi = np.array([params.free[n][1] for n in names])
    log_scale = np.array([lo_ > 0 and hi_ / lo_ >= LOG_SCALE_RATIO for lo_, hi_ in zip(lo, hi)])
    # the log-scale formulas see only the log-scale entries' values (no warnings from the others)
    lo_log, ratio = np.where(log_scale, lo, 1.0), np.where(log_scale, hi / np.where(log_scale, lo, 1.0), np.e)

    def to_x(z):
        return np.where(log_scale, lo_log * ratio ** np.asarray(z), lo + np.asarray(z) * (hi - lo))
    x0 = np.array([_current(params, n) for n in names])
    x0_log = np.where(log_scale, np.clip(x0, lo, hi), 1.0)
    z0 = np.where(log_scale, np.log(x0_log / lo_log) / np.log(ratio), (x0 - lo) / (hi - lo))
    return to_x, np.clip(z0, 0.0, 1.0)


def _current(params: Params, path: str) -> float:
    from scbw_core.params import parse_path

    section, key, index = parse_path(path.replace("[*]", "[0]"), "free")
    v = params.values[section][key]
    for i in index:
        v = v[i]
    return float(v)
