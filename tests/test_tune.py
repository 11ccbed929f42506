"""The tuner: its posture term on postures with known answers, and one real CMA-ES generation
through `scbw tune` whose candidates stay inside the [free] bounds."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import ROOT, run_cli

from scbw_body.kinematics import LEG_JOINTS_IN_Q
from scbw_bringup.report import cycle_events
from scbw_bringup.tune import KNEE_STANCE_MAX, LIMIT_MARGIN, hip_correlation, posture_terms, timing_terms
from scbw_core.params import load_scenario
from scbw_spinal.pattern_generator import PatternGenerator

STAGE_91_FIT = str(ROOT / "scenarios" / "tuning" / "normal_walking_91_fit.toml")   # the default of 2026-12-23 to 24
STAGE_101_FIT = str(ROOT / "scenarios" / "tuning" / "normal_walking_101_fit.toml")  # the default of 2026-12-24, before 114


def posture(n, knee_r, knee_l, ankle_r, trunk, stance_r, stance_l):
    q = np.zeros((n, 9))
    q[:, 2] = trunk
    theta = np.zeros((n, 2, 3))
    theta[:, 0, 1], theta[:, 1, 1], theta[:, 0, 0] = knee_r, knee_l, ankle_r
    q[:, LEG_JOINTS_IN_Q] = theta.reshape(n, 6)
    grf_y = np.zeros((n, 4))
    grf_y[:, 0] = np.where(stance_r, 400.0, 0.0)
    grf_y[:, 2] = np.where(stance_l, 400.0, 0.0)
    return q, grf_y


def test_posture_terms_known_answers(normal_walking):
    n = 1000
    half = np.arange(n) < n // 2
    # right leg in stance for the first half with its knee 0.2 rad beyond the allowance, the
    # left leg in stance for the second half with a straight knee; swing flexion is free
    knee_r = np.where(half, -(KNEE_STANCE_MAX + 0.2), -1.2)
    knee_l = np.where(half, -1.2, 0.0)
    with_A1 = normal_walking.with_values({"ankle_limit.enabled": True})   # the default walks without A1
    lim = with_A1.ankle_limit
    ankle_r = np.where(np.arange(n) < n // 4, lim.theta_max - LIMIT_MARGIN / 2, 0.0)   # a quarter at the limit
    trunk = np.full(n, 0.25)
    q, grf_y = posture(n, knee_r, knee_l, ankle_r, trunk, half, ~half)
    t = posture_terms(with_A1, q, grf_y)
    assert t["knee_excess_rad"] == pytest.approx(0.1)          # 0.2 over half the stance samples
    assert t["trunk_excess_rad"] == pytest.approx(0.10)         # 0.25 - 0.15
    assert t["ankle_at_limit"] == pytest.approx(0.125)          # a quarter of one leg's samples
    without = posture_terms(with_A1.with_values({"ankle_limit.enabled": False}), q, grf_y)
    assert without == dict(t, ankle_at_limit=0.0)               # no limit to sit at
    upright = posture_terms(normal_walking, *posture(n, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                                                     half, ~half))
    assert upright == {"knee_excess_rad": 0.0, "trunk_excess_rad": 0.0, "ankle_at_limit": 0.0}
    # the lean is measured from the trunk reference (Eq. 24): bent walking's 0.7 rad (App. C.2)
    bent = normal_walking.with_values({"vestibulospinal.theta_tr_ref": 0.7})
    assert posture_terms(bent, q, grf_y)["trunk_excess_rad"] == pytest.approx(0.30)    # |0.25 - 0.7| - 0.15
    at_ref = posture(n, knee_r, knee_l, ankle_r, np.full(n, 0.8), half, ~half)
    assert posture_terms(bent, *at_ref)["trunk_excess_rad"] == 0.0                       # 0.1 from it: within 0.15


def test_timing_terms_known_answers(normal_walking):
    """Right heel strikes 0.05 of a cycle after the end of FOW, left ones 0.10 before it; the right
    foot on the ground for 0.7 of each cycle, the left for 0.5: strike error 0.075, stance error
    |0.6 - the normative foot-off at free speed|. The first cycle is not counted."""
    p = normal_walking
    dt, f = p.simulation.dt, p.pattern_generator.f_PG
    pg = PatternGenerator(p)
    n = int(round(6.0 / (f * dt)))                               # six cycles
    phase = pg.phase(np.arange(n) * dt)
    end = pg.forward_end_phase()
    grf_y = np.zeros((n, 4))
    for leg, (offset, stance) in enumerate(((0.05, 0.7), (-0.10, 0.5))):
        since = (phase[:, leg] - (end + offset)) % 1.0           # cycles since this leg's strike
        grf_y[:, 2 * leg] = np.where(since < stance, 500.0, 0.0)  # the heel carries the stance
    grf_y[:10] = 0.0                                             # start in the air
    t = timing_terms(p, grf_y, 1.2)
    assert t["strike_phase_error"] == pytest.approx(0.075, abs=1e-3)
    free = cycle_events("Free")["Ipsilateral Foot Off [% cycle]"]
    assert t["stance_fraction_error"] == pytest.approx(abs(0.6 - free), abs=5e-3)
    # strikes exactly at the end of FOW with the normative stance: no error
    since = (phase - end) % 1.0
    grf_y[:, 0::2] = np.where(since < free, 500.0, 0.0)
    t = timing_terms(p, grf_y, 1.2)
    assert t["strike_phase_error"] == pytest.approx(0.0, abs=1e-3)
    assert t["stance_fraction_error"] == pytest.approx(0.0, abs=5e-3)
    # no heel strike at all, or only in the first cycle (left out): the worst strike error
    assert timing_terms(p, np.zeros((n, 4)), 1.2)["strike_phase_error"] == 0.5
    first_only = np.zeros((n, 4))
    first_only[300:600, 0] = 500.0                               # one right strike, 0.15 s into the run
    assert timing_terms(p, first_only, 1.2)["strike_phase_error"] == 0.5
    with pytest.raises(ValueError, match="phase reset"):
        timing_terms(p.with_values({"pattern_generator.reset_on_contact": True}, origin="test"), grf_y, 1.2)


def test_hip_correlation_tells_walking_from_hopping():
    t = np.linspace(0.0, 4.0, 2000)
    q = np.zeros((t.size, 9))
    hips = LEG_JOINTS_IN_Q.reshape(2, 3)[:, 2]
    q[:, hips[0]] = 0.4 * np.sin(2 * np.pi * 1.3 * t)
    q[:, hips[1]] = -0.4 * np.sin(2 * np.pi * 1.3 * t)        # antiphase: walking
    assert hip_correlation(q) == pytest.approx(-1.0)
    q[:, hips[1]] = 0.3 * np.sin(2 * np.pi * 1.3 * t) + 0.1     # together: hopping
    assert hip_correlation(q) == pytest.approx(1.0)
    assert hip_correlation(np.zeros((10, 9))) == 0.0            # no motion, nothing to tell


def test_perturbed_starts_change_one_hip_angle_each(normal_walking):
    from scbw_bringup.tune import perturbed_starts

    assert perturbed_starts(normal_walking, 0.0) == [normal_walking]
    starts = perturbed_starts(normal_walking, 0.03)
    r, l = normal_walking.initial_state.theta_right, normal_walking.initial_state.theta_left
    assert len(starts) == 4 and starts[0] is normal_walking
    for p, dr, dl in zip(starts[1:], [0.03, -0.03, 0.0], [0.0, 0.0, 0.03]):
        np.testing.assert_allclose(p.initial_state.theta_right - r, [0.0, 0.0, dr], atol=1e-15)
        np.testing.assert_allclose(p.initial_state.theta_left - l, [0.0, 0.0, dl], atol=1e-15)


def test_one_generation_stays_in_bounds(tmp_path):
    scenario = tmp_path / "tune_small.toml"
    scenario.write_text(
        'name = "tune_small"\nduration_s = 0.3\n[muscles]\nTheta_eq = [0.0, -0.2, 0.0]\n'
        '[free]\n"muscles.Theta_eq[1]" = [-0.4, 0.0]\n"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')
    out = tmp_path / "best.json"
    r = run_cli("tune", str(scenario), "--duration", "0.3", "--generations", "1", "--popsize", "4",
                "--workers", "1", "--dt-halving", "--posture-weight", "10", "--timing-weight", "5",
                "--start-perturbation", "0.01", "--neighbour-weight", "1", "--neighbours", "1",
                "--neighbour-duration", "0.3", "--out", str(out), cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "Warning" not in r.stderr, r.stderr        # a range through or up to 0 is linear, and quiet
    best = json.loads(out.read_text())
    assert -0.4 <= best["values"]["muscles.Theta_eq[1]"] <= 0.0
    assert 1.0 <= best["values"]["cerebrocerebellum.output_scale"] <= 100.0
    assert best["summary"]["sim_duration_s"] == pytest.approx(0.3)
    beside = load_scenario(str(out.with_suffix(".toml")))           # the best as a scenario that runs
    assert beside.muscles.Theta_eq[1] == best["values"]["muscles.Theta_eq[1]"]
    assert beside.cerebrocerebellum.output_scale == best["values"]["cerebrocerebellum.output_scale"]
    assert best["summary"]["dt_half"]["sim_duration_s"] == pytest.approx(0.3)
    assert set(best["summary"]["posture"]) == {"knee_excess_rad", "trunk_excess_rad", "ankle_at_limit"}
    assert best["summary"]["timing"]["strike_phase_error"] == 0.5      # 0.3 s: no strike after the first cycle
    assert len(best["history"]) == 1
    assert best["mean_generation"] == 0 and -0.4 <= best["mean_values"]["muscles.Theta_eq[1]"] <= 0.0
    assert best["mean_values"]["muscles.Theta_eq[1]"] != -0.2         # the mean moved from the start
    mean = load_scenario(str(tmp_path / "best_mean.toml"))             # the mean as a scenario that runs
    assert mean.muscles.Theta_eq[1] == best["mean_values"]["muscles.Theta_eq[1]"] and dict(mean.free) == dict(beside.free)
    assert best["summary"]["neighbours"] == {"neighbour_falls": 0.0, "neighbour_features_missing": 1.0}  # 0.3 s: no stride
    starts = best["summary"]["perturbed_starts"]
    assert len(starts) == 3 and all(x["fall_time_s"] is None for x in starts)     # 0.3 s: nobody falls
    # the cost is the mean of the four starts' costs, plus the neighbour term (weight 1)
    assert best["cost"] == pytest.approx((sum(x["cost"] for x in starts) + best["summary"]["cost_nominal_start"]) / 4
                                         + sum(best["summary"]["neighbours"].values()))
    bad = run_cli("tune", str(scenario), "--posture-weight", "-1", cwd=ROOT)
    assert bad.returncode == 2 and "--posture-weight" in bad.stderr and "Traceback" not in bad.stderr
    reset = tmp_path / "tune_reset.toml"
    reset.write_text(scenario.read_text().replace("[free]", "[pattern_generator]\nreset_on_contact = true\n[free]"))
    bad = run_cli("tune", str(reset), "--timing-weight", "1", "--generations", "1", cwd=ROOT)
    assert bad.returncode == 2 and "--timing-weight" in bad.stderr and "phase reset" in bad.stderr, bad.stderr
    assert "Traceback" not in bad.stderr


def test_every_generation_writes_the_best_and_the_searchs_mean(tmp_path, monkeypatch):
    """tune.tune rewrites its files after each generation, also one that does not improve on the best: each
    candidate costs more than the one before (evaluate_robust replaced; the pool's one forked worker sees the
    replacement and counts its calls), so the best stays generation 1's while the mean written is the last
    generation's."""
    import itertools

    from scbw_bringup import tune

    calls = itertools.count()
    monkeypatch.setattr(tune, "evaluate_robust", lambda *a, **k: (7.0 + next(calls), {"fell": False}))
    scenario = tmp_path / "tune_flat.toml"
    scenario.write_text('name = "tune_flat"\n[free]\n"muscles.Theta_eq[1]" = [-0.4, 0.0]\n'
                        '"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')
    out = tmp_path / "best.json"
    seen = []
    best = tune.tune(load_scenario(str(scenario)), 0.1, 3, 4, 0.2, 1, 1.2, out, workers=1,
                     log=lambda line: seen.append((json.loads(out.read_text())["mean_generation"],
                                                   load_scenario(str(tmp_path / "best_mean.toml")).muscles.Theta_eq[1])))
    assert best["generation"] == 0 and best["cost"] == 7.0 and len(best["history"]) == 3     # its first candidate
    assert [g for g, _ in seen] == [0, 1, 2]                    # on disk after each generation, improving or not
    assert len({theta for _, theta in seen}) == 3               # and the mean file with it, as the mean moves
    assert seen[-1][1] == best["mean_values"]["muscles.Theta_eq[1]"]


def test_the_speed_weight_prices_each_m_per_s_away_from_the_target(normal_walking):
    from scbw_bringup.tune import evaluate

    c10, s = evaluate(normal_walking, 0.3, 1.2)                 # 0.3 s: no fall, so the speed term counts
    c0, _ = evaluate(normal_walking, 0.3, 1.2, speed_weight=0.0)
    c100, _ = evaluate(normal_walking, 0.3, 1.2, speed_weight=100.0)
    assert not s["fell"]
    gap = abs(s["mean_speed_mps"] - 1.2)
    assert c10 - c0 == pytest.approx(10.0 * gap) and c100 - c0 == pytest.approx(100.0 * gap) and gap > 0
    bad = run_cli("tune", "normal_walking", "--speed-weight", "-1", cwd=ROOT)
    assert bad.returncode == 2 and "--speed-weight" in bad.stderr and "Traceback" not in bad.stderr


def test_the_rms_feature_normative_strike_valley_and_loop_weights_price_their_terms(normal_walking):
    """rms_weight prices each degree of limit-cycle RMS; feature_weight the gait features' misses;
    normative_weight the RMS from the normative gait cycle; strike_weight the heel's backward
    velocity at its strikes; valley_weight the ankle's plantarflexion beyond its toe-off valley; loop_weight the ablation runs' survival
    beyond half their time: 0 for a body that falls in the first half either way, 0.5 each for
    one that stands to the end."""
    from scbw_bringup.tune import LOOP_KEYS, evaluate, loop_terms

    base, s = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0)
    c_rms, _ = evaluate(normal_walking, 6.0, 1.2, rms_weight=3.0)
    assert not s["fell"] and s["limit_cycle_rms_deg"] > 0
    assert c_rms - base == pytest.approx(3.0 * s["limit_cycle_rms_deg"])
    c_feat, sf = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, feature_weight=100.0)
    misses = sf["features"]
    assert set(misses) == {"vgrf_two_peaks", "braking_then_propulsion", "push_off_valley", "early_stance_knee",
                           "swing_knee"}
    # over its first 6 s the default has the push-off valley, the early-stance knee and the swing knee on its last
    # three strides (docs/MODEL.md, Findings: the default walk); stage 101's fit (the default before it) not the knee
    assert misses["push_off_valley"] == misses["early_stance_knee"] == misses["swing_knee"] == 0.0
    assert c_feat - base == pytest.approx(100.0 * sum(misses.values()))
    locked = load_scenario(STAGE_101_FIT)
    locked_base, _ = evaluate(locked, 6.0, 1.2, rms_weight=0.0)
    c_feat, sf = evaluate(locked, 6.0, 1.2, rms_weight=0.0, feature_weight=100.0)
    assert sf["features"]["early_stance_knee"] > 0.05 and sf["features"]["push_off_valley"] == 0.0
    assert c_feat - locked_base == pytest.approx(100.0 * sum(sf["features"].values()))
    c_norm, sn = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, normative_weight=50.0)
    assert set(sn["normative"]) == {"grf_bw", "joints_rad"} and min(sn["normative"].values()) > 0.1
    assert c_norm - base == pytest.approx(50.0 * sum(sn["normative"].values()))
    c_strike, ss = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, strike_weight=20.0)
    assert set(ss["strike"]) == {"heel_retraction_mps"} and ss["strike"]["heel_retraction_mps"] >= 0.0
    assert c_strike - base == pytest.approx(20.0 * ss["strike"]["heel_retraction_mps"])
    default_heel = ss["strike"]["heel_retraction_mps"]      # 0.97 over the first 6 s (stage 101's fit 0.0, 91's 0.37 m/s)
    still = load_scenario("normal_walking_paper_epochs")   # stage 25's heel lands about still (docs/MODEL.md, Findings)
    _, ss = evaluate(still, 6.0, 1.2, rms_weight=0.0, strike_weight=20.0)
    assert ss["strike"]["heel_retraction_mps"] < 0.2
    stiff = load_scenario("normal_walking_paper_stiffness")    # its heel lands sliding back (docs/MODEL.md, Findings)
    stiff_base, _ = evaluate(stiff, 6.0, 1.2, rms_weight=0.0)
    c_strike, ss = evaluate(stiff, 6.0, 1.2, rms_weight=0.0, strike_weight=20.0)
    assert ss["strike"]["heel_retraction_mps"] > 1.0 and default_heel < 0.6 * ss["strike"]["heel_retraction_mps"]
    assert c_strike - stiff_base == pytest.approx(20.0 * ss["strike"]["heel_retraction_mps"])
    c_prop, sp = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, propulsion_timing_weight=30.0)
    # the default turns forwards at 0.21 of stance (normative 0.53) and peaks at 0.49 (0.87) over the first 6 s
    # (stage 91's fit, the default before it: 0.17 and 0.60); normal_walking_d3 at 0.21 and 0.45-0.46: docs/MODEL.md, Findings
    assert sp["propulsion_timing"]["propulsion_onset"] > 0.2 and sp["propulsion_timing"]["propulsion_peak"] > 0.2
    assert c_prop - base == pytest.approx(30.0 * sum(sp["propulsion_timing"].values()))
    c_valley, sv = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, valley_weight=40.0)
    assert sv["valley"] == {"push_off_excess_rad": 0.0} and c_valley == base   # the default's deepest is at toe-off
    # stage 91's fit (the default before it) drops the foot in late swing to 21 deg below its toe-off angle over
    # the first 6 s: docs/MODEL.md, Tuning
    before = load_scenario(STAGE_91_FIT)
    before_base, _ = evaluate(before, 6.0, 1.2, rms_weight=0.0)
    c_valley, sv = evaluate(before, 6.0, 1.2, rms_weight=0.0, valley_weight=40.0)
    assert set(sv["valley"]) == {"push_off_excess_rad"} and sv["valley"]["push_off_excess_rad"] > np.radians(10.0)
    assert c_valley - before_base == pytest.approx(40.0 * sv["valley"]["push_off_excess_rad"])
    collapsing = normal_walking.with_values({"muscles.Theta_eq[1]": -0.6}, origin="test")   # falls within 2 s
    assert loop_terms(collapsing, 6.0) == {k: 0.0 for k in LOOP_KEYS}
    stays_up = loop_terms(normal_walking, 0.3)              # nobody falls in 0.3 s: 0.5 each
    assert stays_up == {k: 0.5 for k in LOOP_KEYS}
    c_loop, sl = evaluate(normal_walking, 0.3, 1.2, loop_weight=7.0)
    c_none, _ = evaluate(normal_walking, 0.3, 1.2)
    assert c_loop - c_none == pytest.approx(7.0 * 1.0) and sl["loops"] == stays_up


def test_the_hump_weight_prices_each_peak_beyond_two_by_how_far_it_stands_above_counting(normal_walking):
    """hump_terms: each vertical peak beyond a stride's two most prominent costs its prominence less the 0.05 BW
    that makes it count (a peak that flattens costs less and less, where the count jumps); two peaks cost
    nothing, a fall or no stride NO_STRIDE_MISS. The default has two humps (a third, barely counting, on one of
    its first strides); stage 110's fit five peaks."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, hump_terms

    strides = [{"vgrf_peak_prominences_bw": [0.12, 2.0, 1.5, 0.07]}, {"vgrf_peak_prominences_bw": [2.0, 1.4]}]
    assert hump_terms(strides) == {"extra_peak_bw": pytest.approx((0.07 + 0.02) / 2)}
    assert hump_terms(strides, fell=True) == hump_terms([]) == {"extra_peak_bw": NO_STRIDE_MISS}
    base, _ = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0)
    c_hump, sh = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, hump_weight=50.0)
    assert 0.0 <= sh["humps"]["extra_peak_bw"] < 0.01
    assert c_hump - base == pytest.approx(50.0 * sh["humps"]["extra_peak_bw"])
    five = load_scenario(ROOT / "scenarios/tuning/normal_walking_110_fit.toml")
    five_base, _ = evaluate(five, 6.0, 1.2, rms_weight=0.0)
    c_hump, sh = evaluate(five, 6.0, 1.2, rms_weight=0.0, hump_weight=50.0)
    assert sh["humps"]["extra_peak_bw"] > 0.1
    assert c_hump - five_base == pytest.approx(50.0 * sh["humps"]["extra_peak_bw"])


def test_the_normative_term_is_the_rms_from_the_normative_gait_cycle(normal_walking):
    """normative_terms on made-up strides with known answers: a right foot whose ground reaction is
    data/normative's mean curve misses it by almost nothing; the same without its horizontal force
    misses it by that curve's RMS over the two curves; a body standing still with every joint at 0
    misses the joints by the normative curves' own RMS."""
    from scbw_bringup.report import leg_length, normative_band, normative_joint, speed_class
    from scbw_bringup.tune import NO_STRIDE_MISS, normative_terms

    dt = normal_walking.simulation.dt
    weight = 700.0
    speed = speed_class(1.2, leg_length(normal_walking))
    pct, _, _, vertical = normative_band("ground_reaction_forces.csv", "Vertical", speed)
    _, _, _, horizontal = normative_band("ground_reaction_forces.csv", "Anterior/Posterior", speed)
    n_stride, strides = 1540, 5
    phase = (np.arange(n_stride * strides + 1) % n_stride) / n_stride * 100.0
    fy = weight * np.interp(phase, pct, vertical)
    stance = (phase > 0.0) & (phase < 60.0)                 # the heel loaded from strike to foot-off
    grf_y = np.zeros((len(phase), 4))
    grf_y[:, 0] = np.where(stance, np.clip(fy, 1.0, None), 0.0)
    grf_x = np.zeros_like(grf_y)
    grf_x[:, 0] = np.where(stance, weight * np.interp(phase, pct, horizontal), 0.0)
    a = {"grf_y": grf_y, "grf_x": grf_x, "q": np.zeros((len(phase), 9))}
    t = normative_terms(normal_walking, a, weight, 1.2)
    assert t["grf_bw"] < 0.02
    joints = [np.radians(normative_joint(j, speed)[3]) for j in ("hip", "knee", "ankle")]
    assert t["joints_rad"] == pytest.approx(np.sqrt(np.mean(np.square(joints))), rel=1e-9)
    # the right leg (only) on the normative curves, in the model's angles: trunk upright, so the
    # thigh's flexion is the hip angle; knee flexion is negative; the ankle angle is dorsiflexion
    theta = np.zeros((len(phase), 2, 3))
    hip, knee, ankle = (np.interp(phase, pct, j) for j in joints)
    theta[:, 0, 0], theta[:, 0, 1], theta[:, 0, 2] = ankle, -knee, hip
    theta[:, 1] = 0.3                                        # the left leg elsewhere
    a["q"][:, LEG_JOINTS_IN_Q] = theta.reshape(len(phase), 6)
    assert normative_terms(normal_walking, a, weight, 1.2)["joints_rad"] < 0.005
    a["grf_x"] = np.zeros_like(grf_x)
    no_x = normative_terms(normal_walking, a, weight, 1.2)["grf_bw"]
    assert no_x == pytest.approx(np.sqrt(np.mean(np.square(horizontal)) / 2.0), abs=0.005) and no_x > 0.04
    a["grf_y"] = np.zeros_like(grf_y)                       # no stride at all
    assert normative_terms(normal_walking, a, weight, 1.2) == {"grf_bw": NO_STRIDE_MISS, "joints_rad": NO_STRIDE_MISS}


def test_the_strike_term_is_the_heels_backward_speed_at_its_strikes(normal_walking):
    """strike_terms on made-up strides: every point of a body whose hip (and so whole body) moves
    horizontally at v has velocity v; the term is -v for a body moving backwards, 0 for one moving
    forwards, NO_STRIDE_MISS without a stride."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import X, PlanarKinematics, leg_angles
    from scbw_bringup import gait_features as gf
    from scbw_bringup.tune import NO_STRIDE_MISS, strike_terms

    weight, n_stride, strides = 700.0, 1540, 5
    kinematics, dt = PlanarKinematics(from_params(normal_walking)), normal_walking.simulation.dt
    measured = lambda a: gf.run_features(leg_angles(a["q"]), a["grf_x"], a["grf_y"], weight, dt,
                                         kinematics=kinematics, q=a["q"], qd=a["qd"])
    phase = (np.arange(n_stride * strides + 1) % n_stride) / n_stride
    grf_y = np.zeros((len(phase), 4))
    grf_y[:, 0] = np.where((phase > 0.0) & (phase < 0.6), weight, 0.0)     # right heel loaded 60 % of a stride
    a = {"grf_y": grf_y, "grf_x": np.zeros_like(grf_y), "q": np.zeros((len(phase), 9)), "qd": np.zeros((len(phase), 9))}
    for v, expected in ((-0.7, 0.7), (0.4, 0.0)):
        a["qd"][:, X] = v
        assert strike_terms(measured(a))["heel_retraction_mps"] == pytest.approx(expected, abs=1e-12)
    a["grf_y"] = np.zeros_like(grf_y)
    assert strike_terms(measured(a)) == {"heel_retraction_mps": NO_STRIDE_MISS}


def test_the_propulsion_timing_term_is_the_distance_from_the_normative_stance(normal_walking):
    """propulsion_timing_terms on made-up strides whose stance force turns forwards and peaks at known
    fractions of stance: the term is the distance of each from the normative stance's (Free class at
    1.2 m/s), NO_STRIDE_MISS without a stride."""
    from scbw_bringup.report import normative_propulsion_timing
    from scbw_bringup.tune import NO_STRIDE_MISS, propulsion_timing_terms

    onset, peak = normative_propulsion_timing("Free")
    strides = [{"propulsion_onset_stance": 0.2, "propulsion_peak_stance": 0.4},
               {"propulsion_onset_stance": 0.6, "propulsion_peak_stance": 0.9}]
    t = propulsion_timing_terms(normal_walking, strides, 1.2)
    assert t["propulsion_onset"] == pytest.approx((abs(0.2 - onset) + abs(0.6 - onset)) / 2)
    assert t["propulsion_peak"] == pytest.approx((abs(0.4 - peak) + abs(0.9 - peak)) / 2)
    human = [{"propulsion_onset_stance": onset, "propulsion_peak_stance": peak}]
    assert propulsion_timing_terms(normal_walking, human, 1.2) == {"propulsion_onset": 0.0, "propulsion_peak": 0.0}
    assert propulsion_timing_terms(normal_walking, [], 1.2) == {"propulsion_onset": NO_STRIDE_MISS,
                                                                "propulsion_peak": NO_STRIDE_MISS}


def test_the_valley_term_is_the_mean_excess_of_the_strides():
    """valley_terms: the mean push_off_excess_rad of the strides, NO_STRIDE_MISS without one or for a
    run that fell."""
    from scbw_bringup.tune import NO_STRIDE_MISS, valley_terms

    assert valley_terms([{"push_off_excess_rad": 0.1}, {"push_off_excess_rad": 0.3}]) == {
        "push_off_excess_rad": pytest.approx(0.2)}
    assert valley_terms([{"push_off_excess_rad": 0.0}]) == {"push_off_excess_rad": 0.0}
    assert valley_terms([]) == {"push_off_excess_rad": NO_STRIDE_MISS}
    assert valley_terms([{"push_off_excess_rad": 0.0}], fell=True) == {"push_off_excess_rad": NO_STRIDE_MISS}


def test_with_falls_miss_features_a_fall_earns_no_feature_credit(normal_walking):
    """feature_terms of a run that fell, with fell passed, are NO_STRIDE_MISS each, whatever its strides;
    evaluate passes it only with falls_miss_features: a body that falls in 2 s then costs more."""
    from scbw_bringup import gait_features as gf
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, feature_terms

    good = [{"vgrf_peaks": [1, 8], "stance_samples": 10, "braking_bw": -0.1, "propulsion_bw": 0.1,
             "push_off_from_toe_off": 0.0, "push_off_depth_rad": 0.5, "early_knee_flexion_rad": 0.1,
             "swing_knee_flexion_rad": 1.0}]
    assert feature_terms(good) == {k: 0.0 for k in gf.FEATURES}
    assert feature_terms(good, fell=True) == {k: NO_STRIDE_MISS for k in gf.FEATURES}
    collapsing = normal_walking.with_values({"muscles.Theta_eq[1]": -0.6}, origin="test")   # falls within 2 s
    c, s = evaluate(collapsing, 3.0, 1.2, feature_weight=100.0)
    c_strict, s_strict = evaluate(collapsing, 3.0, 1.2, feature_weight=100.0, falls_miss_features=True)
    assert s["fell"] and s_strict["features"] == {k: NO_STRIDE_MISS for k in gf.FEATURES}
    assert c_strict - c == pytest.approx(100.0 * sum(NO_STRIDE_MISS - v for v in s["features"].values()))


def test_a_candidate_whose_cost_is_not_a_number_ranks_last(normal_walking, monkeypatch):
    """CMA-ES ranks costs; a NaN (e.g. from a feature of an empty stance) must not rank anywhere:
    evaluate() and, as a backstop, the worker give it BROKEN_COST."""
    from scbw_bringup import tune

    monkeypatch.setattr(tune, "feature_terms", lambda *a: {"push_off_valley": float("nan")})
    cost, s = tune.evaluate(normal_walking, 0.3, 1.2, feature_weight=1.0)
    assert cost == tune.BROKEN_COST and "nan" in s["error"] and not s["fell"]
    assert tune.evaluate(normal_walking, 0.3, 1.2)[0] < tune.BROKEN_COST      # without the NaN term
    monkeypatch.setattr(tune, "evaluate_robust", lambda *a, **k: (float("nan"), {"fell": False}))
    cost, s = tune._worker((normal_walking, {}, 0.1, 1.2, False, 0.0, {}))
    assert cost == tune.BROKEN_COST and "nan" in s["error"]


def test_a_run_that_diverges_costs_its_fall_and_more(normal_walking, monkeypatch):
    """A knee lock 1000 x as stiff (K_k 5e6 Nm/rad) blows up at dt = 0.5 ms within 0.4 s (C18). With
    stage 68's heavy terms a plain fall costs more than 1e4, the flat cost a divergence had until
    2026-12-20, which CMA-ES then ranked above every fall. Now it costs what it would as a fall, plus
    DIVERGED_PENALTY, and so more than a body that falls later without blowing up."""
    from scbw_bringup import run, tune

    heavy = dict(feature_weight=2000.0, count_weight=300.0, lock_weight=5000.0, knee_weight=2000.0,
                 falls_miss_features=True)
    collapsing = normal_walking.with_values({"muscles.Theta_eq[1]": -0.6}, origin="test")   # falls within 2 s
    fall, s = tune.evaluate(collapsing, 3.0, 1.2, **heavy)
    assert s["fell"] and not s["diverged"] and fall > 1e4
    wild = normal_walking.with_values({"knee_lock.K_k": 5e6}, origin="test")
    blown, s = tune.evaluate(wild, 3.0, 1.2, **heavy)
    assert s["fell"] and s["diverged"] and s["fall_time_s"] < 0.4
    assert blown > fall
    real = run.summary_of
    monkeypatch.setattr(run, "summary_of", lambda *a: dict(real(*a), diverged=False))
    as_fall, s = tune.evaluate(wild, 3.0, 1.2, **heavy)
    assert s["fell"] and blown == pytest.approx(as_fall + tune.DIVERGED_PENALTY)
    monkeypatch.setattr(tune, "evaluate_robust", lambda *a, **k: (12.5, {"fell": False}))
    assert tune._worker((normal_walking, {}, 0.1, 1.2, False, 0.0, {}))[0] == 12.5


def test_the_count_term_is_the_fraction_of_strides_without_each_feature():
    """count_terms: per feature, the fraction of the strides that fail gait_features.feature_checks;
    1 each without a stride or for a run that fell; evaluate prices it by count_weight."""
    from scbw_bringup import gait_features as gf
    from scbw_bringup.tune import count_terms

    n = 100
    good = {"vgrf_peaks": [20, 80], "stance_samples": n, "braking_bw": -0.1, "propulsion_bw": 0.1,
            "push_off_from_toe_off": 0.05, "push_off_depth_rad": np.radians(15.0),
            "early_knee_flexion_rad": np.radians(8.0), "swing_knee_flexion_rad": np.radians(60.0)}
    one_hump = dict(good, vgrf_peaks=[40])
    straight_knee = dict(good, early_knee_flexion_rad=np.radians(1.0))
    assert all(gf.feature_checks(good).values())
    terms = count_terms([good, one_hump, straight_knee])
    assert terms == {"vgrf_two_peaks": pytest.approx(1 / 3), "braking_then_propulsion": 0.0, "push_off_valley": 0.0,
                     "early_stance_knee": pytest.approx(1 / 3), "swing_knee": 0.0}
    assert count_terms([]) == {k: 1.0 for k in gf.FEATURES}
    assert count_terms([good], fell=True) == {k: 1.0 for k in gf.FEATURES}


def test_the_count_weight_prices_the_missing_features(normal_walking):
    """evaluate adds count_weight x the sum of count_terms: over its first 6 s the default has the valley, the
    early-stance knee and the swing knee in each of its last three strides (its humps and braking are still
    forming); stage 101's fit (the default before it) lacks the early-stance knee bending in each, stage 91's
    fit (the one before that) the push-off valley too (docs/MODEL.md, Findings)."""
    from scbw_bringup.tune import evaluate

    base, _ = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(normal_walking, 6.0, 1.2, rms_weight=0.0, count_weight=50.0)
    assert s["counts"]["push_off_valley"] == s["counts"]["early_stance_knee"] == s["counts"]["swing_knee"] == 0.0
    assert cost - base == pytest.approx(50.0 * sum(s["counts"].values()))
    locked = load_scenario(STAGE_101_FIT)
    base, _ = evaluate(locked, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(locked, 6.0, 1.2, rms_weight=0.0, count_weight=50.0)
    assert s["counts"]["push_off_valley"] == 0.0 and s["counts"]["early_stance_knee"] == 1.0
    assert cost - base == pytest.approx(50.0 * sum(s["counts"].values()))
    before = load_scenario(STAGE_91_FIT)
    base, _ = evaluate(before, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(before, 6.0, 1.2, rms_weight=0.0, count_weight=50.0)
    assert s["counts"]["push_off_valley"] == 1.0 and s["counts"]["early_stance_knee"] == 1.0
    assert cost - base == pytest.approx(50.0 * sum(s["counts"].values()))


def test_the_knee_term_shrinks_as_a_locked_knee_nears_flexion(normal_walking):
    """knee_terms: max(0, the most flexed angle after the most extended one + 3 deg), the mean of the
    strides; NO_STRIDE_MISS for no stride or a fall. Stage 101's fit (the default before the present one)
    keeps its knee in its lock, past straight, so it misses by more than 3 deg (6.0 over the first 6 s);
    evaluate prices it by knee_weight."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, knee_terms

    at = lambda d: {"early_knee_lowest_after_peak_rad": np.radians(d)}
    assert knee_terms([at(2.0), at(0.0)]) == {"knee_above_flexion_rad": pytest.approx(np.radians(4.0))}
    assert knee_terms([at(-5.0)]) == {"knee_above_flexion_rad": 0.0}
    assert knee_terms([]) == {"knee_above_flexion_rad": NO_STRIDE_MISS}
    assert knee_terms([at(-5.0)], fell=True) == {"knee_above_flexion_rad": NO_STRIDE_MISS}
    locked = load_scenario(STAGE_101_FIT)
    base, _ = evaluate(locked, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(locked, 6.0, 1.2, rms_weight=0.0, knee_weight=100.0)
    assert np.radians(3.0) < s["knee"]["knee_above_flexion_rad"] < np.radians(8.0)
    assert cost - base == pytest.approx(100.0 * s["knee"]["knee_above_flexion_rad"])


def test_the_lock_term_is_the_stance_knees_mean_lock_torque():
    """lock_terms: the mean |Eq. 1 torque| of the right knee over the stance samples of the last three
    right strides, over weight x leg length; 0 for a knee held off its lock; NO_STRIDE_MISS for no stride
    or a fall. On made-up strides (1 s each, 0.6 s of stance) a knee resting 0.02 rad past straight in
    stance carries K_k x 0.02; normal_walking_d3's VA presses its knee into the lock (0.27; docs/MODEL.md,
    Findings: the knee in its lock, measured on that walk), and evaluate prices the term by lock_weight."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, lock_terms
    from scbw_body.kinematics import LEG_JOINTS_IN_Q

    p = load_scenario("normal_walking_d3")
    dt = p.simulation.dt
    n = int(round(5.0 / dt))
    t = np.arange(n) * dt
    stance = (t % 1.0) >= 0.4                       # strikes at 0.4, 1.4, ... s; toe-off 0.6 s later
    grf_y = np.zeros((n, 4))
    grf_y[stance, 0] = grf_y[stance, 1] = 300.0
    right_knee = LEG_JOINTS_IN_Q[1]                 # q index of the right knee (Eq. 18 angle)
    q, qd = np.zeros((n, 9)), np.zeros((n, 9))
    q[:, right_knee] = np.where(stance, 0.02, -1.0)   # past straight in stance, flexed in swing
    weight, length = 700.0, 0.9
    load = lock_terms(p, q, qd, grf_y, weight, length)["knee_lock_load"]
    assert load == pytest.approx(p.knee_lock.K_k * 0.02 / (weight * length))
    q[:, right_knee] = np.where(stance, -0.1, -1.0)   # off its lock in stance
    assert lock_terms(p, q, qd, grf_y, weight, length) == {"knee_lock_load": 0.0}
    assert lock_terms(p, q, qd, np.zeros((n, 4)), weight, length) == {"knee_lock_load": NO_STRIDE_MISS}
    assert lock_terms(p, q, qd, grf_y, weight, length, fell=True) == {"knee_lock_load": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, lock_weight=100.0)
    assert 0.1 < s["lock"]["knee_lock_load"] < 0.6
    assert cost - base == pytest.approx(100.0 * s["lock"]["knee_lock_load"])


def test_the_loading_term_prices_the_reaction_in_front_of_the_knee(normal_walking):
    """loading_terms: the mean over the last three right strides of the reaction's line ahead of the knee
    (knee_loading.knee_loading, tested on known answers in tests/test_report.py), kept where it is in front,
    over the first 10 % of each stride. The default's foot lands flat and the reaction passes 3-6 cm in
    front of the knee there (docs/MODEL.md, Findings: the ground holds the landing knee too); no stride or
    a fall misses it by NO_STRIDE_MISS; evaluate prices it by loading_weight."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, loading_terms

    p = normal_walking
    assert loading_terms([], None) == {"grf_ahead_of_knee_in_loading_m": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, loading_weight=100.0)
    assert 0.02 < s["loading"]["grf_ahead_of_knee_in_loading_m"] < 0.2
    assert cost - base == pytest.approx(100.0 * s["loading"]["grf_ahead_of_knee_in_loading_m"])


def test_heel_rocker_miss_counts_the_toe_and_a_bounce():
    """knee_loading.heel_rocker_miss on known heel shares: over the first HEEL_ROCKER_FRACTION of the stride,
    the samples before the first load are skipped, the heel alone misses nothing, half the load on the toe
    misses 0.5, and a sample without load after the first (a bounce) misses 1."""
    from scbw_bringup.knee_loading import HEEL_ROCKER_FRACTION, heel_rocker_miss

    n = 1000
    window = int(HEEL_ROCKER_FRACTION * n)                 # 50 samples of a 1000-sample stride
    stride = (0, 600, n)
    share = np.full(n, np.nan)
    share[10:] = 1.0                                       # unloaded for 10 samples, then the heel alone
    assert heel_rocker_miss(share, stride) == 0.0
    share[10:window] = 0.5                                 # foot flat at once
    assert heel_rocker_miss(share, stride) == pytest.approx(0.5)
    share[10:window] = 1.0
    share[20:30] = np.nan                                  # the heel bounces off for 10 of the 40 loaded-on samples
    assert heel_rocker_miss(share, stride) == pytest.approx(10 / 40)
    share[window:] = 0.0                                   # the toe after the window does not count
    assert heel_rocker_miss(share, stride) == pytest.approx(10 / 40)
    assert heel_rocker_miss(np.full(n, np.nan), stride) == 1.0


def test_the_landing_term_prices_a_flat_landing():
    """landing_terms: the heel's missing share of the first load (heel_rocker_miss) and the ankle at heel strike
    outside the normative band (-2.1 to 3.5 deg at free speed), means of the last three right strides.
    normal_walking_d3's foot lands 16 deg plantarflexed and is flat within 10 ms (docs/MODEL.md, Findings: the
    ground holds the landing knee too, measured on that walk); no stride or a fall misses each by NO_STRIDE_MISS;
    evaluate prices their sum by landing_weight."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, landing_terms

    p = load_scenario("normal_walking_d3")
    none = landing_terms(p, np.zeros((1000, 9)), [], None, 1.2)
    assert none == {"heel_rocker_miss": NO_STRIDE_MISS, "ankle_at_strike_rad": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, landing_weight=100.0)
    assert 0.1 < s["landing"]["heel_rocker_miss"] < 0.6
    assert np.radians(8.0) < s["landing"]["ankle_at_strike_rad"] < np.radians(20.0)
    assert cost - base == pytest.approx(100.0 * sum(s["landing"].values()))


def test_the_whip_term_prices_a_swing_knee_faster_than_a_human_s(normal_walking):
    """whip_terms: max(0, 1 - normative / rate) of each stride's fastest late-swing knee extension, against the
    normative knee's (3.4 deg per % of the cycle at free speed, 6.0 rad per stride); the default's knee
    extends about 1.7 times as fast, stage 101's fit's (the default before it) 3.4 times (docs/MODEL.md,
    Findings: the swing knee whips). No stride or a fall
    misses it by NO_STRIDE_MISS; evaluate prices it by whip_weight."""
    from scbw_bringup.report import normative_swing_knee_extension_rate
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, whip_terms

    p = normal_walking
    normative = normative_swing_knee_extension_rate("Free")
    assert np.radians(3.3 * 100) < normative < np.radians(3.5 * 100)
    slow, fast = {"swing_knee_extension_rate": 0.5 * normative}, {"swing_knee_extension_rate": 4.0 * normative}
    assert whip_terms(p, [slow, fast], 1.2) == {"swing_knee_whip": pytest.approx(0.5 * 0.75)}
    assert whip_terms(p, [], 1.2) == whip_terms(p, [slow], 1.2, fell=True) == {"swing_knee_whip": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, whip_weight=100.0)
    assert 0.3 < s["whip"]["swing_knee_whip"] < 0.5
    assert cost - base == pytest.approx(100.0 * s["whip"]["swing_knee_whip"])


def test_the_loading_response_term_prices_the_knee_from_heel_strike_to_its_flexion_peak():
    """loading_response_terms: how far the right knee's flexion lies outside the normative band over the normative
    samples from heel strike to the end of loading response (the mean knee's first flexion peak, 12 % of the cycle
    at free speed), mean over the strides given. A knee on the band's mean misses nothing, a straight one misses
    the band's lower edge on the mean, one 2 deg above the band misses 2 deg. No stride or a fall misses it by
    NO_STRIDE_MISS; evaluate prices it by loading_response_weight, and the default's knee, which bends by about
    4 deg after the impact where a human's flexes by 15-20 deg, misses it by 10-25 deg."""
    from scbw_body.kinematics import q_from_leg_angles
    from scbw_bringup.report import normative_joint
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, loading_response_terms, loading_response_window

    p = load_scenario("normal_walking")
    assert loading_response_window("Free") == pytest.approx(0.12)
    pct, lo, hi, mean = normative_joint("knee", "Free")
    window = pct <= 12.0
    assert window.sum() == 7 and lo[0] < lo[6] - 10.0                        # the band flexes by > 10 deg over it
    percent = np.arange(101.0)                                              # one sample per % of a 100-sample stride

    def stride_with(flexion_deg):
        q = np.array([q_from_leg_angles(0.0, 0.9, 0.0, [[0.0, -np.radians(k), 0.2], [0.0, -0.3, -0.2]])
                      for k in flexion_deg])
        return q, [(0, 60, 100)]

    on_mean = stride_with(np.interp(percent, pct, mean))
    straight = stride_with(np.zeros(101))
    above = stride_with(np.interp(percent, pct, hi) + 2.0)
    key = "knee_outside_loading_band_rad"
    assert loading_response_terms(p, *on_mean, 1.2)[key] == pytest.approx(0.0, abs=1e-9)
    assert loading_response_terms(p, *straight, 1.2)[key] == pytest.approx(np.radians(lo[window].mean()))
    assert loading_response_terms(p, *above, 1.2)[key] == pytest.approx(np.radians(2.0))
    assert loading_response_terms(p, straight[0], [], 1.2) == loading_response_terms(p, *straight, 1.2, fell=True) \
        == {key: NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, loading_response_weight=100.0)
    assert np.radians(10.0) < s["loading_response"][key] < np.radians(25.0)
    assert cost - base == pytest.approx(100.0 * s["loading_response"][key])


def test_the_symmetry_term_prices_a_limp():
    """symmetry_terms: |hip over the right stance ankle - hip over the left| (m) over the single support of the
    run's second half. Made-up samples: in the second half the right leg stands alone pitched 0.1 rad (upper end
    ahead) and the left alone pitched -0.05 rad, so the hip lies (L_th + L_sh) sin 0.1 ahead of the one ankle
    and (L_th + L_sh) sin 0.05 behind the other; the first half (one pose throughout, whichever leg stands) does
    not count. A second half where the left leg never stands alone, or a fall, misses it by NO_STRIDE_MISS.
    evaluate prices it by symmetry_weight; bent walking's two legs agree to 2 cm (tests/test_bent_walking.py)."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics, q_from_leg_angles
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, symmetry_terms

    p = load_scenario("normal_walking")
    kin = PlanarKinematics(from_params(p))
    pose = {leg: q_from_leg_angles(0.0, 0.9, 0.0, [[0.0, 0.0, -pitch], [0.3, -0.8, 0.5]] if leg == 0
                                   else [[0.3, -0.8, 0.5], [0.0, 0.0, -pitch]])
            for leg, pitch in ((0, 0.1), (1, -0.05))}
    alone = {0: [500.0, 0.0, 0.0, 0.0], 1: [0.0, 0.0, 500.0, 0.0]}       # [R heel, R toe, L heel, L toe] (N)
    legs = [0] * 15 + [1] * 15 + [0] * 15 + [1] * 15           # the first half alike, the second half limps
    q = np.array([pose[leg] if i >= 30 else pose[0] for i, leg in enumerate(legs)])
    grf_y = np.array([alone[leg] for leg in legs])
    L = kin.L_th + kin.L_sh
    assert symmetry_terms(kin, q, grf_y)["hip_asymmetry_m"] == pytest.approx(L * (np.sin(0.1) + np.sin(0.05)))
    right_only = np.array([alone[0]] * 60)
    assert symmetry_terms(kin, q, right_only) == symmetry_terms(kin, q, grf_y, fell=True) \
        == {"hip_asymmetry_m": NO_STRIDE_MISS}
    bent = load_scenario("bent_walking")
    base, _ = evaluate(bent, 6.0, 1.5, rms_weight=0.0)
    cost, s = evaluate(bent, 6.0, 1.5, rms_weight=0.0, symmetry_weight=100.0)
    assert 0.0 < s["symmetry"]["hip_asymmetry_m"] < 0.05
    assert cost - base == pytest.approx(100.0 * s["symmetry"]["hip_asymmetry_m"])


def test_the_slip_term_prices_the_stance_foot_sliding_back():
    """slip_terms: how far the right heel and toe slide backwards on the ground, m per stride over the last three
    right strides (foot_slip.foot_slip, which tests/test_report.py checks against known answers and against the
    ground model's own stick/slip state). On the default the toe slides back several centimetres per stride at push-off, its heel
    a fifth of that (0.054 and 0.010 m over 8 s) (docs/MODEL.md, Findings: "The stance toe slides back at push-off"); evaluate adds slip_weight times
    their sum; a fall, or no stride, misses each by NO_STRIDE_MISS."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, slip_terms

    p = load_scenario("normal_walking")
    base, _ = evaluate(p, 8.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 8.0, 1.2, rms_weight=0.0, slip_weight=1000.0)
    slip = s["slip"]
    assert slip["toe_back_m"] > 0.03 and slip["toe_back_m"] > 3 * slip["heel_back_m"] >= 0.0
    assert cost - base == pytest.approx(1000.0 * (slip["toe_back_m"] + slip["heel_back_m"]))
    missed = {"heel_back_m": NO_STRIDE_MISS, "toe_back_m": NO_STRIDE_MISS}
    a = {"q": np.zeros((10, 9)), "qd": np.zeros((10, 9)), "grf_x": np.zeros((10, 4)), "grf_y": np.zeros((10, 4))}
    assert slip_terms(p, None, a, 0.0005, []) == missed
    assert slip_terms(p, None, a, 0.0005, [(0, 5, 9)], fell=True) == missed


def test_feature_strides_reads_more_of_the_walk():
    """evaluate(feature_strides=N): the stride-based terms read the last N right strides (3 unless given).
    Stage 96's fit has the push-off valley on its last three right strides at 20 s, but not on all of the ten
    before (80 % of its last 30 at 30 s): read over ten, the count term finds it missing on some."""
    from scbw_bringup.tune import FEATURE_STRIDES, evaluate

    p = load_scenario(str(ROOT / "scenarios" / "tuning" / "normal_walking_96_fit.toml"))
    assert FEATURE_STRIDES == 3
    _, three = evaluate(p, 20.0, 1.2, rms_weight=0.0, count_weight=1.0)
    _, ten = evaluate(p, 20.0, 1.2, rms_weight=0.0, count_weight=1.0, feature_strides=10)
    assert three["counts"]["push_off_valley"] == 0.0
    assert 0.0 < ten["counts"]["push_off_valley"] < 1.0
    assert ten["counts"]["swing_knee"] == 0.0


def test_the_strike_knee_term_prices_a_knee_that_lands_straight():
    """strike_knee_terms: how far the right knee's flexion at heel strike lies outside the normative band at 0 %
    of the cycle (5.6 to 11.2 deg at free speed), mean of the strides given. normal_walking_d3's knee reaches its
    lock before the strike and lands 2 deg past straight (docs/MODEL.md, Findings: the swing knee whips,
    measured on that walk), so it misses the band by about its lower edge. No stride or a fall misses it by
    NO_STRIDE_MISS; evaluate prices it by strike_knee_weight."""
    from scbw_body.kinematics import q_from_leg_angles
    from scbw_bringup.report import normative_joint
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, strike_knee_terms

    p = load_scenario("normal_walking_d3")
    _, lo, hi, _ = normative_joint("knee", "Free")
    assert 5.0 < lo[0] < 6.0 and 11.0 < hi[0] < 12.0
    flexion = [lo[0] - 3.0, 0.5 * (lo[0] + hi[0]), hi[0] + 1.0]           # deg: below, inside, above the band
    q = np.array([q_from_leg_angles(0.0, 0.9, 0.0, [[0.0, -np.radians(k), 0.2], [0.0, -0.3, -0.2]]) for k in flexion])
    strides = [(i, i, i) for i in range(3)]                                  # (strike, toe-off, next strike)
    assert strike_knee_terms(p, q, strides[:1], 1.2) == {"knee_at_strike_rad": pytest.approx(np.radians(3.0))}
    assert strike_knee_terms(p, q, strides[1:2], 1.2) == {"knee_at_strike_rad": 0.0}
    assert strike_knee_terms(p, q, strides, 1.2) == {"knee_at_strike_rad": pytest.approx(np.radians(4.0) / 3)}
    assert strike_knee_terms(p, q, [], 1.2) == strike_knee_terms(p, q, strides, 1.2, fell=True) \
        == {"knee_at_strike_rad": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, strike_knee_weight=100.0)
    assert np.radians(lo[0]) <= s["strike_knee"]["knee_at_strike_rad"] < np.radians(lo[0] + 4.0)
    assert cost - base == pytest.approx(100.0 * s["strike_knee"]["knee_at_strike_rad"])


def test_the_support_term_prices_a_body_that_comes_off_the_ground(normal_walking):
    """support_terms: how far both feet's vertical reaction drops, between the right heel strike and the
    middle of the stride (the normative opposite foot's contact), below the least a human's stance leg carries
    in single support (normative_single_support: the normative band's lower edge, 0.70 BW at 28 % of the cycle
    at free speed). The default rings on the
    ground's springs and nearly leaves it after the impact (docs/MODEL.md, Findings: "The vertical humps
    are the body ringing on the ground"). No stride or a fall misses it by NO_STRIDE_MISS; evaluate prices it
    by support_weight."""
    from scbw_bringup.tune import NO_STRIDE_MISS, evaluate, normative_single_support, support_terms

    p = normal_walking
    floor, contact = normative_single_support(p, 1.2)
    assert 0.69 < floor < 0.71 and contact == 0.5
    w, n = 800.0, 2000                                  # N; samples of a made-up record, strides of 1000
    grf = np.zeros((n, 4))
    grf[:, 0] = w                                        # the right heel carries the body throughout...
    grf[200:300, 0] = 0.3 * w                            # ...but 0.3 BW for 50 ms in the first stride's first half
    grf[1700:1800, 0] = 0.0                              # and nothing in the second stride's second half (not looked at)
    strides = [(0, 600, 1000), (1000, 1600, 2000)]
    assert support_terms(p, grf, w, strides[:1], 1.2) == {"support_shortfall_bw": pytest.approx(floor - 0.3)}
    assert support_terms(p, grf, w, strides[1:], 1.2) == {"support_shortfall_bw": 0.0}
    assert support_terms(p, grf, w, strides, 1.2) == {"support_shortfall_bw": pytest.approx(0.5 * (floor - 0.3))}
    grf[:, 2] = 0.5 * w                                  # the left foot's share counts too
    assert support_terms(p, grf, w, strides[:1], 1.2) == {"support_shortfall_bw": 0.0}
    assert support_terms(p, grf, w, [], 1.2) == support_terms(p, grf, w, strides, 1.2, fell=True) \
        == {"support_shortfall_bw": NO_STRIDE_MISS}
    base, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    cost, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, support_weight=100.0)
    # down to 0.12 BW in the ring's trough over the first 6 s (normal_walking_a3's: 0.05)
    assert 0.5 < s["support"]["support_shortfall_bw"] < floor
    assert cost - base == pytest.approx(100.0 * s["support"]["support_shortfall_bw"])


def test_the_flight_weight_prices_the_time_with_both_feet_off_the_ground():
    """flight_weight prices the fraction of the run with neither foot on the ground (gait.flight_fraction);
    100 unless given, as tuning stages 1-79 ran. Stage 79's fit leaves the ground on about half its steps
    (docs/MODEL.md, Tuning, stage 79): 0.2 % of its first 6 s."""
    from scbw_bringup.tune import evaluate

    p = load_scenario(ROOT / "scenarios" / "tuning" / "normal_walking_79_fit.toml")
    base, s = evaluate(p, 6.0, 1.2, rms_weight=0.0, flight_weight=0.0)
    assert 0.001 < s["flight_fraction"] < 0.01 and not s["fell"]
    heavy, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0, flight_weight=1e4)
    assert heavy - base == pytest.approx(1e4 * s["flight_fraction"])
    default, _ = evaluate(p, 6.0, 1.2, rms_weight=0.0)
    assert default - base == pytest.approx(100.0 * s["flight_fraction"])
    bad = run_cli("tune", "normal_walking", "--flight-weight", "-1", cwd=ROOT)
    assert bad.returncode == 2 and "--flight-weight" in bad.stderr and "Traceback" not in bad.stderr


def test_the_loop_term_from_every_start_is_the_mean_of_their_ablations(normal_walking, monkeypatch):
    """--loop-all-starts: the ablation runs (loop_terms) from each of the four starts of --start-perturbation,
    and their mean priced by loop_weight; without it only Appendix C's start is ablated (stages 1-81)."""
    from scbw_bringup import tune

    starts = tune.perturbed_starts(normal_walking, 0.03)
    hip = lambda p: (p.initial_state.theta_right[2], p.initial_state.theta_left[2])
    terms = {hip(p): {k: 0.1 * (i + 1) * (j + 1) for j, k in enumerate(tune.LOOP_KEYS)} for i, p in enumerate(starts)}
    assert len(terms) == 4
    seen = []

    def evaluate(p, *args, **weights):                        # the i-th start walks at cost 100 + i
        seen.append(hip(p))
        return 99.0 + len(seen), {"fell": False, "fall_time_s": None}

    monkeypatch.setattr(tune, "evaluate", evaluate)
    monkeypatch.setattr(tune, "loop_terms", lambda p, d: terms[hip(p)])
    nominal, s1 = tune.evaluate_robust(normal_walking, 1.0, 1.2, False, 0.03, loop_weight=10.0)
    assert seen == [hip(p) for p in starts]
    base = (100.0 + 101.0 + 102.0 + 103.0) / 4
    assert nominal == pytest.approx(base + 10.0 * sum(terms[hip(starts[0])].values()))
    seen.clear()
    every, s4 = tune.evaluate_robust(normal_walking, 1.0, 1.2, False, 0.03, loop_weight=10.0, loop_all_starts=True)
    mean = {k: np.mean([t[k] for t in terms.values()]) for k in tune.LOOP_KEYS}
    assert s4["loops"] == pytest.approx(mean) and len(s4["loops_by_start"]) == 4
    assert every == pytest.approx(base + 10.0 * sum(mean.values()))
    assert every > nominal                                   # the perturbed starts' terms are larger here


def test_the_best_candidates_scenario_loads_as_the_candidate(tmp_path):
    """scbw tune writes its best beside the JSON as a scenario (tune.write_best): loaded, it is the
    tuned scenario with the best values, its [free] table kept, so it runs and can be tuned on."""
    from scbw_bringup.tune import write_best
    params = load_scenario(str(ROOT / "scenarios" / "tuning" / "normal_walking_95.toml"))
    values = {k: lo + 0.37 * (hi - lo) for k, (lo, hi) in params.free.items()}
    out = tmp_path / "best.json"
    write_best(params, {"cost": 123.4, "values": values, "summary": {}, "generation": 6}, out)
    assert json.loads(out.read_text())["values"] == values
    loaded = load_scenario(str(out.with_suffix(".toml")))
    assert loaded.as_dict() == params.with_values(values).as_dict()
    assert loaded.muscles.slack_viscosity is False                      # a key the scenario sets, kept
    assert dict(loaded.free) == dict(params.free) and loaded.duration_s == params.duration_s
    assert loaded.scenario_name == "tune_normal_walking_95_best" and "generation 7" in loaded.description
    text = out.with_suffix(".toml").read_text()
    assert "foot_placement_gain = 0.0" in text         # set by the scenario, equal to the base file's: kept
    from scbw_bringup.tune import scenario_text
    odd = tmp_path / "odd.toml"
    odd.write_text(scenario_text(params, values, "odd", "a fit \U0001F600 \"quoted\" \\ back"))
    assert load_scenario(str(odd)).description == "a fit \U0001F600 \"quoted\" \\ back"


def test_tune_refuses_an_out_whose_scenario_would_overwrite_one_it_did_not_write(tmp_path):
    scenario = tmp_path / "tune_small.toml"
    scenario.write_text('name = "tune_small"\n[free]\n"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "tune_small.json"), "--generations", "1", cwd=ROOT)
    assert r.returncode == 2 and "the scenario being tuned" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "mine.toml").write_text("# my notes\n")
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "mine.json"), "--generations", "1", cwd=ROOT)
    assert r.returncode == 2 and "which scbw tune did not write" in r.stderr
    assert (tmp_path / "mine.toml").read_text() == "# my notes\n" and not (tmp_path / "mine.json").exists()
    (tmp_path / "other_mean.toml").write_text("# my notes\n")              # nor the mean's (OUT_mean.toml)
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "other.json"), "--generations", "1", cwd=ROOT)
    assert r.returncode == 2 and "the search's mean" in r.stderr and not (tmp_path / "other.json").exists()


def test_the_neighbour_term_counts_the_neighbours_that_fall_or_miss_features():
    """tune.neighbour_terms (--neighbour-weight): settings around a fit, every [free] value moved at once
    (sweep.random_settings' draws), each run from Appendix C's start. So close that they are the fit, they
    walk with the fit's four features (the early-stance knee missing: 1 of 5); moved by half of every
    range, they fall and miss all five."""
    from scbw_bringup.tune import neighbour_terms
    fit = load_scenario(STAGE_101_FIT)
    assert neighbour_terms(fit, 2, 1e-9, 3, 6.0) == {"neighbour_falls": 0.0,
                                                     "neighbour_features_missing": pytest.approx(0.2)}
    assert neighbour_terms(fit, 3, 0.5, 3, 6.0) == {"neighbour_falls": 1.0, "neighbour_features_missing": 1.0}


def test_the_neighbour_weight_prices_the_neighbour_term_with_the_searchs_seed(normal_walking, monkeypatch):
    """evaluate_robust adds neighbour_weight x the sum of neighbour_terms, run with the given count,
    spread, duration and seed (tune() passes its --seed, so every candidate meets the same draws)."""
    import inspect
    from scbw_bringup import tune

    signature = inspect.signature(tune.evaluate)

    def evaluate(*args, **weights):         # evaluate() would refuse a keyword evaluate_robust did not take
        signature.bind(*args, **weights)
        return 100.0, {"fell": False, "fall_time_s": None}

    monkeypatch.setattr(tune, "evaluate", evaluate)
    calls = []

    def terms(p, n, sigma, seed, duration):
        calls.append((n, sigma, seed, duration, p.cerebrocerebellum.output_scale))
        return {"neighbour_falls": 0.25, "neighbour_features_missing": 0.5}

    monkeypatch.setattr(tune, "neighbour_terms", terms)
    assert tune.evaluate_robust(normal_walking, 1.0, 1.2, False)[0] == 100.0 and not calls    # off by default
    cost, s = tune.evaluate_robust(normal_walking, 1.0, 1.2, False, neighbour_weight=1000.0, neighbours=5,
                                   neighbour_sigma=0.03, neighbour_seed=104, neighbour_duration=7.0)
    assert cost == pytest.approx(100.0 + 1000.0 * 0.75) and s["neighbours"]["neighbour_falls"] == 0.25
    assert calls == [(5, 0.03, 104, 7.0, normal_walking.cerebrocerebellum.output_scale)]
    weights = {"neighbour_weight": 1000.0, "neighbours": 5, "neighbour_sigma": 0.03, "neighbour_duration": 7.0}
    assert tune._worker((normal_walking, {"cerebrocerebellum.output_scale": 3.25}, 1.0, 1.2, False, 0.0,
                         tune.generation_weights(weights, 7, 2, True)))[0] == pytest.approx(850.0)
    assert calls[-1] == (5, 0.03, [7, 3], 7.0, 3.25)          # around the candidate, with that generation's draws


def test_the_neighbours_are_one_set_per_search_or_new_each_generation_with_neighbour_redraw():
    """tune.generation_weights: the search's seed for every generation, or with --neighbour-redraw
    [seed, generation + 1]; those seeds give sweep.random_settings other draws, each the same when repeated."""
    from scbw_bringup.sweep import random_settings
    from scbw_bringup.tune import generation_weights

    w = {"neighbour_weight": 10.0, "rms_weight": 1.0}
    assert generation_weights(w, 104, 0) == generation_weights(w, 104, 5) == dict(w, neighbour_seed=104)
    assert [generation_weights(w, 104, g, True)["neighbour_seed"] for g in (0, 5)] == [[104, 1], [104, 6]]
    assert generation_weights({"rms_weight": 1.0}, 104, 5, True) == {"rms_weight": 1.0}     # the term off
    fit = load_scenario(STAGE_101_FIT)
    draws = {str(seed): random_settings(fit, 2, 0.02, seed) for seed in (104, [104, 1], [104, 6])}
    assert draws["[104, 1]"] == random_settings(fit, 2, 0.02, [104, 1])
    assert draws["104"] != draws["[104, 1]"] != draws["[104, 6]"] != draws["104"]
    assert random_settings(fit, 2, 0.02, [104, 0]) == draws["104"]       # why not [seed, generation]


def test_tune_refuses_neighbour_options_without_the_neighbour_weight(tmp_path):
    scenario = tmp_path / "tune_small.toml"
    scenario.write_text('name = "tune_small"\n[free]\n"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "t.json"), "--generations", "1", "--neighbours", "4",
                cwd=ROOT)
    assert r.returncode == 2 and "--neighbours" in r.stderr and "--neighbour-weight" in r.stderr
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "t.json"), "--generations", "1", "--neighbour-redraw",
                cwd=ROOT)
    assert r.returncode == 2 and "--neighbour-redraw" in r.stderr and "Traceback" not in r.stderr
    for flag, value in (("--neighbours", "0"), ("--neighbour-duration", "-1"), ("--neighbour-sigma", "0")):
        r = run_cli("tune", str(scenario), "--out", str(tmp_path / "t.json"), "--generations", "1",
                    "--neighbour-weight", "10", flag, value, cwd=ROOT)
        assert r.returncode == 2 and flag in r.stderr and "Traceback" not in r.stderr, (flag, r.stderr)
    tied = tmp_path / "tune_tied.toml"
    tied.write_text('name = "tune_tied"\n[free]\n"muscles.Theta_eq[*]" = [-0.3, 0.0]\n')
    r = run_cli("tune", str(tied), "--out", str(tmp_path / "t.json"), "--generations", "1", "--neighbour-weight", "10",
                cwd=ROOT)
    assert r.returncode == 2 and "muscles.Theta_eq[*]" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "t.json").exists()
    r = run_cli("tune", str(scenario), "--out", str(tmp_path / "t.json"), "--generations", "1", "--neighbour-weight",
                "10", "--neighbour-sigma", "1.5", cwd=ROOT)
    assert r.returncode == 2 and "--neighbour-sigma" in r.stderr and "Traceback" not in r.stderr
