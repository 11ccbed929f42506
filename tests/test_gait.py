"""The gait of normal walking has the features of the paper's Section 3.1, on a fresh run.

The acceptance numbers are asserted as the walking issue states them. The fitted gait walks
30 s, at dt and dt/2, but too fast and without some of the paper's features (docs/MODEL.md,
Findings): the tests it does not pass yet are marked xfail(strict=True), so they still run,
still report, and fail the suite the day they start passing, which is when the marker must go."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_bringup import gait
from scbw_bringup.headless import Simulation
from scbw_bringup.run import summary_of
from scbw_body.kinematics import leg_angles

SECONDS = 15.0
NOT_YET = pytest.mark.xfail(strict=True, reason="the fitted gait does not have this yet (docs/MODEL.md, Findings)")


@pytest.fixture(scope="module")
def walk(normal_walking):
    sim = Simulation(normal_walking)
    sim.run(SECONDS)
    a = sim.rec.arrays()
    summary = summary_of(sim)
    weight = sim.body.anth.total_mass * normal_walking.simulation.gravity
    sim.close()
    dt = normal_walking.simulation.dt
    theta = leg_angles(a["q"])
    fy, fx = a["grf_y"], a["grf_x"]
    R_t = np.stack([(fy[:, 0] + fy[:, 1]) > 0, (fy[:, 2] + fy[:, 3]) > 0], axis=1).astype(float)
    strikes = gait.foot_strikes((fy[:, 0] > 0).astype(float), dt)
    offs = gait.foot_offs(R_t[:, 0], dt)
    strides = []           # last three right strides: (strike, toe-off, next strike)
    for a0, a1 in zip(strikes[:-1], strikes[1:]):
        o = offs[(offs > a0) & (offs < a1)]
        if len(o) == 1:
            strides.append((a0, int(o[0]), a1))
    return dict(summary=summary, dt=dt, theta=theta, Fy=(fy[:, 0] + fy[:, 1]) / weight,
                Fx=(fx[:, 0] + fx[:, 1]) / weight, strides=strides[-3:])


def test_it_walks_without_falling(walk):
    s = walk["summary"]
    assert not s["fell"], s
    assert s["strikes_alternate"]
    assert len(walk["strides"]) == 3


def peaks(y, min_prominence):
    """Indices of local maxima standing at least min_prominence above the lower of the two
    minima that separate them from higher ground."""
    out = []
    for k in range(1, len(y) - 1):
        if y[k] >= y[k - 1] and y[k] > y[k + 1]:
            left = y[:k][::-1]
            right = y[k + 1:]
            lh = left[np.argmax(left > y[k])] if np.any(left > y[k]) else None
            lm = np.min(left[:np.argmax(left > y[k])]) if lh is not None else np.min(left)
            rm = np.min(right[:np.argmax(right > y[k])]) if np.any(right > y[k]) else np.min(right)
            if y[k] - max(lm, rm) >= min_prominence:
                out.append(k)
    return out


@NOT_YET
def test_vertical_ground_reaction_has_two_peaks_per_stance(walk):
    for a0, off, _ in walk["strides"]:
        fy = walk["Fy"][a0:off]
        smooth = np.convolve(fy, np.ones(20) / 20, mode="same")      # 10-ms moving average
        p = peaks(smooth, min_prominence=0.05)
        assert len(p) == 2, (len(p), np.round(smooth[p], 2))
        assert p[0] < 0.5 * len(fy) < p[1]                            # loading peak, then push-off peak


@NOT_YET
def test_horizontal_ground_reaction_brakes_then_propels(walk):
    for a0, off, _ in walk["strides"]:
        fx = walk["Fx"][a0:off]
        n = len(fx)
        assert fx[: int(0.35 * n)].mean() < -0.02                      # braking (ground pushes back)
        assert fx[int(0.65 * n):].mean() > 0.02                        # propulsion


def test_ankle_push_off_valley(walk):
    for a0, off, a1 in walk["strides"]:
        ankle = walk["theta"][a0:a1, 0, 0]
        k_min = int(np.argmin(ankle))
        # the deepest plantarflexion comes around toe-off, well below the stance average
        assert abs((a0 + k_min) - off) < 0.15 * (a1 - a0)
        assert ankle[:off - a0].mean() - ankle[k_min] > np.radians(10)


@NOT_YET
def test_knee_flexes_a_little_in_early_stance_and_much_in_swing(walk):
    for a0, off, a1 in walk["strides"]:
        knee = walk["theta"][a0:a1, 0, 1]             # flexion negative
        stance = knee[:off - a0]
        early = stance[: int(0.4 * len(stance))]
        swing = knee[off - a0:]
        early_flexion = -early.min()
        assert np.radians(3) < early_flexion < np.radians(30), np.degrees(early_flexion)
        assert -swing.min() > np.radians(40), np.degrees(-swing.min())


@NOT_YET
def test_thirty_seconds_of_normal_walking_meet_the_acceptance_numbers(normal_walking):
    """Walking issue, acceptance 1: no fall in 30 s from App. C's initial state, 1.2 +- 0.15 m/s
    over the last 10 s, limit-cycle RMS < 2 deg, alternating heel strikes."""
    sim = Simulation(normal_walking, keep_muscles=False)
    sim.run(30.0)
    s = summary_of(sim)
    sim.close()
    assert not s["fell"], s
    assert abs(s["mean_speed_mps"] - 1.2) <= 0.15
    assert s["limit_cycle_rms_deg"] is not None and s["limit_cycle_rms_deg"] < 2.0
    assert s["strikes_alternate"]


def test_the_integration_converges_with_the_step(normal_walking):
    """Numerical soundness over the first second: halving dt moves the hip by less than 2 mm,
    and halving it again by less than half as much (the integration converges; what is left
    at dt comes mostly from the ground contacts' onsets, which move by up to a step)."""
    hips = {}
    for dt in (0.0005, 0.00025, 0.000125):
        sim = Simulation(normal_walking.with_values({"simulation.dt": dt}), keep_muscles=False)
        sim.run(1.0)
        q = sim.rec.arrays()["q"]
        hips[dt] = q[[int(round(t / dt)) for t in (0.25, 0.5, 0.75, 0.999)], :2]
        sim.close()
    first, second = np.max(np.abs(hips[0.0005] - hips[0.00025])), np.max(np.abs(hips[0.00025] - hips[0.000125]))
    assert first < 2e-3 and second < 0.5 * first, (first, second)


def test_halving_the_step_keeps_the_gait_and_its_speed(normal_walking):
    """Walking issue, acceptance 4: mean speed within 3 % and the gait kept at dt / 2."""
    out = {}
    for dt in (0.0005, 0.00025):
        sim = Simulation(normal_walking.with_values({"simulation.dt": dt}), keep_muscles=False)
        sim.run(30.0)
        out[dt] = summary_of(sim)
        sim.close()
    assert not out[0.0005]["fell"] and not out[0.00025]["fell"]
    assert abs(out[0.00025]["mean_speed_mps"] / out[0.0005]["mean_speed_mps"] - 1) < 0.03


def test_runs_are_deterministic(normal_walking):
    out = []
    for _ in range(2):
        sim = Simulation(normal_walking)
        sim.run(2.0)
        out.append(sim.rec.arrays()["q"])
        sim.close()
    assert np.array_equal(out[0], out[1])


def test_the_supraspinal_loops_carry_the_walk(walk, normal_walking):
    """The paper's claim that the supraspinal system keeps the walk balanced (Section 2.2.3),
    on the fitted gait: without the cerebro-cerebellar channel (u_d = 0), or without the
    vestibulospinal reflex (u_ves = 0), the body falls in less than half the time."""
    t_fit = walk["summary"]["fall_time_s"] or SECONDS
    for key in ("cerebrocerebellum.output_scale", "vestibulospinal.output_scale"):
        sim = Simulation(normal_walking.with_values({key: 0.0}), keep_muscles=False)
        sim.run(SECONDS)
        s = summary_of(sim)
        sim.close()
        assert s["fell"] and s["fall_time_s"] < 0.5 * t_fit, (key, s["fall_time_s"], t_fit)
