"""`scbw report`: metrics checked against recordings with known answers, figures present,
bad files refused with a clear message."""
from __future__ import annotations

import dataclasses

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

from scbw_bringup.graph_io import open_channels
from scbw_bringup.reading import muscle_run, read_messages
from scbw_body.anthropometry import from_params
from scbw_bringup import foot_slip as fs
from scbw_bringup.report import (com_channel, events, knee_loading, knee_loading_metrics, load_run, normative_joint,
                                 report, strides)
from scbw_bringup.run import run_headless
from scbw_core.params import load_scenario
from scbw_core import messages as M
from scbw_core.recording import McapRecorder

DT = 0.0005
N = 30


def synthetic_recording(path: Path, params, period=1.0, stance=0.6, speed=1.3, seconds=8.0, joint_curves=None,
                        double_support=None):
    """A recording of a made-up gait: right heel strikes every `period` s, stance `stance` of the
    cycle, the left leg half a cycle later, hip moving forward at `speed`; joint angles follow
    the given clinical curves (deg over 0..100 % of the cycle) or sinusoids."""
    n = int(round(seconds / DT))
    t = np.arange(n) * DT
    q = np.zeros((n, 9))
    qd = np.zeros((n, 9))
    q[:, 0] = speed * t
    qd[:, 0] = speed
    q[:, 1] = 0.95
    grf_x, grf_y = np.zeros((n, 4)), np.zeros((n, 4))
    weight = 786.0
    pct_grid = np.linspace(0, 100, 51)
    for leg, shift in ((0, 0.0), (1, 0.5)):
        phase = ((t / period) - shift) % 1.0
        on = phase < stance
        grf_y[:, 2 * leg] = np.where(on, weight * (0.6 + 0.4 * np.sin(np.pi * phase / stance)), 0.0)
        grf_y[:, 2 * leg + 1] = np.where(on, 10.0, 0.0)
        grf_x[:, 2 * leg] = np.where(on, -0.1 * weight * np.cos(np.pi * phase / stance), 0.0)
        b = 3 + 3 * leg
        for j, joint in enumerate(("hip", "knee", "ankle")):
            if joint_curves is not None:
                clin = np.interp(phase * 100, pct_grid, joint_curves[joint])
            else:
                clin = 20 * np.sin(2 * np.pi * phase + j)
            rad = np.radians(clin)
            # clinical -> model (report.Run.clinical): hip = q_h - pitch, knee = -q_k, ankle = q_a
            q[:, b + j] = {0: rad, 1: -rad, 2: rad}[j]
    R_t = np.stack([(grf_y[:, 0] + grf_y[:, 1]) > 0, (grf_y[:, 2] + grf_y[:, 3]) > 0], axis=1).astype(float)
    rec = McapRecorder(path)
    open_channels(rec)
    rec.metadata("scbw", {"scenario": "synthetic", "description": "test", "source_files": [],
                          "params": params.as_dict()})
    act = np.zeros((n, 2, 9))
    act[:, 0, 0] = np.clip(np.sin(2 * np.pi * t / period), 0, None)
    for k0 in range(0, n, N):
        sl = slice(k0, min(k0 + N, n))
        last = k0 + N >= n
        rec.write("/scbw/body_state", M.body_state_bytes(k0, DT, q[sl], qd[sl], grf_x[sl], grf_y[sl], R_t[sl], last),
                  k0 * 500_000)
        rec.write("/scbw/muscle_state", M.muscle_state_bytes(k0, DT, act[sl], act[sl] * 100), k0 * 500_000)
        u_PG = np.zeros((sl.stop - sl.start, 2, 5))
        rec.write("/scbw/spinal_state", M.spinal_state_bytes(k0, DT, u_PG, np.zeros((len(u_PG), 2))), k0 * 500_000)
    rec.close()
    return path


def test_metrics_of_a_gait_with_known_answers(tmp_path, params):
    speed_class = "Free"
    curves = {j: normative_joint(j, speed_class)[3] for j in ("hip", "knee", "ankle")}
    path = synthetic_recording(tmp_path / "syn.mcap", params, period=1.1, stance=0.62, speed=1.25,
                               joint_curves=curves)
    m = report(path, tmp_path / "rep", speed=speed_class)
    assert m["stride_period_s"] == pytest.approx(1.1, abs=DT)
    assert m["cadence_steps_per_min"] == pytest.approx(120 / 1.1, rel=1e-3)
    assert m["speed_mps"] == pytest.approx(1.25, rel=1e-3)
    assert m["stride_length_m"] == pytest.approx(1.25 * 1.1, rel=1e-3)
    assert m["stance_fraction"] == pytest.approx(0.62, abs=0.002)
    assert m["double_support_fraction"] == pytest.approx(2 * (0.62 - 0.5), abs=0.003)
    for joint in ("hip", "knee", "ankle"):                      # the normative mean itself
        assert m["joints_vs_normative"][joint]["correlation"] == pytest.approx(1.0, abs=1e-3)
        assert m["joints_vs_normative"][joint]["rms_deg"] < 0.5
    hs = m["events"]["right"]["heel_strike_s"]
    assert np.allclose(np.diff(hs), 1.1, atol=DT)
    assert m["limit_cycle_rms_deg"] == pytest.approx(0.0, abs=0.05)
    assert m["convergence_time_s"] == pytest.approx(hs[0], abs=DT)
    assert m["grf_bw"]["vertical_first_peak"] > 0.95 and m["grf_bw"]["horizontal_braking_peak"] < -0.05
    # Section 3.1's features: the made-up stance brakes then propels (-0.1 BW cos) with one vertical hump;
    # the body moves at 1.25 m/s with its joints still in q-rates (qd has the hip's x only)
    feats = m["gait_features"]
    assert feats["strides"] == 5
    assert feats["fraction_of_strides_with"]["braking_then_propulsion"] == 1.0
    assert feats["fraction_of_strides_with"]["vgrf_two_peaks"] == 0.0
    assert feats["heel_strike_velocity_mps"] == pytest.approx([1.25, 0.0], abs=1e-9)
    # -cos over stance turns forwards at half of it and propels most at its end (smoothing lowers the last samples)
    assert feats["means"]["propulsion_onset_stance"] == pytest.approx(0.5, abs=0.01)
    assert 0.95 < feats["means"]["propulsion_peak_stance"] < 1.0
    onset, peak = m["grf_bw"]["normative_propulsion_onset_peak_stance"]       # the human stance: half, then late
    assert 0.45 < onset < 0.6 and 0.8 < peak < 0.95
    for f in ("stick_figure.png", "phase_planes.png", "joint_angles.png", "activations.png", "ground_reaction.png",
              "pulses.png", "knee_loading.png", "index.html", "metrics.json"):
        assert (tmp_path / "rep" / f).stat().st_size > 1000, f
    html = (tmp_path / "rep" / "index.html").read_text()
    assert all(f'src="{f}"' in html for f in m["figures"]) and "synthetic" in html
    assert "Section 3.1 gait features" in html and "braking_then_propulsion" in html
    assert "mean propulsion_onset_stance" in html
    # a recording without /scbw/initial_state has no history for the delay lines: no COM channel, said so
    assert m["com_channel"] is None and "com_channel.png" not in m["figures"] and "no /scbw/initial_state" in html
    assert "stick_figure_pulse.png" not in m["figures"]                  # no voluntary pulse in this run


def test_the_knee_loading_measures_follow_the_ground_reaction_and_the_foot(tmp_path, params):
    """A made-up stance on a straight, upright leg with the foot flat: the heel carries 0.6-1.0 BW and
    the toe 10 N, and the heel's horizontal force brakes at -0.1 BW cos. At the strike the reaction's
    line, from the centre of pressure along the force, passes the knee where the foot's geometry
    puts it; the heel's share is its force over the foot's."""
    zero = {j: np.zeros(51) for j in ("hip", "knee", "ankle")}
    path = synthetic_recording(tmp_path / "flat.mcap", params, joint_curves=zero)
    run = load_run(path)
    cyc = strides(events(run), 0)[-3:]
    loading = knee_loading(run, cyc)
    anth = from_params(params)
    foot, L_sh = anth.foot, anth.shank.length
    for a, _, _ in cyc:
        heel, toe, fx = run.grf_y[a, 0], run.grf_y[a, 1], run.grf_x[a, 0] + run.grf_x[a, 1]
        assert heel > 0.59 * run.weight and toe == 10.0 and fx < -0.09 * run.weight        # the strike (phase 0)
        x_cop = (heel * foot.heel[0] + toe * foot.toe[0]) / (heel + toe)          # from the ankle, under the knee
        z_cop = (heel * foot.heel[1] + toe * foot.toe[1]) / (heel + toe)
        expect = x_cop + fx / (heel + toe) * (L_sh - z_cop)
        assert loading["grf_ahead_of_knee_m"][a] == pytest.approx(expect, abs=1e-9)
        assert loading["heel_share"][a] == pytest.approx(heel / (heel + toe), abs=1e-12)
    m = knee_loading_metrics(run, loading, cyc)
    assert m["knee_flexion_at_strike_deg"] == pytest.approx(0.0, abs=1e-9)
    assert m["ankle_dorsiflexion_at_strike_deg"] == pytest.approx(0.0, abs=1e-9)
    assert 0.97 < m["heel_share_of_first_load"] < 0.99
    assert 0.01 < m["heel_rocker_miss"] < 0.03                   # the toe's 10 N of 0.6-1.0 BW, over 5 % of the stride
    assert np.all(np.isnan(loading["heel_share"][cyc[0][1] + 10:cyc[0][2] - 10]))      # swing: no load


@pytest.mark.parametrize("speed", [1.25, -0.4])
def test_foot_slip_counts_the_right_foot_while_eq_31_acts(params, speed):
    """A made-up body gliding upright at `speed`, so every contact point moves at `speed`. Per 1000-sample
    stride the right heel is loaded over 600 samples and stuck (an Eq. 30 force, 0.3 F_gy), the right toe
    loaded over the last 300 of them and sliding (Eq. 31's -mu_k F_gy sgn(v)) over the last 150; the left
    foot slides throughout. Only the right toe's 150 sliding samples count: |speed| x 150 dt per stride, in
    the direction it moves, for 150 dt; the stuck heel and the left foot count nothing."""
    from scbw_body.kinematics import PlanarKinematics

    kin = PlanarKinematics(from_params(params))
    mu_k = params.ground.mu_k
    n = 3000
    q, qd = np.zeros((n, 9)), np.zeros((n, 9))
    q[:, 0], q[:, 1], qd[:, 0] = speed * np.arange(n) * DT, 0.95, speed
    grf_x, grf_y = np.zeros((n, 4)), np.zeros((n, 4))
    strides_ = [(a, a + 600, a + 1000) for a in range(0, n, 1000)]
    kinetic = -mu_k * np.sign(speed)
    for a, o, _ in strides_:
        grf_y[a:o, 0], grf_x[a:o, 0] = 500.0, 0.3 * 500.0                       # right heel, stuck
        grf_y[a + 300:o, 1], grf_x[a + 300:o, 1] = 300.0, 0.1 * 300.0           # right toe, stuck ...
        grf_x[a + 450:o, 1] = kinetic * 300.0                                   # ... then sliding
    grf_y[:, 2:], grf_x[:, 2:] = 400.0, kinetic * 400.0                         # the left foot slides throughout
    assert fs.sliding(grf_x, grf_y, mu_k).sum(axis=0).tolist() == [0, 450, n, n]
    m = fs.foot_slip(kin, q, qd, grf_x, grf_y, mu_k, DT, strides_)
    moved, still = ("forward", "back") if speed > 0 else ("back", "forward")
    assert m[f"toe_{moved}_m_per_stride"] == pytest.approx(abs(speed) * 150 * DT, rel=1e-12)
    assert m[f"toe_{still}_m_per_stride"] == 0.0
    assert m["toe_sliding_s_per_stride"] == pytest.approx(150 * DT)
    assert m["toe_peak_back_speed_mps"] == pytest.approx(max(0.0, -speed), rel=1e-12)
    assert m["heel_back_m_per_stride"] == m["heel_forward_m_per_stride"] == m["heel_sliding_s_per_stride"] == 0.0
    assert fs.foot_slip(kin, q, qd, grf_x, grf_y, mu_k, DT, []) is None


def test_foot_slip_reads_the_ground_models_own_sliding_and_the_default_toe_slides_back(tmp_path):
    """On a real walk, stepped one step at a time: the samples whose recorded reaction is Eq. 31's are
    exactly those at which the ground model (scbw_body.ground.ground_reaction) holds the loaded point sliding.
    And the default's toe slides backwards at push-off, several centimetres per stride, four times its heel
    (docs/MODEL.md, Findings: "The stance toe slides back at push-off"), which the report shows."""
    from scbw_body.ground import IN_CONTACT, SLIDING
    from scbw_bringup.headless import Simulation

    p = load_scenario("normal_walking")
    sim = Simulation(p, keep_muscles=False)
    n = int(round(4.0 / p.simulation.dt))
    state = np.empty((n, 4), bool)
    for k in range(n):
        sim.step_window(1)
        g = sim.body.ground.state
        state[k] = (g[:, SLIDING] != 0) & (g[:, IN_CONTACT] != 0)
    a = sim.rec.arrays()
    sim.close()
    slides = fs.sliding(a["grf_x"], a["grf_y"], p.ground.mu_k)
    assert np.array_equal(slides, state & (a["grf_y"] > 0))
    assert slides[:, 1].sum() > 500 and slides[:, 0].sum() > 50           # both toes and heels slide at times
    path = tmp_path / "walk.mcap"
    run_headless(p, 8.0, progress=False, out=path)
    m = report(path, tmp_path / "rep")
    slip = m["foot_slip"]
    assert slip["toe_back_m_per_stride"] > 0.03 and slip["toe_peak_back_speed_mps"] > 0.3
    assert slip["toe_back_m_per_stride"] > 3 * slip["heel_back_m_per_stride"]    # 0.049 and 0.012 m over 8 s
    assert 0.0 < slip["toe_sliding_s_per_stride"] < 0.5 * m["stride_period_s"]
    assert "toe_back_m_per_stride" in (tmp_path / "rep" / "index.html").read_text()


def test_foot_slip_follows_a_change_of_the_friction_during_the_run(tmp_path):
    """A run that changed Eq. 31's mu_k at 2.5 s (`scbw run --change`): the report reads sliding with the old
    coefficient before the change and the new one after, so its samples are those where the recorded reaction
    is Eq. 31's with the coefficient then in force."""
    from scbw_bringup.report import mu_k_per_sample

    path = tmp_path / "friction.mcap"
    run_headless(load_scenario("normal_walking"), 5.0, progress=False, out=path, changes=[(2.5, {"ground.mu_k": 0.9})])
    run = load_run(path)
    mu = mu_k_per_sample(run)
    assert mu.shape == (len(run.q), 1) and mu[4999, 0] == 0.6 and mu[5000, 0] == 0.9 and mu[-1, 0] == 0.9
    slides = fs.sliding(run.grf_x, run.grf_y, mu)
    assert slides[:5000, 1].sum() > 100 and slides[5000:, 1].sum() > 100           # the toes slide before and after
    assert not fs.sliding(run.grf_x[5000:], run.grf_y[5000:], 0.6).any()            # no Eq. 31 force at the old mu_k
    from scbw_body.kinematics import PlanarKinematics

    kin = PlanarKinematics(from_params(run.params))
    cyc = [c for c in strides(events(run), 0) if c[0] >= 5000]               # strides after the change
    assert len(cyc) >= 2
    reported = report(path, tmp_path / "rep")["foot_slip"]["toe_back_m_per_stride"]
    after = fs.foot_slip(kin, run.q, run.qd, run.grf_x, run.grf_y, mu, run.dt, cyc)["toe_back_m_per_stride"]
    assert reported > 0.02 and after > 0.02
    assert fs.foot_slip(kin, run.q, run.qd, run.grf_x, run.grf_y, 0.6, run.dt, cyc)["toe_back_m_per_stride"] == 0.0


def test_the_com_channel_is_recomputed_from_a_recording_to_the_bit(tmp_path):
    """`scbw report` replays the model's own supraspinal system on the recorded body states: its
    u_desc is the recorded /scbw/u_desc exactly, and its measures show the default's COM channel as
    docs/MODEL.md (Findings: the knee in its lock) describes it."""
    path = tmp_path / "walk.mcap"
    run_headless(load_scenario("normal_walking"), 4.0, progress=False, out=path)
    cb = com_channel(load_run(path))
    messages, _, _ = read_messages(path)
    recorded = muscle_run(messages, "/scbw/u_desc")
    assert cb["u_desc"].shape == recorded.shape == (8000, 2, 9) and np.array_equal(cb["u_desc"], recorded)
    m = report(path, tmp_path / "rep")
    assert "com_channel.png" in m["figures"] and (tmp_path / "rep" / "com_channel.png").stat().st_size > 1000
    c = m["com_channel"]
    # over stance Eq. 22's rate term is 5 to 50 times its position term, and W_C turns it into VA's drive
    # (excited on average) and TA's (inhibited) in stance
    assert c["rate_over_position"] > 5.0
    assert c["stance_u_d_VA_mean"] > 0.0 > c["stance_u_d_TA_mean"]
    assert "rate_over_position" in (tmp_path / "rep" / "index.html").read_text()


def test_the_com_channel_follows_a_change_during_the_run(tmp_path):
    """A run that changed the cerebellar channel's scale (C19) at 1.2345 s, inside a window: the report
    recomputes u_desc with the old value up to then and the new one after, to the bit."""
    path = tmp_path / "changed.mcap"
    run_headless(load_scenario("normal_walking"), 2.5, progress=False, out=path,
                 changes=[(1.2345, {"cerebrocerebellum.output_scale": 4.0})])
    run = load_run(path)
    assert run.changes == [(2469, {"cerebrocerebellum.output_scale": 4.0})]
    cb = com_channel(run)
    recorded = muscle_run(read_messages(path)[0], "/scbw/u_desc")
    assert np.array_equal(cb["u_desc"], recorded)
    unchanged = com_channel(dataclasses.replace(run, changes=[]))
    assert np.array_equal(unchanged["u_desc"][:2469], recorded[:2469])
    assert not np.array_equal(unchanged["u_desc"][2469:], recorded[2469:])


def test_shifted_joint_curves_lower_the_correlation_and_compare_measures_the_difference(tmp_path, params):
    curves = {j: normative_joint(j, "Free")[3] for j in ("hip", "knee", "ankle")}
    shifted = {j: np.roll(c, 10) + 5.0 for j, c in curves.items()}
    a = synthetic_recording(tmp_path / "a.mcap", params, joint_curves=curves)
    b = synthetic_recording(tmp_path / "b.mcap", params, joint_curves=shifted)
    m = report(b, tmp_path / "rep", other_path=a, speed="Free")
    for joint in ("hip", "knee", "ankle"):
        expect = float(np.sqrt(np.mean((shifted[joint] - curves[joint]) ** 2)))
        assert m["compare"]["mean_cycle_rms_deg"][joint] == pytest.approx(expect, rel=0.05)
        assert m["joints_vs_normative"][joint]["correlation"] < 0.95


def run_report(*args):
    return subprocess.run([sys.executable, "-m", "scbw_bringup.cli", "report", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_bad_files_get_clear_messages(tmp_path, params):
    not_mcap = tmp_path / "x.mcap"
    not_mcap.write_text("hello")
    p = run_report(not_mcap)
    assert p.returncode == 2 and "not an MCAP file" in p.stderr and "Traceback" not in p.stderr
    p = run_report(tmp_path / "missing.mcap")
    assert p.returncode == 2 and "no such file" in p.stderr
    empty = McapRecorder(tmp_path / "empty.mcap")
    open_channels(empty)
    empty.close()
    p = run_report(tmp_path / "empty.mcap")
    assert p.returncode == 2 and "/scbw/body_state" in p.stderr and "Traceback" not in p.stderr


def test_a_truncated_recording_still_reports_what_it_holds(tmp_path, params):
    path = synthetic_recording(tmp_path / "full.mcap", params, seconds=8.0)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    p = run_report(cut, "--out", tmp_path / "rep")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["truncated"] is True and "cut short or damaged" in p.stderr
    m = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert 2.0 < m["duration_s"] < 8.0
    # replay finds the channels' types in the records the cut file holds (it has no summary)
    from scbw_bringup.reading import channel_types
    assert channel_types(cut)["/scbw/body_state"] == channel_types(path)["/scbw/body_state"]
    assert channel_types(cut)["/scbw/body_state"][0] == "scbw_msgs/msg/BodyState"


def test_a_damaged_recording_reports_what_it_holds_before_the_damage(tmp_path, params):
    path = synthetic_recording(tmp_path / "full.mcap", params, seconds=8.0)
    from mcap.reader import make_reader
    with open(path, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert len(chunks) >= 4
    data = bytearray(path.read_bytes())
    k = chunks[len(chunks) // 2].chunk_start_offset + chunks[len(chunks) // 2].chunk_length // 2
    data[k:k + 400] = bytes(400)                      # a chunk in the middle that no longer decompresses
    bad = tmp_path / "damaged.mcap"
    bad.write_bytes(bytes(data))
    p = run_report(bad, "--out", tmp_path / "rep")
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    assert json.loads(p.stdout)["truncated"] is True and "cut short or damaged" in p.stderr
    assert 2.0 < json.loads((tmp_path / "rep" / "metrics.json").read_text())["duration_s"] < 8.0


def test_a_directory_or_an_output_that_is_a_file_is_refused_and_nothing_is_written(tmp_path, params):
    p = run_report(tmp_path)
    assert p.returncode == 2 and "is a directory, expected an MCAP file" in p.stderr and "Traceback" not in p.stderr
    path = synthetic_recording(tmp_path / "run.mcap", params, seconds=3.0)
    taken = tmp_path / "taken.json"
    taken.write_text("{}")
    p = run_report(path, "--out", taken)
    assert p.returncode == 2 and "exists and is not a directory" in p.stderr and "Traceback" not in p.stderr
    assert taken.read_text() == "{}"
    p = run_report(tmp_path / "missing.mcap", "--out", tmp_path / "never")
    assert p.returncode == 2 and not (tmp_path / "never").exists()


def test_the_knee_torque_budget_reads_the_muscles_spring_and_the_strut():
    """knee_loading.knee_torque_budget against an independent reading of Eqs. 7-11 at rest (joint rates 0):
    a muscle m stretched past its rest length pulls K_p,m (-dl_m), and past its activation threshold
    K_A,m (dl_act,m - dl_m) more, so at the knee it adds A_km times that to the torque and A_km^2 (K_p,m +
    K_A,m) to the stiffness. The load's stiffness is |F| times the rate at which the knee leaves the
    hip-ankle line as it flexes, here measured on the body's geometry."""
    from scbw_body.kinematics import PlanarKinematics, q_from_leg_angles
    from scbw_body.muscles import MuscleModel
    from scbw_bringup import knee_loading as kl

    params = load_scenario("normal_walking")
    mm, anth = MuscleModel(params), from_params(params)
    act = np.full(9, 0.05)
    act[3], act[6], act[7] = 0.8, 0.6, 0.1                        # VA, RF, BFL
    K_A, _, dl_act = mm.activation_terms(act[None])
    n, stride = 100, (0, 60, 100)
    delta = kl.KNEE_DELTA_RAD
    for knee in (-0.05, -0.2, -0.35):
        theta = np.array([[0.1, knee, 0.2], [0.0, 0.0, 0.0]])      # [ankle, knee, hip] right, left
        q = np.tile(q_from_leg_angles(0.0, 0.9, 0.05, theta), (n, 1))
        acts = np.tile(np.stack([act, np.zeros(9)]), (n, 1, 1))
        grf_x, grf_y = np.zeros((n, 4)), np.zeros((n, 4))
        grf_x[:, 0], grf_y[:, 0], grf_y[:, 1] = -100.0, 600.0, 200.0
        b = kl.knee_torque_budget(mm, anth, q, acts, grf_x, grf_y, [stride])
        dl = mm.A_T.T @ (theta[0] - mm.Theta_eq)                    # Eq. 11: l - l_eq of each muscle
        stretch = dl_act[0] - dl
        A_k = mm.A_T[1]
        assert np.all(np.abs(dl) > np.abs(A_k) * delta) and np.all(np.abs(stretch) > np.abs(A_k) * delta)  # no kink
        F = mm.K_p * np.maximum(-dl, 0.0) + K_A[0] * np.maximum(stretch, 0.0)
        K = A_k ** 2 * (mm.K_p * (dl < 0) + K_A[0] * (stretch > 0))
        loading = slice(0, int(kl.LOADING_FRACTION * 100))
        assert np.allclose(b["muscle_torque_Nm"][loading], A_k @ F, rtol=1e-9)
        assert np.allclose(b["muscle_stiffness_Nm_per_rad"][loading], K.sum(), rtol=1e-6)
        assert np.all(np.isnan(b["muscle_torque_Nm"][loading.stop:]))          # outside loading response
        assert b["muscle_torque_Nm"][0] > 0.0                        # VA and RF driven: the knee is extended
    kin, eps = PlanarKinematics(anth), 1e-4

    def off_line(flexion):      # the right knee's distance from the line from its ankle to the hip
        pts = kin.joint_positions(q_from_leg_angles(0.0, 0.9, 0.0, [[0.0, -flexion, 0.1], [0.0, 0.0, 0.0]]))
        hip, knee_p, ankle = (np.array(pts[i]) for i in (1, 2, 3))
        u, v = (hip - ankle) / np.linalg.norm(hip - ankle), knee_p - ankle
        return abs(u[0] * v[1] - u[1] * v[0])

    assert off_line(0.0) < 1e-12                                     # straight: the knee is on the line
    lever = off_line(eps) / eps                                      # m per rad of flexion, near straight
    assert b["load_stiffness_Nm_per_rad"][0] == pytest.approx(np.hypot(100.0, 800.0) * lever, rel=1e-4)


def test_replay_leaves_out_a_topic_recorded_with_another_definition_of_its_type(tmp_path, monkeypatch, capsys):
    """Bytes of an older scbw_msgs definition would be sent under today's type and decoded wrongly:
    replay leaves such a topic out and says so (a comment edited since does not count)."""
    import scbw_core.recording as R
    from scbw_bringup.reading import RecordingError
    from scbw_bringup.replay import replay
    now = R.msg_definition("scbw_msgs/msg/VoluntaryPulse")
    assert "uint8 onset_mode" in now
    for text, left_out in ((now.replace("uint8 onset_mode\n", ""), True),
                           (now.replace("# free text, echoed in the status", "# a comment since edited"), False)):
        path = tmp_path / f"pulse-{left_out}.mcap"
        with monkeypatch.context() as m:
            m.setattr(R, "msg_definition", lambda t, text=text: text)
            rec = McapRecorder(path)
            rec.channel("/scbw/voluntary_pulse", "scbw_msgs/msg/VoluntaryPulse")
        rec.write("/scbw/voluntary_pulse", bytes(64), 1000)
        rec.close()
        if left_out:
            with pytest.raises(RecordingError, match="no messages left to replay"):
                replay(path, rate=100.0, progress=False)
            assert "recorded with another definition of scbw_msgs/msg/VoluntaryPulse" in capsys.readouterr().err
        else:
            from scbw_bringup.reading import channel_types
            from scbw_bringup.replay import _fields
            assert _fields(channel_types(path)["/scbw/voluntary_pulse"][1]) == _fields(now)


def test_a_run_with_a_voluntary_pulse_gets_the_stick_figure_around_it(tmp_path):
    """The paper's Fig. 5a: the body around a kick or step over, here the step-over preset over
    scenarios/step_over.toml's box (drawn where the figure shows it)."""
    from scbw_bringup.report import report
    path = tmp_path / "step.mcap"
    s = run_headless(load_scenario("step_over"), 11.5, progress=False, out=path, pulses=[(10.0, "step_over")])
    assert not s["fell"]
    m = report(path, tmp_path / "rep")
    assert "stick_figure_pulse.png" in m["figures"]
    assert (tmp_path / "rep" / "stick_figure_pulse.png").stat().st_size > 10000


def test_figures_name_fig_7_for_bent_walking(normal_walking):
    """The figures mirror Fig. 4's panels for normal walking and Fig. 7's for forward bent walking (a
    trunk reference leaning forward at the run's end, App. C.2, from the scenario or a change)."""
    from types import SimpleNamespace
    from scbw_bringup.report import _paper_fig
    from scbw_core.params import load_scenario

    run = lambda params, changes=(): SimpleNamespace(params=params, changes=list(changes))
    assert _paper_fig(run(normal_walking), "4a", "7a") == "Fig. 4a"
    assert _paper_fig(run(load_scenario("bent_walking")), "4a", "7a") == "Fig. 7a"
    bend = {"vestibulospinal.theta_tr_ref": 0.7}                          # `scbw run --change 8 ...` at step 16000
    assert _paper_fig(run(normal_walking, [(16000, bend)]), "4a", "7a") == "Fig. 7a"
    back = [(20000, {"vestibulospinal.theta_tr_ref": 0.0}), (16000, bend)]  # the last in time counts
    assert _paper_fig(run(normal_walking, back), "4a", "7a") == "Fig. 4a"
