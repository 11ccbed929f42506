"""The gait of normal walking has the features of the paper's Section 3.1, on a fresh run.

The acceptance numbers are asserted as the walking issue states them. The fitted gait walks
30 s at 1.24 m/s, at dt and dt/2, with all five features (docs/MODEL.md, Findings: the default
walk)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_bringup import convergence, gait, gait_features as gf
from scbw_bringup.headless import Simulation
from scbw_bringup.run import summary_of
from scbw_body.kinematics import leg_angles

SECONDS = 15.0


@pytest.fixture(scope="module")
def walk(normal_walking):
    sim = Simulation(normal_walking)
    sim.run(SECONDS)
    a = sim.rec.arrays()
    summary = summary_of(sim)
    weight = sim.body.anth.total_mass * normal_walking.simulation.gravity
    sim.close()
    dt = normal_walking.simulation.dt
    features = gf.run_features(leg_angles(a["q"]), a["grf_x"], a["grf_y"], weight, dt, last=3)
    return dict(summary=summary, features=features)


def test_it_walks_without_falling(walk):
    s = walk["summary"]
    assert not s["fell"], s
    assert s["strikes_alternate"]
    assert len(walk["features"]) == 3


def test_peaks_counts_prominent_maxima_only():
    x = np.linspace(0.0, 1.0, 201)
    two = np.exp(-((x - 0.25) / 0.08) ** 2) + 0.9 * np.exp(-((x - 0.75) / 0.08) ** 2)
    assert gf.peaks(two, 0.05) == [50, 150]
    assert gf.prominence(two, 50) == pytest.approx(two[50] - two[0]) and gf.prominence(two, 150) == pytest.approx(
        two[150] - two[100:150].min())              # above the higher of the lows on either side
    ripple = two + 0.01 * np.sin(2 * np.pi * 40 * x)             # ripple below the prominence
    assert len(gf.peaks(ripple, 0.05)) == 2
    assert gf.peaks(np.exp(-((x - 0.5) / 0.2) ** 2), 0.05) == [100]


def test_summary_speed_and_trunk_lean_are_the_last_ten_seconds():
    """mean_speed_mps and trunk_pitch_deg read the last 10 s: a body that walks 1.0 m/s leaning
    0.1 rad and then 1.5 m/s leaning 0.3 rad (made-up samples, 20 s at 10 ms)."""
    dt, n = 0.01, 2000
    late = np.arange(n) >= n - 1001                       # the window: the last 1000 steps and the sample before
    v = np.where(late, 1.5, 1.0)
    q = np.zeros((n, 9))
    q[:, 0] = np.concatenate([[0.0], np.cumsum(v[1:] * dt)])
    q[:, 2] = np.where(late, 0.3, 0.1)
    none = np.zeros((n, 2))
    s = gait.summarise(dt, q, leg_angles(q), none, none, False, None)
    assert s["mean_speed_mps"] == pytest.approx(1.5)
    assert s["trunk_pitch_deg"] == pytest.approx(np.degrees(0.3))
    assert s["distance_m"] == pytest.approx(998 * 0.01 * 1.0 + 1001 * 0.01 * 1.5)    # the steps into samples 1..n-1


def test_hip_over_stance_ankle_is_the_stance_legs_lean(params):
    """A straight right leg standing alone, its thigh and shank pitched 0.1 rad (upper end ahead): the
    hip lies (L_th + L_sh) sin 0.1 ahead of its ankle; the swinging left leg does not count."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics, q_from_leg_angles

    kin = PlanarKinematics(from_params(params))
    q = np.array([q_from_leg_angles(0.0, 0.9, 0.0, [[0.0, 0.0, -0.1], [0.3, -0.8, 0.5]])] * 10)
    alone = np.tile([1.0, 0.0], (10, 1))
    assert gait.hip_over_stance_ankle(kin, q, alone) == pytest.approx((kin.L_th + kin.L_sh) * np.sin(0.1))
    assert gait.hip_over_stance_ankle(kin, q, np.ones((10, 2))) is None          # double support only
    assert gait.hip_over_stance_ankle(kin, q, alone, legs=(1,)) is None          # the left leg never stands alone


def test_a_heel_strike_is_the_first_heel_contact_after_a_swing():
    """gait.foot_strikes (choice C24) on made-up contact signals, 1-ms samples: strikes at the heel's
    landings after swings only. A heel that lifts for 0.15 s in stance while the toe carries the
    foot and lands again is not a strike (stage 70's best does that every other stride; read as a strike
    it gave a 0.52-s stride measured from mid-stance); a swing foot that scuffs the ground 0.09 s after
    toe-off and lands 0.09 s later strikes when it lands, not at the scuff; the foot's first landing
    after less than a swing at the start (the leading leg, App. C.1) is not a strike."""
    dt = 0.001
    heel, foot = np.zeros(4000, bool), np.zeros(4000, bool)
    heel[50:600] = foot[50:700] = True                              # the first landing: 0.05 s in
    heel[1100:1300] = heel[1450:1700] = foot[1100:1800] = True      # a stance whose heel lifts 0.15 s
    foot[1890:1892] = heel[1890:1892] = True                        # a scuff 0.09 s after toe-off
    heel[1982:2500] = foot[1982:2600] = True                        # landing 0.09 s after the scuff
    heel[3000:3500] = foot[3000:3600] = True
    strikes = gait.foot_strikes(heel, foot, dt)
    assert strikes.tolist() == [1100, 1982, 3000]
    assert gait.foot_strikes(heel, heel, dt).tolist() == [1100, 1450, 1890, 3000]   # the heel alone: the old reading
    offs = gait.foot_offs(foot, dt)
    assert offs.tolist() == [700, 2600, 3600]
    assert gait.complete_strides(strikes, offs) == [(1982, 2600, 3000)]


def test_vertical_ground_reaction_has_two_peaks_per_stance(walk):
    for f in walk["features"]:
        p = f["vgrf_peaks"]
        assert len(p) == gf.VGRF_PEAKS, (len(p), np.round(f["vgrf_peak_values_bw"], 2))
        assert p[0] < 0.5 * f["stance_samples"] < p[1]              # loading peak, then push-off peak
        assert gf.feature_checks(f)["vgrf_two_peaks"]


def test_horizontal_ground_reaction_brakes_then_propels(walk):
    for f in walk["features"]:
        assert f["braking_bw"] < -gf.HORIZONTAL_MIN, f["braking_bw"]       # the ground pushes back
        assert f["propulsion_bw"] > gf.HORIZONTAL_MIN, f["propulsion_bw"]  # then forward
        assert gf.feature_checks(f)["braking_then_propulsion"]


def test_ankle_push_off_valley(walk):
    for f in walk["features"]:
        # the deepest plantarflexion comes around toe-off, well below the stance average
        assert f["push_off_from_toe_off"] < gf.PUSH_OFF_TIMING, f["push_off_from_toe_off"]
        assert f["push_off_depth_rad"] > gf.PUSH_OFF_DEPTH, np.degrees(f["push_off_depth_rad"])
        assert gf.feature_checks(f)["push_off_valley"] and gf.feature_misses(f)["push_off_valley"] == 0.0


def test_knee_bends_a_little_in_early_stance(walk):
    for f in walk["features"]:
        e = f["early_knee_flexion_rad"]
        assert gf.EARLY_KNEE_MIN < e < gf.EARLY_KNEE_MAX, np.degrees(e)
        assert gf.feature_checks(f)["early_stance_knee"]


def test_knee_flexes_much_in_swing(walk):
    for f in walk["features"]:
        assert f["swing_knee_flexion_rad"] > gf.SWING_KNEE_MIN, np.degrees(f["swing_knee_flexion_rad"])
        assert gf.feature_checks(f)["swing_knee"]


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
    """Numerical soundness, the step's own error (choice C17): from 16 states over one cycle of the
    settled walk, copies run 0.1 s at dt, dt/2 and dt/4 move the hip apart by less than 0.5 mm
    (RMS, dt against dt/2), and halving the step shrinks that by 40 % or more (observed order
    above 0.75; first order is 1). `scripts/scbw convergence SCENARIO --local` prints the same."""
    r = convergence.local_step_error(normal_walking)
    assert len(r["starts_s"]) == convergence.POINTS and r["fall_s"] is None
    assert r["starts_s"][0] == pytest.approx(convergence.SETTLE_S)
    assert convergence.local_converges(r), (r["rms_m"], r["observed_order"])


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


def test_feature_checks_and_misses_on_a_made_up_stride():
    """One stride of 1 s at 2 kHz: stance to 0.6 s; the vertical force has its two humps, the
    horizontal one brakes by 0.1 BW then propels by 0.1 BW, the ankle's deepest plantarflexion
    (-0.4 rad) is at toe-off, the knee flexes 0.1 rad early in stance and 1.0 rad in swing."""
    dt, n, off = 0.0005, 2000, 1200
    t = np.arange(n + 1) * dt
    s = np.clip(t / (off * dt), 0.0, 1.0)
    Fy = np.where(t < off * dt, 1.1 * np.exp(-((s - 0.25) / 0.2) ** 2) + 1.0 * np.exp(-((s - 0.75) / 0.2) ** 2), 0.0)
    Fx = np.where(t < off * dt, -0.1 * np.sin(2 * np.pi * s), 0.0)
    ankle = -0.4 * np.exp(-((t - off * dt) / 0.05) ** 2)
    knee = np.where(t < off * dt, -0.1 * np.sin(np.pi * np.clip(t / 0.3, 0, 1)),
                    -1.0 * np.sin(np.pi * (t - off * dt) / ((n - off) * dt)))
    f = gf.stride_features(Fy, Fx, ankle, knee, dt, (0, off, n))
    assert gf.feature_checks(f) == {k: True for k in gf.FEATURES}, f
    assert gf.feature_misses(f) == {k: 0.0 for k in gf.FEATURES}
    # -sin over stance: trough at a quarter of stance, turns forwards at half, propels most at three quarters
    assert f["propulsion_onset_stance"] == pytest.approx(0.5, abs=0.01)
    assert f["propulsion_peak_stance"] == pytest.approx(0.75, abs=0.01)
    assert gf.propulsion_timing(-np.abs(Fx[:off]) - 0.01) == (1.0, pytest.approx(0.0))   # never turns forwards
    m = gf.feature_misses(gf.stride_features(Fy, -Fx, ankle, 0.0 * knee, dt, (0, off, n)))
    # reversed horizontal force, straight knee: each misses by its shortfall
    early, late = (-Fx[: int(0.35 * off)]).mean(), (-Fx[int(0.65 * off):off]).mean()
    assert m["braking_then_propulsion"] == pytest.approx(early + gf.HORIZONTAL_MIN + gf.HORIZONTAL_MIN - late)
    assert m["early_stance_knee"] == pytest.approx(gf.EARLY_KNEE_MIN)        # a straight knee
    assert m["swing_knee"] == pytest.approx(gf.SWING_KNEE_MIN)
    assert m["push_off_valley"] == 0.0 and m["vgrf_two_peaks"] == 0.0
    # the valley at toe-off has no excess; a foot dropping deeper at 0.9 s (late swing) has the difference
    assert f["push_off_excess_rad"] == 0.0
    dropping = ankle - 0.5 * np.exp(-((t - 0.9) / 0.02) ** 2)
    d = gf.stride_features(Fy, Fx, dropping, knee, dt, (0, off, n))
    assert not gf.feature_checks(d)["push_off_valley"] and d["push_off_from_toe_off"] == pytest.approx(0.3, abs=0.01)
    assert d["push_off_excess_rad"] == pytest.approx(0.5 - 0.4, abs=1e-3)
    # a knee that lands flexed 0.3 rad, still extending from swing, and is straight 20 ms later has no
    # early-stance bending, however flexed at the strike; one that then bends 0.1 rad has 0.1 rad
    landing = np.where(t < 0.02, -0.3 * (1.0 - t / 0.02), 0.0)
    assert gf.stride_features(Fy, Fx, ankle, landing, dt, (0, off, n))["early_knee_flexion_rad"] == 0.0
    bending = landing - 0.1 * np.sin(np.pi * np.clip((t - 0.05) / 0.2, 0, 1))
    assert gf.stride_features(Fy, Fx, ankle, bending, dt, (0, off, n))["early_knee_flexion_rad"] == pytest.approx(0.1, abs=1e-4)
    # a touch-and-go of two samples (a tuning candidate that stumbles) still gives finite misses
    brief = gf.stride_features(Fy, Fx, ankle, knee, dt, (100, 102, n))
    assert Fx[100] != 0.0 and knee[100] != 0.0
    assert brief["braking_bw"] == pytest.approx(Fx[100]) and brief["early_knee_flexion_rad"] == 0.0   # one sample
    assert all(np.isfinite(v) for v in gf.feature_misses(brief).values())


def test_early_knee_bending_counts_only_flexion_after_contact():
    """gait_features.early_knee_bending on made-up knees (rad, flexion negative): a knee that lands
    flexed and extends has not bent, however flexed it landed; one that extends, then flexes, has
    bent from its most extended angle; one pressed past straight into its lock that eases back
    towards straight has not bent (the fits' stance knee, docs/MODEL.md, Findings), and one that
    flexes from the lock has bent from straight."""
    deg = np.radians
    ramp = lambda *pts: np.concatenate([np.linspace(a, b, 50) for a, b in zip(pts[:-1], pts[1:])])
    assert gf.early_knee_bending(deg(ramp(-16.0, -1.0))) == 0.0                      # still extending from swing
    assert gf.early_knee_bending(deg(ramp(-5.0, -2.0, -15.0))) == pytest.approx(deg(13.0))
    assert gf.early_knee_bending(deg(ramp(2.0, 6.0, 1.0))) == 0.0                    # in the lock, easing back
    assert gf.early_knee_bending(deg(ramp(2.0, 6.0, -10.0))) == pytest.approx(deg(10.0))   # from the lock into flexion
    assert gf.early_knee_bending(np.zeros(0)) == 0.0
    assert gf.feature_checks(
        {"vgrf_peaks": [], "stance_samples": 1, "braking_bw": 0.0, "propulsion_bw": 0.0, "push_off_from_toe_off": 1.0,
         "push_off_depth_rad": 0.0, "early_knee_flexion_rad": deg(10.0), "swing_knee_flexion_rad": 0.0}
    )["early_stance_knee"]


def test_swing_knee_extension_rate_is_the_fastest_extension_after_the_swing_peak():
    """gait_features.stride_features' swing_knee_extension_rate on a made-up stride of 1000 samples (stance 600):
    the swing knee flexes to 60 deg at 80 %, extends to 5 deg by 90 % (5.5 deg per % of the stride, the
    fastest) and to 0 by 100 %; in rad per stride that is 5.5 deg x 100. The flexion before the swing peak
    does not count, however fast."""
    deg = np.radians
    n, off = 1000, 600
    knee = np.zeros(n + 1)
    knee[off:800] = np.linspace(0.0, deg(-60.0), 200)           # fast flexion (0.3 deg per sample): not counted
    knee[800:900] = np.linspace(deg(-60.0), deg(-5.0), 100, endpoint=False)
    knee[900:n + 1] = np.linspace(deg(-5.0), 0.0, n + 1 - 900)
    zeros = np.zeros(n + 1)
    f = gf.stride_features(zeros + 1.0, zeros, zeros, knee, 0.001, (0, off, n))
    assert f["swing_knee_extension_rate"] == pytest.approx(deg(55.0 / 100) * n, rel=1e-9)
    assert f["swing_knee_flexion_rad"] == pytest.approx(deg(60.0))


def test_knee_lowest_after_peak_says_how_far_a_locked_knee_is_from_flexing():
    """gait_features.knee_lowest_after_peak: the most flexed angle after the most extended one;
    for a knee in its lock that eases back it is the (positive) angle it eases back to, where
    early_knee_bending is 0 whether it eases back to +4 or +1 deg."""
    deg = np.radians
    ramp = lambda *pts: np.concatenate([np.linspace(a, b, 50) for a, b in zip(pts[:-1], pts[1:])])
    assert gf.knee_lowest_after_peak(deg(ramp(2.0, 6.0, 1.0))) == pytest.approx(deg(1.0))
    assert gf.knee_lowest_after_peak(deg(ramp(2.0, 6.0, 4.0))) == pytest.approx(deg(4.0))
    assert gf.knee_lowest_after_peak(deg(ramp(-16.0, 3.0, -8.0))) == pytest.approx(deg(-8.0))   # the landing flexion is before the peak
    assert gf.knee_lowest_after_peak(np.zeros(0)) == gf.KNEE_STRAIGHT


@pytest.mark.parametrize("local", [False, True], ids=["from the start", "local"])
def test_scbw_convergence_prints_and_writes_the_hip_differences(tmp_path, local, normal_walking):
    """`scbw convergence` (for any scenario; with --local the integration test's numbers): one line
    per halving, and the same differences in its JSON, each a real, small number of metres."""
    import json

    from conftest import run_cli

    out = tmp_path / "c.json"
    mode = ["--local", "--points", "4", "--horizon", "0.05"] if local else ["--duration", "0.5"]
    proc = run_cli("convergence", "normal_walking", *mode, "--halvings", "2", "--json", str(out), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "dt vs dt/2" in proc.stdout and "dt/2 vs dt/4" in proc.stdout
    r = json.loads(out.read_text())
    assert r["dt_s"] == pytest.approx([5e-4, 2.5e-4, 1.25e-4])
    assert len(r["max_m"]) == 2 and all(0.0 < m < 0.01 for m in r["max_m"]), r["max_m"]
    if local:
        assert "observed order" in proc.stdout and "tests/test_gait.py" not in proc.stdout   # not the test's settings
        period = 1.0 / normal_walking.pattern_generator.f_PG          # 4 states over one cycle, on steps of dt
        assert np.diff(r["starts_s"]) == pytest.approx([period / 4] * 3, abs=normal_walking.simulation.dt)
        assert len(r["observed_order"]) == 1 and 0.5 < r["observed_order"][0] < 2.0
        assert r["fall_s"] is None
    else:
        assert r["times_s"] == pytest.approx([0.125, 0.25, 0.375, 0.499])
        assert r["fall_s"] == [None, None, None]
