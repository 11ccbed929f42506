"""Voluntary pulses as the spinal node takes them from /scbw/voluntary_pulse (Eqs. 27-28, C23):
the onset modes, the refusal of a past onset, and the checks of `scbw pulse`'s command line."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from scbw_core.params import load_scenario
from scbw_spinal.pulse_message import (MUSCLE_FIELDS, ONSET_AT_TIME, ONSET_NEXT_SWING_LEFT, ONSET_NEXT_SWING_RIGHT,
                                       from_message)
from scbw_spinal.spinal_cord import SpinalCord
from scbw_spinal.voluntary import PulseError


def message(onset_mode=ONSET_AT_TIME, onset=-1.0, duration=0.15, amplitude=1.2):
    """The fields of a scbw_msgs/VoluntaryPulse on the right leg (no ROS needed)."""
    zero = SimpleNamespace(**{m: 0.0 for m in MUSCLE_FIELDS})
    right = SimpleNamespace(**{m: w for m, w in zip(MUSCLE_FIELDS, [0.2, 0, 0, 0, 0.2, 0, 0, 0, 0])})
    joints = SimpleNamespace(ankle=0.0, knee=0.0, hip=0.0)
    return SimpleNamespace(onset_mode=onset_mode, onset=onset, duration=duration, amplitude=amplitude,
                           right_active=True, right_weights=right, left_active=False, left_weights=zero,
                           right_threshold_override=False, right_threshold=joints,
                           left_threshold_override=False, left_threshold=joints)


@pytest.fixture(scope="module")
def cord():
    return SpinalCord(load_scenario("normal_walking"), np.zeros((2, 3)))


def test_onset_modes(cord):
    now = 7.25                                   # the spinal cord's next window, s
    assert from_message(message(onset=-1.0), now, cord).onset == now
    assert from_message(message(onset=9.0), now, cord).onset == 9.0
    for mode, leg in ((ONSET_NEXT_SWING_RIGHT, 0), (ONSET_NEXT_SWING_LEFT, 1)):
        p = from_message(message(onset_mode=mode, onset=123.0), now, cord)       # onset is not read
        assert p.onset == cord.pg.next_onset_time(2, leg, now)
        assert now <= p.onset < now + 1.0 / cord.pg.f_PG
        u3 = cord.pg.pulses([p.onset - 1e-6, p.onset + 1e-6])[:, leg, 2]
        assert u3[0] == 0 and u3[1] > 0
    right = from_message(message(onset_mode=ONSET_NEXT_SWING_RIGHT), now, cord).onset
    left = from_message(message(onset_mode=ONSET_NEXT_SWING_LEFT), now, cord).onset
    assert abs(abs(right - left) - 0.5 / cord.pg.f_PG) < 1e-9                 # the legs half a cycle apart


@pytest.mark.parametrize("msg, fragment", [
    (message(onset=7.0), "already past"),
    (message(onset=float("nan")), "finite"),
    (message(onset_mode=7), "onset_mode must be"),
    (message(duration=0.0), "duration must be > 0"),
])
def test_a_pulse_that_cannot_be_applied_as_sent_is_refused(cord, msg, fragment):
    with pytest.raises(PulseError, match=fragment):
        from_message(msg, 7.25, cord)


def test_no_swing_onset_is_promised_when_the_phase_restarts_at_touch_down(tmp_path):
    """Addition A2: a touch-down before the next swing onset would move it, so neither the spinal node
    nor `scbw run --headless --pulse` places a preset at it."""
    from conftest import ROOT, run_cli
    a2 = load_scenario("normal_walking").with_values({"pattern_generator.reset_on_contact": True})
    with pytest.raises(PulseError, match="addition A2"):
        from_message(message(onset_mode=ONSET_NEXT_SWING_RIGHT), 1.0, SpinalCord(a2, np.zeros((2, 3))))
    path = tmp_path / "a2.toml"
    path.write_text((ROOT / "scenarios" / "normal_walking.toml").read_text()
                    .replace("[pattern_generator]", "[pattern_generator]\nreset_on_contact = true", 1))
    r = run_cli("run", path, "--headless", "--duration", "5", "--pulse", "kick@1")
    assert r.returncode == 2 and "addition A2" in r.stderr and "Traceback" not in r.stderr and r.stdout == ""


def test_a_swing_onset_needs_a_running_cord():
    with pytest.raises(PulseError, match="not started"):
        from_message(message(onset_mode=ONSET_NEXT_SWING_RIGHT), 0.0, None)


@pytest.mark.parametrize("args, fragment", [
    (["--preset", "kick", "--leg", "left"], "drop --leg"),
    (["--preset", "kick", "--weights", "1,0,0,0,0,0,0,0,0"], "drop --weights"),
    (["--preset", "step_over", "--at", "-5"], "--at: expected a simulated time >= 0"),
    (["--leg", "right", "--weights", "inf,0,0,0,0,0,0,0,0", "--duration", "0.1"], "finite numbers"),
    (["--leg", "right", "--weights", "1,0,0", "--duration", "0.1"], "expected 9"),
])
def test_scbw_pulse_refuses_bad_command_lines_before_any_node_starts(args, fragment):
    from scbw_bringup.cli import build_parser
    from scbw_bringup.pulse import PulseArgumentError, check_cli_values
    parsed = build_parser().parse_args(["pulse", *args])
    with pytest.raises(PulseArgumentError, match=fragment):
        check_cli_values(parsed)


def test_pulses_sent_at_once_get_names_of_their_own():
    """scbw pulse matches the spinal node's answer by the pulse's name: without --id each command's name is
    its process id and 32 random bits, so 20 names drawn at once are 20 names (the clock's milliseconds
    were not: two commands started together once took each other's answers, tests/test_graph.py)."""
    import os

    from scbw_bringup.pulse import default_pulse_id

    names = [default_pulse_id() for _ in range(20)]          # a repeat: odds of 4e-8
    assert len(set(names)) == 20
    assert all(n.startswith(f"pulse-{os.getpid()}-") for n in names)


def test_a_headless_preset_starts_at_the_swing_onset_and_the_walk_absorbs_it(tmp_path):
    """`scbw run --headless --pulse kick@T`: the kick's cortical pulse u_p is on from the right leg's
    first swing onset after T (u_PG,3 switching on) for the preset's 0.15 s, the right hip flexes
    further than in the stride without it, and the walk does not fall and comes back to its limit
    cycle (Section 3.2: the superposed pulse leaves the walk intact)."""
    from scbw_bringup.pulse import PRESETS
    from scbw_bringup.reading import read_messages, windows
    from scbw_bringup.run import run_headless
    from scbw_body.kinematics import leg_angles
    from scbw_core import messages as M
    params = load_scenario("normal_walking")
    dt, t_kick, seconds = params.simulation.dt, 8.0, 20.0
    out = tmp_path / "kick.mcap"
    s = run_headless(params, seconds, progress=False, out=out, pulses=[(t_kick, "kick")])
    (placed,) = s["pulses"]
    assert placed["preset"] == "kick" and placed["from_t_s"] == t_kick
    assert not s["fell"] and s["limit_cycle_rms_deg"] < 2.0
    messages = read_messages(out)[0]
    spinal = np.concatenate([w["samples"] for w in windows(messages, "/scbw/spinal_state")])
    on = np.flatnonzero(spinal["right"]["voluntary"] != 0)
    k0 = int(np.ceil(placed["onset_s"] / dt - 1e-9))
    assert on[0] == k0 and len(on) == int(round(PRESETS["kick"]["duration"] / dt))
    assert spinal["right"]["u3"][k0 - 1] == 0 and spinal["right"]["u3"][k0] > 0
    assert k0 * dt - t_kick < 1.0 / params.pattern_generator.f_PG
    plain = run_headless(params, t_kick + 2.0, progress=False, out=tmp_path / "plain.mcap")
    assert not plain["fell"]
    hips = []
    for path in (out, tmp_path / "plain.mcap"):
        body = np.concatenate([w["samples"] for w in windows(read_messages(path)[0], "/scbw/body_state")])
        theta = leg_angles(M.body_arrays(body)["q"])
        hips.append(np.degrees(theta[k0:k0 + int(round(0.8 / dt)), 0, 2]).max())
    assert hips[0] > hips[1] + 10.0, hips             # the kick swings the right thigh further forwards
