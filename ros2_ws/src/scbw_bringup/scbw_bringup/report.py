"""`scbw report RUN.mcap [--out DIR] [--compare OTHER.mcap]`: the paper's figures (Figs. 4-7)
and gait metrics of a recording, beside normative human data, as PNGs, metrics.json and an
index.html page; two analyses of the stance knee (docs/MODEL.md, Findings: the knee in its lock):
the cerebro-cerebellar COM channel recomputed from the recorded body states (com_channel), and how
the ground loads the knee (knee_loading); and how far the stance foot slides on the ground while
loaded (foot_slip). It reads the file only, so it works on replays and on files made elsewhere.

Sign conventions: the model's joint angles (Eq. 18) become clinical ones for every
comparison with normative data: hip = thigh flexion from the vertical (the model's
theta_h - phi_trunk; normative: hip flexion - pelvic tilt, the thigh's inclination),
knee flexion = -theta_k, ankle dorsiflexion = theta_a (both zero with the shank
perpendicular to the foot's sole).
"""
from __future__ import annotations

import csv
import html
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scbw_body.kinematics import PITCH, leg_angles
from scbw_core import messages as M
from scbw_core.params import PROJECT_ROOT, ParamError, load_params

from . import gait
from . import foot_slip as fs
from . import knee_loading as kl
from .reading import RecordingError, body_run, muscle_run, read_messages, windows

NORMATIVE_DIR = PROJECT_ROOT / "data" / "normative"
REQUIRED = ["/scbw/body_state"]
OPTIONAL = ["/scbw/muscle_state", "/scbw/spinal_state", "/scbw/u_alpha", "/scbw/voluntary_pulse"]
MUSCLES = ("IP", "GM", "BFS", "VA", "TA", "SO", "RF", "BFL", "GC")
JOINTS = ("hip", "knee", "ankle")
# Schwartz et al. (2008) group speeds by nondimensional speed v / sqrt(g L_leg); these bin edges
# (approximate, docs/MODEL.md) pick the normative class of a run
SPEED_CLASSES = [("VerySlow", 0.0), ("Slow", 0.23), ("Free", 0.35), ("Fast", 0.48), ("VeryFast", 0.60)]
# EMG envelopes that exist for the model's muscles
EMG_FOR = {"RF": "Rectus Femoris", "BFL": "Lateral Hamstrings", "BFS": "Lateral Hamstrings",
           "TA": "Anterior Tibialis", "GC": "Medial Gastrocnemius"}
CONVERGED_DEG = 2.0          # a stride "has converged" when it differs from the next by less
STANDARD_GRAVITY = 9.80665   # m/s^2


# ----------------------------------------------------------------------------- loading
@dataclass
class Run:
    path: Path
    dt: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    grf_x: np.ndarray
    grf_y: np.ndarray
    R_t: np.ndarray
    act: np.ndarray | None
    u_PG: np.ndarray | None          # (n, 2, 5)
    u_p: np.ndarray | None           # (n, 2) cortical voluntary pulse
    params: object
    scenario: str
    truncated: bool
    topics: dict = field(default_factory=dict)
    initial: dict | None = None      # /scbw/initial_state (messages.body_arrays), the delay lines' history
    changes: list = field(default_factory=list)   # [(step, {"section.key": value})]: `scbw run --change`

    @property
    def weight(self) -> float:
        """Body weight (N) for forces in body weights; a run without gravity uses standard gravity."""
        a = self.params.anthropometry
        g = self.params.simulation.gravity if self.params.simulation.gravity > 0 else STANDARD_GRAVITY
        return a.m_t * float(np.sum(a.mass_fraction * np.array([1, 2, 2, 2]))) * g

    def clinical(self) -> np.ndarray:
        """(n, 2, 3) [hip, knee, ankle] of [right, left] in clinical degrees (clinical_angles)."""
        return clinical_angles(self.q)


def clinical_angles(q: np.ndarray) -> np.ndarray:
    """(n, 2, 3) [hip, knee, ankle] of [right, left] in clinical degrees, as the normative data
    give them: thigh flexion from vertical, knee flexion, ankle dorsiflexion; q: (n, 9) generalised coordinates."""
    theta = leg_angles(q)                                  # Eq. 18 angles [ankle, knee, hip]
    out = np.empty_like(theta)
    out[..., 0] = theta[..., 2] - q[:, 2, None]            # thigh flexion from vertical
    out[..., 1] = -theta[..., 1]                           # knee flexion
    out[..., 2] = theta[..., 0]                            # dorsiflexion
    return np.degrees(out)


def load_run(path: str | Path) -> Run:
    path = Path(path)
    messages, truncated, metadata = read_messages(path)
    topics = {}
    for t, _, _ in messages:
        topics[t] = topics.get(t, 0) + 1
    missing = [t for t in REQUIRED if t not in topics]
    if missing:
        have = ", ".join(sorted(topics)) or "none"
        raise RecordingError(f"{path}: the recording lacks {', '.join(missing)} (topics present: {have})")
    b = body_run(messages)
    params, scenario = params_of(metadata)
    act = muscle_run(messages, "/scbw/muscle_state", "activation") if "/scbw/muscle_state" in topics else None
    u_PG = u_p = None
    if "/scbw/spinal_state" in topics:
        ws = windows(messages, "/scbw/spinal_state")
        s = np.concatenate([w["samples"] for w in ws])
        u_PG = np.stack([np.stack([s[leg][f"u{i}"] for i in range(1, 6)], axis=1) for leg in ("right", "left")], axis=1)
        u_p = np.stack([s[leg]["voluntary"] for leg in ("right", "left")], axis=1)
    initial = None
    if "/scbw/initial_state" in topics:
        initial = M.body_arrays(windows(messages, "/scbw/initial_state")[0]["samples"])
    # a file cut short or damaged may hold fewer samples of one stream than of another: keep the steps all hold
    n = min(len(a) for a in (b["q"], act, u_PG) if a is not None)
    trim = lambda a: None if a is None else a[:n]
    return Run(path, b["dt"], trim(b["step"]) * b["dt"], trim(b["q"]), trim(b["qd"]), trim(b["grf_x"]),
               trim(b["grf_y"]), trim(b["R_t"]), trim(act), trim(u_PG), trim(u_p), params, scenario, truncated, topics,
               initial, changes_of(metadata, b["dt"]))


def params_of(metadata: dict):
    """The run's parameters from the recording's metadata, else the project's (stated in the report)."""
    meta = metadata.get("scbw", {})
    base = load_params()
    if "params" in meta:
        try:
            from scbw_core.params import Params
            values = base.as_dict()     # a recording made before a key existed gets the project's value for it
            for section, table in json.loads(meta["params"]).items():
                values.setdefault(section, {}).update(table)
            return Params(values, scenario_name=meta.get("scenario", "?")), meta.get("scenario", "?")
        except (ValueError, KeyError, ParamError):
            pass
    return base, meta.get("scenario", "unknown (no metadata: project parameters assumed)")


def changes_of(metadata: dict, dt: float) -> list:
    """The values a run changed as it went (`scbw run --change`, run.run_headless), as [(step, values)]."""
    try:
        listed = json.loads(metadata.get("scbw", {}).get("changes", "[]"))
        return [(int(round(c["t_s"] / dt)), dict(c["values"])) for c in listed]
    except (ValueError, KeyError, TypeError):
        return []


# ----------------------------------------------------------------------------- normative data
def _rows(name):
    with open(NORMATIVE_DIR / name) as fh:
        return list(csv.DictReader(fh))


def normative_band(kind: str, label: str, speed: str):
    """(pct (51,), lo, hi, mean) of a joint rotation or ground reaction curve."""
    rows = [r for r in _rows(kind) if r[kind.startswith("joint") and "angle" or "force"] == label]
    a = np.array([float(r[f"{speed}_band_a"]) for r in rows])
    b = np.array([float(r[f"{speed}_band_b"]) for r in rows])
    pct = np.array([float(r["percent_gait_cycle"]) for r in rows])
    return pct, np.minimum(a, b), np.maximum(a, b), 0.5 * (a + b)


def normative_thigh(speed: str):
    """Normative thigh inclination = hip flexion - pelvic tilt (clinical degrees)."""
    pct, lo_h, hi_h, m_h = normative_band("joint_rotations_deg.csv", "Hip Flex/Extension", speed)
    _, lo_p, hi_p, m_p = normative_band("joint_rotations_deg.csv", "Pelvic Ant/Posterior Tilt", speed)
    half = 0.5 * (hi_h - lo_h)
    m = m_h - m_p
    return pct, m - half, m + half, m


NORMATIVE_JOINT = {"knee": "Knee Flex/Extension", "ankle": "Ankle Dorsi/Plantarflexion"}


def normative_joint(joint: str, speed: str):
    return normative_thigh(speed) if joint == "hip" else normative_band("joint_rotations_deg.csv",
                                                                         NORMATIVE_JOINT[joint], speed)


def muscle_on_off():
    out = {}
    for r in _rows("muscle_on_off_percent.csv"):
        out[r["model_muscle"]] = [tuple(float(x) for x in iv.split("-")) for iv in r["on_off_percent_gait_cycle"].split()]
    return out


def emg_envelope(label: str, speed: str):
    rows = [r for r in _rows("emg_envelopes.csv") if r["muscle"] == label]
    pct = np.array([float(r["percent_gait_cycle"]) for r in rows])
    m = np.array([float(r[f"{speed}_mean"]) for r in rows])
    return pct, m


def cycle_events(speed: str) -> dict:
    return {r["parameter"]: float(r[f"{speed}_mean"]) for r in _rows("cycle_events.csv")}


def leg_length(params) -> float:
    """Hip to sole (m) of the straight leg: thigh + shank + the foot's height (Appendix A)."""
    a = params.anthropometry
    return a.h_t * (a.length_fraction[1] + a.length_fraction[2] + a.foot_height_fraction)


def speed_class(speed: float, leg_length: float, g: float = 9.81) -> str:
    v = speed / math.sqrt(g * leg_length)
    name = SPEED_CLASSES[0][0]
    for cls, edge in SPEED_CLASSES:
        if v >= edge:
            name = cls
    return name


# ----------------------------------------------------------------------------- gait events and metrics
@dataclass
class Events:
    strikes: list                 # per leg: sample indices of heel strikes
    offs: list                    # per leg: sample indices of toe-offs


def events(run: Run) -> Events:
    heel = (run.grf_y[:, 0::2] > 0).astype(float)
    return Events([gait.foot_strikes(heel[:, leg], run.R_t[:, leg], run.dt) for leg in range(2)],
                  [gait.foot_offs(run.R_t[:, leg], run.dt) for leg in range(2)])


def strides(ev: Events, leg: int = 0):
    """(strike, toe-off, next strike) of each complete stride of a leg (gait.complete_strides)."""
    return gait.complete_strides(ev.strikes[leg], ev.offs[leg])


def normalised(signal: np.ndarray, a: int, b: int, pct=np.linspace(0, 100, 51)) -> np.ndarray:
    k = np.arange(a, b + 1)
    x = a + pct / 100.0 * (b - a)
    return np.interp(x, k, signal[a:b + 1])


def mean_cycle(signal: np.ndarray, cycles, pct=np.linspace(0, 100, 51)) -> np.ndarray | None:
    if not cycles:
        return None
    return np.mean([normalised(signal, a, c, pct) for a, _, c in cycles], axis=0)


def mean_cycle_where_defined(signal: np.ndarray, cycles, pct=np.linspace(0, 100, 51)) -> np.ndarray | None:
    """mean_cycle of a signal that is NaN where it is undefined (a stance measure in swing): at each
    point the mean of the cycles that have a value there, NaN where none has."""
    if not cycles:
        return None
    curves = np.array([normalised(signal, a, c, pct) for a, _, c in cycles])
    out = np.full(len(pct), np.nan)
    some = np.isfinite(curves).any(axis=0)
    out[some] = np.nanmean(curves[:, some], axis=0)
    return out


def toe_off_percent(cycles) -> float:
    """The mean toe-off of (heel strike, toe-off, next strike) cycles, in % of the cycle."""
    return 100.0 * float(np.mean([(o - a) / (c - a) for a, o, c in cycles]))


def convergence_time(run: Run, ev: Events) -> float | None:
    """The first heel strike after which every stride differs from the next by < CONVERGED_DEG (RMS)."""
    s = ev.strikes[0]
    if len(s) < 3:
        return None
    theta = run.clinical().reshape(len(run.q), -1)
    cyc = gait.time_normalised_cycles(theta, s)
    rms = np.sqrt(np.mean(np.diff(cyc, axis=0) ** 2, axis=(1, 2)))
    ok = rms < CONVERGED_DEG
    for i in range(len(ok)):
        if ok[i:].all():
            return float(run.t[s[i]])
    return None


def metrics(run: Run, last: int = 5, speed_override: str | None = None) -> dict:
    ev = events(run)
    cyc_all = strides(ev, 0)
    cyc = cyc_all[-last:]
    m: dict = {"scenario": run.scenario, "recording": str(run.path), "truncated": run.truncated,
               "duration_s": float(run.t[-1] + run.dt) if len(run.t) else 0.0,
               "strides_analysed": len(cyc), "strides_total": len(cyc_all)}
    x = run.q[:, 0]
    if cyc:
        periods = np.array([(c - a) * run.dt for a, _, c in cyc])
        lengths = np.array([x[c] - x[a] for a, _, c in cyc])
        stance = np.array([(o - a) / (c - a) for a, o, c in cyc])
        both = (run.R_t[:, 0] > 0.5) & (run.R_t[:, 1] > 0.5)
        double = np.array([both[a:c].mean() for a, _, c in cyc])
        m.update({
            "speed_mps": float(lengths.sum() / periods.sum()),
            "stride_period_s": float(periods.mean()),
            "cadence_steps_per_min": float(120.0 / periods.mean()),
            "stride_length_m": float(lengths.mean()),
            "stance_fraction": float(stance.mean()),
            "double_support_fraction": float(double.mean()),
        })
    else:
        m.update({k: None for k in ("speed_mps", "stride_period_s", "cadence_steps_per_min", "stride_length_m",
                                    "stance_fraction", "double_support_fraction")})
    m["events"] = {leg: {"heel_strike_s": [float(run.t[k]) for k in ev.strikes[i]],
                         "toe_off_s": [float(run.t[k]) for k in ev.offs[i]]}
                   for i, leg in enumerate(("right", "left"))}
    speed = speed_override or (speed_class(m["speed_mps"], leg_length(run.params)) if m["speed_mps"] else "Free")
    m["normative_speed_class"] = speed
    clin = run.clinical()
    joints = {}
    for j, joint in enumerate(JOINTS):
        model = mean_cycle(clin[:, 0, j], cyc)
        pct, lo, hi, ref = normative_joint(joint, speed)
        if model is None:
            joints[joint] = {"correlation": None, "rms_deg": None}
            continue
        r = float(np.corrcoef(model, ref)[0, 1]) if np.std(model) > 0 else None
        joints[joint] = {"correlation": r, "rms_deg": float(np.sqrt(np.mean((model - ref) ** 2))),
                         "within_band_fraction": float(np.mean((model >= lo) & (model <= hi)))}
    m["joints_vs_normative"] = joints
    fy = (run.grf_y[:, 0] + run.grf_y[:, 1]) / run.weight
    fx = (run.grf_x[:, 0] + run.grf_x[:, 1]) / run.weight
    if cyc:
        peaks1, peaks2, valleys, brake, prop = [], [], [], [], []
        for a, o, c in cyc:
            st = fy[a:o]
            h = len(st) // 2
            peaks1.append(st[:h].max())
            peaks2.append(st[h:].max())
            k1, k2 = int(np.argmax(st[:h])), h + int(np.argmax(st[h:]))
            valleys.append(st[k1:k2 + 1].min() if k2 > k1 else st[h])
            brake.append(fx[a:o].min())
            prop.append(fx[a:o].max())
        m["grf_bw"] = {"vertical_first_peak": float(np.mean(peaks1)), "vertical_second_peak": float(np.mean(peaks2)),
                       "vertical_valley": float(np.mean(valleys)), "horizontal_braking_peak": float(np.mean(brake)),
                       "horizontal_propulsive_peak": float(np.mean(prop))}
        pct, lo, hi, ref = normative_band("ground_reaction_forces.csv", "Vertical", speed)
        m["grf_bw"]["normative_vertical_peaks"] = [float(ref[:len(ref) // 4].max()),
                                                  float(ref[len(ref) // 4:len(ref) // 2 + 5].max())]
        m["grf_bw"]["normative_propulsion_onset_peak_stance"] = normative_propulsion_timing(speed)
    else:
        m["grf_bw"] = None
    theta = leg_angles(run.q)
    m["gait_features"] = section_3_1_features(run, theta, last)
    m["limit_cycle_rms_deg"] = gait.limit_cycle_rms_deg(theta, ev.strikes[0])
    m["convergence_time_s"] = convergence_time(run, ev)
    ce = cycle_events(speed)
    m["normative_stance_fraction"] = ce.get("Ipsilateral Foot Off [% cycle]")
    m["normative_double_support_fraction"] = ce.get("Double Support [% cycle]")
    return m


def normative_propulsion_timing(speed: str) -> list[float]:
    """[onset, peak] of propulsion as fractions of stance (gait_features.propulsion_timing) in the
    normative horizontal ground reaction of speed class `speed`, its stance ending at the class's
    mean foot-off."""
    from . import gait_features as gf

    pct, _, _, ref = normative_band("ground_reaction_forces.csv", "Anterior/Posterior", speed)
    foot_off = cycle_events(speed)["Ipsilateral Foot Off [% cycle]"]      # a fraction of the cycle
    return list(gf.propulsion_timing(ref[pct <= 100.0 * foot_off]))


def normative_swing_knee_extension_rate(speed: str) -> float:
    """The fastest extension of the knee in the normative swing of speed class `speed`, in the unit of
    gait_features' swing_knee_extension_rate (rad per stride): the steepest fall of the mean knee flexion
    curve after its swing peak (joint_rotations_deg.csv; 3.4 deg per % of the cycle, at 88 %, at free speed:
    6.0 rad per stride)."""
    pct, _, _, knee = normative_joint("knee", speed)
    after_peak = pct >= pct[int(np.argmax(knee))]
    slope = np.gradient(knee, pct)[after_peak]                  # deg per % of the cycle
    return float(np.radians(-slope.min() * 100.0))


def section_3_1_features(run: Run, theta: np.ndarray, last: int) -> dict | None:
    """The paper's Section 3.1 gait features over the last `last` right strides, measured as
    tests/test_gait.py measures them (gait_features.features_summary: per feature the fraction
    of those strides that have it, the measures' means, the right heel's mean velocity at its
    strikes); None without a complete stride."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics
    from . import gait_features as gf

    return gf.features_summary(theta, run.grf_x, run.grf_y, run.weight, run.dt, last,
                               PlanarKinematics(from_params(run.params)), run.q, run.qd)


def com_channel(run: Run) -> dict | None:
    """The cerebro-cerebellar COM channel's signals over a recording (Eqs. 19-23), recomputed by the
    model's own scbw_supraspinal.Supraspinal from the recorded body states, window by window as the
    supraspinal node computes them (so u_desc is the recorded /scbw/u_desc, to the bit): x_com_hat
    and x_com_hat_rate (Eq. 19 of the delayed joint angles and rates, m and m/s), Eq. 22's
    position term i_a (u_ref - x_com_hat) and rate term -f d(x_com_hat)/dt
    (CerebroCerebellarChannel.drive_terms), u_cb (Eq. 21), each (n, 2) [right, left]; u_d (Eq. 23)
    and u_desc = u_d + u_ves (Eq. 25 before T_sp), (n, 2, 9). With choice C21's "stance_leg" the
    two terms are still each leg's own, which the one channel reads in turn. None for a recording
    without /scbw/initial_state, the history the delay lines start with."""
    from scbw_core.delay_line import window_steps
    from scbw_supraspinal.supraspinal import Supraspinal

    if run.initial is None:
        return None
    s0, N, n = run.initial, window_steps(run.params), len(run.q)
    def supraspinal(params) -> Supraspinal:
        return Supraspinal(params, s0["theta"][0], s0["theta_dot"][0], s0["theta_tr"][0], s0["theta_tr_dot"][0],
                           s0["R_t"][0])

    supra = supraspinal(run.params)
    theta, theta_dot = leg_angles(run.q), leg_angles(run.qd)
    parts = []
    changes = dict(run.changes)
    params = run.params
    bounds = sorted(set(range(0, n, N)) | {k for k in changes if 0 < k < n}) + [n]
    for k0, k1 in zip(bounds, bounds[1:]):
        if k0 in changes:           # the run went on with changed values from here (Simulation.changed)
            params = params.with_values(changes[k0], origin=f"{run.path}: the change at step {k0}")
            changed = supraspinal(params)
            changed.take_state(supra, 1)
            supra = changed
        u_desc, part = supra.descending(k0, k1 - k0)
        part["u_desc"] = u_desc
        part["position_term"], part["rate_term"] = supra.cb.drive_terms(part["x_com_hat"], part["x_com_hat_rate"])
        parts.append(part)
        supra.push_body(k0, theta[k0:k1], theta_dot[k0:k1], run.q[k0:k1, PITCH], run.qd[k0:k1, PITCH], run.R_t[k0:k1])
    return {k: np.concatenate([p[k] for p in parts])
            for k in ("x_com_hat", "x_com_hat_rate", "u_cb", "u_d", "u_desc", "position_term", "rate_term")}


def com_channel_metrics(cb: dict | None, cyc) -> dict | None:
    """Over the stance (heel strike to toe-off) of the right strides cyc: the RMS of Eq. 22's position
    and rate terms of the right leg (m/s, with i_a in 1/s), their ratio, and the mean u_d of the right
    leg's VA and TA (Eq. 23 before T_sp; docs/MODEL.md, Findings: the knee in its lock, "Where the press
    comes from"). None without the channel's signals or a complete stride."""
    if cb is None or not cyc:
        return None
    stance = np.concatenate([np.arange(a, o) for a, o, _ in cyc])
    rms = lambda x: float(np.sqrt(np.mean(x[stance, 0] ** 2)))
    position, rate = rms(cb["position_term"]), rms(cb["rate_term"])
    va, ta = MUSCLES.index("VA"), MUSCLES.index("TA")
    return {"stance_position_term_rms": position, "stance_rate_term_rms": rate,
            "rate_over_position": rate / position if position > 0 else None,
            "stance_u_d_VA_mean": float(cb["u_d"][stance, 0, va].mean()),
            "stance_u_d_TA_mean": float(cb["u_d"][stance, 0, ta].mean())}


def knee_loading(run: Run, cyc) -> dict:
    """knee_loading.knee_loading of the recording's right strides cyc and, when the recording has the
    muscles' activations, knee_loading.knee_torque_budget over them."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics
    from scbw_body.muscles import MuscleModel

    anth = from_params(run.params)
    out = kl.knee_loading(PlanarKinematics(anth), run.q, run.qd, run.grf_x, run.grf_y, run.weight, cyc)
    if run.act is not None:
        out.update(kl.knee_torque_budget(MuscleModel(run.params), anth, run.q, run.act, run.grf_x, run.grf_y, cyc))
    return out


def mu_k_per_sample(run: Run) -> np.ndarray:
    """(n, 1) Eq. 31's kinetic friction coefficient at each sample: the run's ground.mu_k, and from each
    `scbw run --change` of it on, the changed value."""
    mu = np.full((len(run.q), 1), float(run.params.ground.mu_k))
    for step, values in sorted(run.changes, key=lambda c: c[0]):
        if "ground.mu_k" in values:
            mu[step:] = float(values["ground.mu_k"])
    return mu


def foot_slip(run: Run, cyc) -> dict | None:
    """foot_slip.foot_slip of the recording's right strides cyc: how far the right heel and toe slide on
    the ground (Eq. 31's kinetic friction acting; m per stride, backwards and forwards), for how long (s),
    and how fast backwards (m/s)."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics

    return fs.foot_slip(PlanarKinematics(from_params(run.params)), run.q, run.qd, run.grf_x, run.grf_y,
                        mu_k_per_sample(run), run.dt, cyc)


def knee_loading_metrics(run: Run, loading: dict, cyc) -> dict | None:
    """The right knee and foot at heel strike and through loading response, means over the strides cyc
    (knee_loading's signals): the knee's flexion and the ankle's dorsiflexion at heel strike (clinical
    degrees), the heel's share of the foot's first load (over FIRST_CONTACT_S after the strike), and
    where the ground reaction passes the knee over the first LOADING_FRACTION of the stride (m ahead of
    it). A human heel lands first, the knee 5-11 deg flexed, and the reaction passes behind the knee in
    loading response, which flexes it. heel_rocker_miss is the tuner's landing measure
    (knee_loading.heel_rocker_miss: 0 when the heel alone carries the load over the first
    HEEL_ROCKER_FRACTION of the stride, 1 on the toe or off the ground). With the activations recorded,
    also knee_loading.knee_torque_budget's means over loading response: the muscles' torque at the knee
    (Nm, + extends), their stiffness there and the load's (Nm/rad). None without a complete stride."""
    if not cyc:
        return None
    at_strike = clinical_angles(run.q[[a for a, _, _ in cyc]])         # (strides, 2, 3), the strike samples only
    first = max(1, int(round(kl.FIRST_CONTACT_S / run.dt)))
    mean = lambda x: float(np.nanmean(x)) if np.any(np.isfinite(x)) else None
    out = {
        "knee_flexion_at_strike_deg": float(np.mean(at_strike[:, 0, 1])),
        "ankle_dorsiflexion_at_strike_deg": float(np.mean(at_strike[:, 0, 2])),
        "heel_share_of_first_load": mean(np.concatenate([loading["heel_share"][a:a + first] for a, _, _ in cyc])),
        "grf_ahead_of_knee_in_loading_m": mean(np.concatenate([kl.in_loading(loading["grf_ahead_of_knee_m"], st)
                                                               for st in cyc])),
        "heel_rocker_miss": float(np.mean([kl.heel_rocker_miss(loading["heel_share"], st) for st in cyc])),
    }
    budget = {"knee_muscle_torque_in_loading_Nm": "muscle_torque_Nm",
              "knee_muscle_stiffness_in_loading_Nm_per_rad": "muscle_stiffness_Nm_per_rad",
              "load_knee_stiffness_in_loading_Nm_per_rad": "load_stiffness_Nm_per_rad"}
    for name, key in budget.items():
        if key in loading:      # the recording has the activations (knee_loading.knee_torque_budget)
            out[name] = mean(np.concatenate([kl.in_loading(loading[key], st) for st in cyc]))
    return out


def compare_metrics(a: Run, b: Run) -> dict:
    """Per-joint RMS difference (deg) between the two runs' mean right-leg cycles."""
    ca, cb = strides(events(a), 0)[-5:], strides(events(b), 0)[-5:]
    out = {}
    for j, joint in enumerate(JOINTS):
        ma, mb = mean_cycle(a.clinical()[:, 0, j], ca), mean_cycle(b.clinical()[:, 0, j], cb)
        out[joint] = None if ma is None or mb is None else float(np.sqrt(np.mean((ma - mb) ** 2)))
    return {"other": str(b.path), "mean_cycle_rms_deg": out}


# ----------------------------------------------------------------------------- figures
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3})
    return plt


def _stick(ax, run: Run, a: int, b: int, legs=(0, 1), color_override=None, every_s=0.05, dy=0.0):
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import STICK_KNEE, PlanarKinematics
    kin = PlanarKinematics(from_params(run.params))
    step = max(1, int(round(every_s / run.dt)))
    for k in range(a, b + 1, step):
        p = kin.joint_positions(run.q[k])
        if color_override is None:
            ax.plot([p[0][0], p[1][0]], [p[0][1] + dy, p[1][1] + dy], color="0.3", lw=0.7)
        for leg in legs:
            o = STICK_KNEE[leg]
            pts = [p[1], p[o], p[o + 1], p[o + 2], p[o + 3], p[o + 1]]
            xs, zs = zip(*pts)
            c = color_override or ("tab:red" if leg == 0 else "tab:blue")
            ax.plot(xs, np.array(zs) + dy, color=c, lw=0.7)


BENT_TRUNK_REF = 0.0      # rad: a run whose trunk reference (Eq. 24) ends above this is forward bent walking


def trunk_reference_at_end(run: Run) -> float:
    """theta_tr,ref of Eq. 24 (rad) in force at the run's end: the scenario's, or the last `--change` of it."""
    ref = run.params.vestibulospinal.theta_tr_ref
    for _, values in sorted(run.changes, key=lambda c: c[0]):
        ref = values.get("vestibulospinal.theta_tr_ref", ref)
    return float(ref)


def _paper_fig(run: Run, normal: str, bent: str) -> str:
    """The paper's figure a plot mirrors: Fig. 4's panel for normal walking, Fig. 7's for forward bent
    walking (a run whose trunk reference leans forward at its end, as Appendix C.2's 0.7 rad)."""
    return f"Fig. {bent}" if trunk_reference_at_end(run) > BENT_TRUNK_REF else f"Fig. {normal}"


def fig_stick(run: Run, cyc, out: Path, other: Run | None = None) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(11, 3.6 if other is None else 4.6))
    if len(cyc) >= 2:
        a, b = cyc[-2][0], cyc[-1][2]
    else:
        a, b = 0, len(run.q) - 1
    if other is None:
        _stick(ax, run, a, b)
        ax.set_title(f"Stick figure every 50 ms over two strides ({run.t[a]:.2f}-{run.t[b]:.2f} s); "
                     f"right leg red, left blue ({_paper_fig(run, '4a', '7a')})")
    else:
        _stick(ax, run, a, b, legs=(0,), color_override="tab:red")
        oc = strides(events(other), 0)
        oa, ob = (oc[-2][0], oc[-1][2]) if len(oc) >= 2 else (0, len(other.q) - 1)
        shift = run.q[a, 0] - other.q[oa, 0]
        q2 = other.q.copy()
        q2[:, 0] += shift
        o2 = Run(other.path, other.dt, other.t, q2, other.qd, other.grf_x, other.grf_y, other.R_t, None, None, None,
                 other.params, other.scenario, other.truncated)
        _stick(ax, o2, oa, ob, legs=(0,), color_override="tab:green", dy=-2.0)
        ax.set_title(f"Right leg every 50 ms over two strides: {run.scenario} (red, top), "
                     f"{other.scenario} (green, below) (Fig. 6a)")
    _ground(ax, run, plt)
    return _save(fig, out / "stick_figure.png")


def _ground(ax, run: Run, plt) -> None:
    """The ground line, the obstacle (choice C28) where the figure shows it, equal axes."""
    ax.axhline(0, color="k", lw=0.8)
    if run.params is not None:
        from scbw_body.body_model import obstacle_boxes
        lo, hi = ax.get_xlim()
        for x0, x1, h in obstacle_boxes(run.params):
            if x1 >= lo and x0 <= hi:
                ax.add_patch(plt.Rectangle((x0, 0.0), x1 - x0, h, color="0.5", zorder=0))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")


PULSE_STICK_BEFORE_S, PULSE_STICK_AFTER_S = 0.3, 0.9    # the stick figure around a voluntary pulse (Fig. 5a)


def fig_stick_pulse(run: Run, out: Path) -> Path | None:
    """The stick figure around the run's first voluntary pulse (its cortical u_p switching on), as
    the paper's Fig. 5a shows kicking and stepping over; None for a run without one."""
    if run.u_p is None or not np.any(run.u_p != 0):
        return None
    k = int(np.argmax(np.any(run.u_p != 0, axis=1)))
    a = max(0, k - int(round(PULSE_STICK_BEFORE_S / run.dt)))
    b = min(len(run.q) - 1, k + int(round(PULSE_STICK_AFTER_S / run.dt)))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(11, 3.6))
    _stick(ax, run, a, b)
    ax.set_title(f"Stick figure every 50 ms around the voluntary pulse from {run.t[k]:.2f} s "
                 f"({run.t[a]:.2f}-{run.t[b]:.2f} s); right leg red, left blue (Fig. 5a)")
    _ground(ax, run, plt)
    return _save(fig, out / "stick_figure_pulse.png")


def fig_phase_planes(run: Run, out: Path) -> Path:
    plt = _plt()
    fig, axs = plt.subplots(2, 3, figsize=(11, 6.4))
    clin = run.clinical()
    rates = np.degrees(np.stack([run.qd[:, [3, 4, 5]] - np.c_[run.qd[:, 2], np.zeros(len(run.q)), np.zeros(len(run.q))],
                                 run.qd[:, [6, 7, 8]] - np.c_[run.qd[:, 2], np.zeros(len(run.q)), np.zeros(len(run.q))]],
                                axis=1))
    rates[:, :, 1] *= -1                                  # knee flexion rate
    n = len(run.q)
    for leg in range(2):
        for j, joint in enumerate(JOINTS):
            ax = axs[leg, j]
            ax.scatter(clin[:, leg, j], rates[:, leg, j], c=np.arange(n), cmap="viridis", s=0.3, rasterized=True)
            ax.set_title(f"{['right', 'left'][leg]} {joint}")
            ax.set_xlabel("angle (deg, clinical)")
            ax.set_ylabel("rate (deg/s)")
    fig.suptitle("Joint phase planes; colour runs from the start (purple) to the end (yellow): "
                 f"convergence to a limit cycle ({_paper_fig(run, '4b', '7b')})")
    return _save(fig, out / "phase_planes.png")


def fig_joint_angles(run: Run, cyc, speed: str, out: Path, other: Run | None = None) -> Path:
    plt = _plt()
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6))
    pct = np.linspace(0, 100, 51)
    clin = run.clinical()
    ocyc = strides(events(other), 0)[-5:] if other is not None else None
    for j, joint in enumerate(JOINTS):
        ax = axs[j]
        p, lo, hi, _ = normative_joint(joint, speed)
        ax.fill_between(p, lo, hi, color="0.8", label=f"normative ({speed}, mean ± 1 SD)")
        for a, _, c in cyc:
            ax.plot(pct, normalised(clin[:, 0, j], a, c), color="tab:red", alpha=0.25, lw=0.8)
        mc = mean_cycle(clin[:, 0, j], cyc)
        if mc is not None:
            ax.plot(pct, mc, color="tab:red", lw=2, label=f"model ({run.scenario})")
        if other is not None and ocyc:
            ax.plot(pct, mean_cycle(other.clinical()[:, 0, j], ocyc), color="tab:green", lw=2, label=other.scenario)
        ax.set_title({"hip": "hip (thigh flexion from vertical)", "knee": "knee flexion",
                      "ankle": "ankle dorsiflexion"}[joint])
        ax.set_xlabel("gait cycle (%), right heel strike to heel strike")
        ax.set_ylabel("deg")
    axs[0].legend(loc="upper right", fontsize=7)
    fig.suptitle("Joint angles over the gait cycle beside normative data (Fig. 4c)")
    return _save(fig, out / "joint_angles.png")


def fig_activations(run: Run, cyc, speed: str, out: Path) -> Path | None:
    if run.act is None:
        return None
    plt = _plt()
    fig, axs = plt.subplots(9, 1, figsize=(8, 11), sharex=True)
    pct = np.linspace(0, 100, 101)
    onoff = muscle_on_off()
    for m, muscle in enumerate(MUSCLES):
        ax = axs[m]
        for lo, hi in onoff.get(muscle, []):
            ax.axvspan(lo, hi, color="0.85", lw=0)
        if muscle in EMG_FOR:
            p, env = emg_envelope(EMG_FOR[muscle], speed)
            ax.plot(p, env / max(env.max(), 1e-9), color="0.45", lw=1, label=f"EMG {EMG_FOR[muscle]}")
        curves = [normalised(run.act[:, 0, m], a, c, pct) for a, _, c in cyc]
        if curves:
            mean = np.mean(curves, axis=0)
            ax.plot(pct, mean / max(mean.max(), 1e-9), color="tab:red", lw=1.6, label="model act")
            ax.text(101, 0.5, f"peak {mean.max():.2f}", fontsize=7, va="center")
        ax.set_ylabel(muscle, rotation=0, labelpad=18)
        ax.set_ylim(-0.05, 1.1)
        ax.set_yticks([])
        if (muscle in EMG_FOR or m == 0) and ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=6)
    axs[-1].set_xlabel("gait cycle (%), right leg")
    fig.suptitle("Muscle activations (each scaled to its peak) beside normal on/off timing (grey bars)\n"
                 f"and EMG envelopes where they exist ({_paper_fig(run, '4d', '7c; the EMG is of normal walking')})")
    return _save(fig, out / "activations.png")


def fig_grf(run: Run, cyc, speed: str, out: Path) -> Path:
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.6))
    pct = np.linspace(0, 100, 101)
    for ax, (label, sig, norm) in zip(axs, [("horizontal", run.grf_x, "Anterior/Posterior"),
                                            ("vertical", run.grf_y, "Vertical")]):
        p, lo, hi, _ = normative_band("ground_reaction_forces.csv", norm, speed)
        ax.fill_between(p, lo, hi, color="0.8", label=f"normative ({speed})")
        f = (sig[:, 0] + sig[:, 1]) / run.weight
        curves = [normalised(f, a, c, pct) for a, _, c in cyc]
        for cv in curves:
            ax.plot(pct, cv, color="tab:red", alpha=0.25, lw=0.8)
        if curves:
            ax.plot(pct, np.mean(curves, axis=0), color="tab:red", lw=2, label="model, right foot")
        ax.set_xlim(0, 70)
        ax.set_title(f"{label} ground reaction force")
        ax.set_xlabel("gait cycle (%)")
        ax.set_ylabel("body weights")
    axs[1].legend(fontsize=7)
    fig.suptitle("Ground reaction force over stance (Fig. 4e)")
    return _save(fig, out / "ground_reaction.png")


def fig_pulses(run: Run, cyc, out: Path) -> Path | None:
    if run.u_PG is None:
        return None
    plt = _plt()
    if len(cyc) >= 2:
        a, b = cyc[-2][0], cyc[-1][2]
    else:
        a, b = 0, len(run.t) - 1
    if run.u_p is not None and np.any(run.u_p != 0):              # show the voluntary pulse if there is one
        k = np.flatnonzero(np.any(run.u_p != 0, axis=1))
        mid = int(k[0])
        span = b - a
        a, b = max(0, mid - span // 2), min(len(run.t) - 1, mid + span // 2)
    t = run.t[a:b + 1]
    fig, axs = plt.subplots(7, 1, figsize=(10, 7), sharex=True,
                            gridspec_kw={"height_ratios": [1, 1, 1, 1, 1, 1, 0.5]})
    names = ["u_PG,1", "u_PG,2 (loading)", "u_PG,3 (retraction)", "u_PG,4 (thrust)", "u_PG,5 (forward)"]
    for i in range(5):
        axs[i].fill_between(t, run.u_PG[a:b + 1, 0, i], step="post", color="tab:red", alpha=0.6)
        axs[i].set_ylabel(names[i], rotation=0, ha="right", fontsize=7)
        axs[i].set_yticks([])
    up = run.u_p[a:b + 1, 0] if run.u_p is not None else np.zeros_like(t)
    axs[5].fill_between(t, up, step="post", color="tab:purple", alpha=0.7)
    axs[5].set_ylabel("voluntary u_p", rotation=0, ha="right", fontsize=7)
    axs[5].set_yticks([])
    stance = run.R_t[a:b + 1, 0] > 0.5
    axs[6].fill_between(t, stance.astype(float), step="post", color="k")
    axs[6].set_ylabel("right stance", rotation=0, ha="right", fontsize=7)
    axs[6].set_yticks([])
    axs[6].set_xlabel("time (s)")
    fig.suptitle("Right leg: the five pattern-generator pulses, the voluntary pulse, stance (black) / swing (Fig. 5)")
    return _save(fig, out / "pulses.png")


def fig_com_channel(run: Run, cb: dict | None, cyc, out: Path) -> Path | None:
    """The COM channel over the right stride (mean of cyc): the estimate x_com_hat beside u_ref
    (Eq. 19), the two inputs of Eq. 22, and the u_d that Eq. 23 sends to VA and TA."""
    if cb is None or not cyc:
        return None
    plt = _plt()
    pct = np.linspace(0, 100, 101)
    mean = lambda sig: mean_cycle(sig, cyc, pct)
    toe_off = toe_off_percent(cyc)
    c = run.params.cerebrocerebellum
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))
    axs[0].plot(pct, mean(cb["x_com_hat"][:, 0]), color="tab:red", lw=2, label="x_com_hat (right leg)")
    axs[0].axhline(c.u_ref, color="0.4", ls="--", lw=1, label="u_ref")
    axs[0].set_ylabel("m")
    axs[0].set_title("COM estimate (Eq. 19, delayed)")
    axs[1].plot(pct, mean(cb["position_term"][:, 0]), color="tab:blue", lw=2, label="i_a (u_ref - x_com_hat)")
    axs[1].plot(pct, mean(cb["rate_term"][:, 0]), color="tab:red", lw=2, label="-f d(x_com_hat)/dt")
    axs[1].set_ylabel("drive of Eq. 22 (m/s)")
    axs[1].set_title("Eq. 22's position and rate terms")
    for muscle, colour in (("VA", "tab:green"), ("TA", "tab:purple")):
        axs[2].plot(pct, mean(cb["u_d"][:, 0, MUSCLES.index(muscle)]), color=colour, lw=2, label=f"u_d to {muscle}")
    axs[2].set_title("Eq. 23's command (before T_sp)")
    for ax in axs:
        ax.axvline(toe_off, color="k", lw=0.8, ls=":")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("gait cycle (%), right leg; dotted: toe-off")
        ax.legend(fontsize=7)
    fig.suptitle("The cerebro-cerebellar COM channel over the right stride (Eqs. 19-23)")
    return _save(fig, out / "com_channel.png")


def fig_knee_loading(run: Run, loading: dict, cyc, out: Path) -> Path | None:
    """Over the right stride (mean of cyc): where the ground reaction passes the knee, and how the
    foot's vertical load is shared between heel and toe."""
    if not cyc:
        return None
    plt = _plt()
    pct = np.linspace(0, 100, 101)
    mean = lambda sig: mean_cycle_where_defined(sig, cyc, pct)          # NaN in swing
    toe_off = toe_off_percent(cyc)
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.6))
    axs[0].plot(pct, 100.0 * mean(loading["grf_ahead_of_knee_m"]), color="tab:red", lw=2)
    axs[0].set_ylabel("cm ahead of the knee")
    axs[0].set_title("Ground reaction line at the knee's height\n(+ in front: extends the knee)")
    axs[1].plot(pct, mean(loading["heel_share"]), color="tab:brown", lw=2)
    axs[1].set_ylim(-0.05, 1.05)
    axs[1].set_title("Heel's share of the foot's vertical reaction")
    for ax in axs:
        ax.axvline(toe_off, color="k", lw=0.8, ls=":")
        ax.axvspan(0, 100 * kl.LOADING_FRACTION, color="0.9", lw=0)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlim(0, 70)
        ax.set_xlabel("gait cycle (%), right leg; grey: loading; dotted: toe-off")
    fig.suptitle("How the right stance knee is loaded")
    return _save(fig, out / "knee_loading.png")


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- the report
def report(path, out_dir, other_path=None, speed: str | None = None, log=None) -> dict:
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise RecordingError(f"--out {out_dir}: exists and is not a directory (the report writes a directory)")
    run = load_run(path)
    other = load_run(other_path) if other_path else None
    out_dir.mkdir(parents=True, exist_ok=True)                  # only once both recordings have been read
    m = metrics(run, speed_override=speed)
    if other is not None:
        m["compare"] = compare_metrics(run, other)
    cyc = strides(events(run), 0)[-5:]
    spd = m["normative_speed_class"]
    cb = com_channel(run)
    m["com_channel"] = com_channel_metrics(cb, cyc)
    loading = knee_loading(run, cyc)
    m["knee_loading"] = knee_loading_metrics(run, loading, cyc)
    m["foot_slip"] = foot_slip(run, cyc)
    figs = [fig_stick(run, cyc, out_dir, other), fig_stick_pulse(run, out_dir), fig_phase_planes(run, out_dir),
            fig_joint_angles(run, cyc, spd, out_dir, other), fig_activations(run, cyc, spd, out_dir),
            fig_grf(run, cyc, spd, out_dir), fig_pulses(run, cyc, out_dir), fig_com_channel(run, cb, cyc, out_dir),
            fig_knee_loading(run, loading, cyc, out_dir)]
    figs = [f for f in figs if f is not None]
    m["figures"] = [f.name for f in figs]
    m["report_seconds"] = time.perf_counter() - t0
    (out_dir / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    write_index(out_dir, run, m, figs)
    return m


def write_index(out_dir: Path, run: Run, m: dict, figs) -> None:
    def fmt(v):
        return "-" if v is None else (f"{v:.3f}" if isinstance(v, float) else html.escape(str(v)))

    def table_rows(items, prefix=""):
        return "".join(f"<tr><td>{prefix}{html.escape(k)}</td><td>{fmt(v)}</td></tr>" for k, v in items)

    rows = table_rows((k, v) for k, v in m.items() if not isinstance(v, (dict, list)))
    joints = "".join(f"<tr><td>{j}</td><td>{fmt(v['correlation'])}</td><td>{fmt(v['rms_deg'])}</td></tr>"
                     for j, v in m["joints_vs_normative"].items())
    grf = "".join(f"<tr><td>{k}</td><td>{fmt(v) if not isinstance(v, list) else ', '.join(fmt(x) for x in v)}</td></tr>"
                  for k, v in (m["grf_bw"] or {}).items())
    gf = m.get("gait_features") or {}
    feats = table_rows(gf.get("fraction_of_strides_with", {}).items())
    if gf:
        feats += (f"<tr><td>heel velocity at strike, m/s (horizontal, vertical)</td>"
                  f"<td>{', '.join(fmt(x) for x in gf['heel_strike_velocity_mps'])}</td></tr>")
        feats += table_rows(gf["means"].items(), prefix="mean ")
    com = table_rows((m.get("com_channel") or {}).items())
    knee = table_rows((m.get("knee_loading") or {}).items())
    slip = table_rows((m.get("foot_slip") or {}).items())
    com_missing = ("Not recomputed: the recording has no /scbw/initial_state, the history the delay lines start with."
                   if run.initial is None else "No complete right stride.")
    params = html.escape(json.dumps(run.params.as_dict(), indent=1))
    imgs = "".join(f'<figure><img src="{f.name}" alt="{f.stem}"><figcaption>{f.stem}</figcaption></figure>'
                   for f in figs)
    trunc = "<p><b>The recording is cut short or damaged; this report covers what it holds.</b></p>" if run.truncated else ""
    (out_dir / "index.html").write_text(f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>SCBW report: {html.escape(run.scenario)}</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:auto}} img{{max-width:100%}}
table{{border-collapse:collapse}} td{{border:1px solid #ccc;padding:2px 6px}} pre{{font-size:11px;max-height:300px;overflow:auto;background:#f6f6f6}}</style>
</head><body>
<h1>SCBW run report: {html.escape(run.scenario)}</h1>
<p>Recording <code>{html.escape(str(run.path))}</code>; {len(run.t)} samples, {fmt(m['duration_s'])} s simulated.
Normative data: Schwartz et al. (2008), speed class {html.escape(m['normative_speed_class'])} (CC BY-SA 4.0, see data/normative/SOURCES.md).</p>
{trunc}
<h2>Summary</h2><table>{rows}</table>
<h2>Agreement with normative data (right leg, mean of the last strides)</h2>
<table><tr><td>joint</td><td>correlation</td><td>RMS (deg)</td></tr>{joints}</table>
<h2>Ground reaction force (body weights)</h2><table>{grf}</table>
<h2>Section 3.1 gait features (fraction of the last right strides that have each, as tests/test_gait.py asserts them)</h2>
<table>{feats}</table>
<h2>Cerebro-cerebellar COM channel (right leg's stance, Eqs. 19-23 recomputed from the recorded body states)</h2>
{f"<table>{com}</table>" if com else f"<p>{com_missing}</p>"}
<h2>The right knee and foot at heel strike and in loading response (mean of the last strides)</h2>
<table>{knee}</table>
<h2>The right foot sliding on the ground, Eq. 31's kinetic friction acting (mean of the last strides; m and s per stride, m/s)</h2>
<table>{slip}</table>
<h2>Figures</h2>{imgs}
<h2>Parameters</h2><pre>{params}</pre>
</body></html>
""")
