"""Heel and toe ground reaction (Eqs. 29-31) and R_t (Eq. 12)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_body.ground import Ground, contact_signal
from scbw_core.params import load_scenario

G = 9.81


def slide_point_mass(params, push, m=40.0, dt=0.0005, seconds=0.8, ramp=0.3):
    """A point mass resting on the ground model, pushed horizontally by a force that rises
    to `push` N over `ramp` s (a quasi-static load); returns x(t) and the last reaction."""
    ground = Ground(params, n_points=1)
    pos = np.array([[0.0, -m * G / params.ground.K_gy]])        # at rest: spring carries the weight
    vel = np.zeros((1, 2))
    xs = []
    for k in range(int(seconds / dt)):
        f = ground.reaction(pos, vel)
        acc = np.array([(f[0, 0] + push * min(k * dt / ramp, 1.0)) / m, f[0, 1] / m - G])
        vel = vel + dt * acc
        pos = pos + dt * vel
        xs.append(pos[0, 0])
    return np.array(xs), f


def test_vertical_force_and_contact_signal(params):
    ground = Ground(params, n_points=2)
    f = ground.reaction(np.array([[0.0, -0.01], [0.2, 0.05]]), np.array([[0.0, -0.1], [0.0, 0.0]]))
    assert f[0, 1] == pytest.approx(params.ground.K_gy * 0.01 + params.ground.B_gy * 0.1)   # Eq. 29
    assert f[1].tolist() == [0.0, 0.0]                          # above ground: no force
    f_pull = Ground(params, n_points=1).reaction(np.array([[0.0, -0.001]]), np.array([[0.0, 5.0]]))
    assert f_pull[0, 1] == 0.0                                  # never pulls (choice C7)
    assert contact_signal(f[0, 1], 0.0) == 1.0 and contact_signal(0.0, 0.0) == 0.0


def test_static_friction_holds_a_loaded_point_below_mu_s(params):
    m = 40.0
    x, f = slide_point_mass(params, push=0.9 * params.ground.mu_s * m * G, m=m)
    assert abs(x[-1]) < 0.05                                     # spring deflection only (Eq. 30)
    assert abs(x[-1] - x[-200]) < 1e-4                           # and it has stopped moving
    assert f[0, 0] == pytest.approx(-0.9 * params.ground.mu_s * m * G, rel=1e-3)


def test_it_slips_past_mu_s_with_kinetic_friction(params):
    m = 40.0
    push = 1.1 * params.ground.mu_s * m * G
    x, f = slide_point_mass(params, push=push, m=m)
    assert x[-1] > 0.5                                           # sliding away
    assert f[0, 0] == pytest.approx(-params.ground.mu_k * f[0, 1], rel=1e-9)   # Eq. 31
    v = np.diff(x) / 0.0005
    accel = np.polyfit(np.arange(len(v[-400:])) * 0.0005, v[-400:], 1)[0]
    assert accel == pytest.approx((push - params.ground.mu_k * m * G) / m, rel=0.02)


def test_loaded_foot_of_the_body_holds_and_slips(params):
    """The body made rigid (its pitch and leg joints held by the test rig), standing on its flat
    right foot with the left foot in the air, free to move horizontally and vertically; a
    horizontal push at the foot rising over 0.1 s to 0.8 mu_s (resp. 1.5 mu_s) times the
    weight on each point: the foot holds (resp. slips)."""
    from conftest import locked_body

    q_stand = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, -0.6, 0.0]        # left leg lifted
    moved = {}
    for factor in (0.8, 1.5):
        body = locked_body(params, [0, 1], q_stand)
        q = list(q_stand)
        q[1] = body.anth.leg_length                                   # right sole on the ground
        body.body.reset(q, [0.0] * 9)
        settle = body.advance(np.zeros((2000, 2, 9)))                 # the weight comes on the foot
        load = settle.grf_y[-1]
        assert load[0] > 0 and load[1] > 0 and load[2] == 0 and load[3] == 0
        assert load[:2].sum() == pytest.approx(body.anth.total_mass * G, rel=0.01)
        push = np.zeros((4, 2))
        push[:2, 0] = factor * params.ground.mu_s * load[:2]
        body.external = lambda step0, n, push=push: (
            np.minimum((step0 - 2000 + np.arange(n)) * params.simulation.dt / 0.1, 1.0)[:, None, None] * push)
        x0 = settle.q[-1, 0]
        s = body.advance(np.zeros((1600, 2, 9)))
        moved[factor] = abs(s.q[-1, 0] - x0)
        still = abs(s.q[-1, 0] - s.q[-100, 0])
        body.close()
        if factor < 1.0:   # it holds: only the spring of Eq. 30 gives, by push / K_gx, and it is at rest
            assert moved[factor] == pytest.approx(push[:2, 0].sum() / (2 * params.ground.K_gx), rel=0.1)
            assert still < 1e-4
    assert moved[1.5] > 0.2, moved                                    # sliding on kinetic friction


def landing_ring(body, params, v_down: float, seconds: float = 0.3):
    """The body, both legs straight, trunk upright and both feet flat just above the ground, lands
    at v_down m/s with its muscles unactivated: (the first peak of the total vertical reaction (BW),
    the time from that peak to the trough after it (s), that trough (BW))."""
    from scbw_body.kinematics import q_from_leg_angles

    sole = -body.kin.anth.foot.heel[1]
    q = q_from_leg_angles(0.0, sole + body.kin.L_sh + body.kin.L_th + 1e-4, 0.0, np.zeros((2, 3)))
    body.body.reset(q, [0.0, -v_down] + [0.0] * 7)
    dt = params.simulation.dt
    s = body.advance(np.zeros((int(seconds / dt), 2, 9)))
    fy = s.grf_y.sum(axis=1) / (body.anth.total_mass * params.simulation.gravity)
    k_peak = int(np.argmax(fy[:int(0.1 / dt)]))
    k_trough = k_peak + int(np.argmax(np.diff(fy[k_peak:]) > 0))     # the first minimum after the peak
    return fy[k_peak], (k_trough - k_peak) * dt, fy[k_trough]


def test_a_straight_legged_landing_rings_on_the_ground_springs(normal_walking):
    """Eq. 29 makes each contact point a spring K_gy and damper B_gy; with both feet flat the body's
    mass M sits on four of them, an underdamped oscillator (zeta = 4 B_gy / (2 sqrt(4 K_gy M)), 0.32
    with Appendix B's values) whose force falls from its peak to its trough in half a damped period,
    pi / omega_d (86 ms), and stiffer ground shortens it as 1 / sqrt(K_gy). The body made rigid lands
    that way to within 1 % (0.3 %). With its joints free and the walking scenario's muscles passive, a
    straight-legged landing still does, to within 12 %, and more slowly than the rigid body: the joints
    give a little in series with the ground (the default, stage 87's fit: 10.2 % slower, 7.2 % on the
    stiffer ground; stage 85's fit, the default until 2026-12-23, 9.0 % and 6.3 %) (docs/MODEL.md,
    Findings: "The vertical humps are the body ringing on the ground")."""
    from conftest import locked_body
    from scbw_body.body_model import BodyModel
    from scbw_body.kinematics import q_from_leg_angles

    g = normal_walking.ground
    for K_gy, B_gy in ((g.K_gy, g.B_gy), (2 * g.K_gy, np.sqrt(2) * g.B_gy)):     # zeta kept
        p = normal_walking.with_values({"ground.K_gy": K_gy, "ground.B_gy": B_gy})
        rigid = locked_body(p, [0, 1], q_from_leg_angles(0.0, 1.0, 0.0, np.zeros((2, 3))))
        free = BodyModel(p)
        M = rigid.anth.total_mass
        zeta = 4 * B_gy / (2 * np.sqrt(4 * K_gy * M))
        half_period = np.pi / (np.sqrt(4 * K_gy / M) * np.sqrt(1 - zeta ** 2))
        try:
            falls = []
            for body, tol in ((rigid, 0.01), (free, 0.12)):
                peak, fall, trough = landing_ring(body, p, v_down=0.3)
                assert fall == pytest.approx(half_period, rel=tol), (K_gy, body is rigid)
                assert peak > 1.5 and trough < 0.8, (peak, trough)      # an impact, then most of it springs back
                falls.append(fall)
            assert falls[1] > falls[0], falls                          # the joints in series: softer, slower
        finally:
            rigid.close()
            free.close()


def test_an_obstacle_raises_f_gy_over_its_box_only(params):
    """ground.profile = "obstacle" (choice C28): f_gy(x) of Eq. 29 is the box's height over
    [x_start, x_end] and 0 elsewhere; a point resting at the ground's level is pushed up only there."""
    from scbw_body.body_model import obstacle_boxes
    from scbw_core.params import ParamError
    assert obstacle_boxes(params).shape == (0, 3)                       # the paper's flat ground
    box = params.with_values({"ground.profile": "obstacle", "ground.obstacle": [1.0, 1.2, 0.1]})
    ground = Ground(box, obstacle_boxes(box), n_points=3)
    pos = np.array([[0.9, 0.0], [1.1, 0.0], [1.3, 0.0]])
    f = ground.reaction(pos, np.zeros((3, 2)))
    assert f[0, 1] == 0.0 and f[2, 1] == 0.0
    assert f[1, 1] == pytest.approx(params.ground.K_gy * 0.1)           # 10 cm into the box's spring
    with pytest.raises(ParamError, match="ground.obstacle"):
        params.with_values({"ground.profile": "obstacle", "ground.obstacle": [1.2, 1.0, 0.1]})


def box_contacts(params, q, grf_y, t_from: float):
    """{contact point index: first time (s) it pushes on the top of ground.obstacle's box} from t_from on."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics
    x0, x1, _ = params.ground.obstacle
    kin, dt, first = PlanarKinematics(from_params(params)), params.simulation.dt, {}
    for k in range(int(round(t_from / dt)), len(q), 2):
        pos = kin.contact_points(q[k], np.zeros(9))[0]
        for i in range(4):
            if i not in first and x0 <= pos[i, 0] <= x1 and pos[i, 1] > 0.001 and grf_y[k, i] > 0:
                first[i] = k * dt
    return first


def test_the_step_over_pulse_clears_a_box_the_swing_foot_trips_on(normal_walking):
    """scenarios/step_over.toml: an 8-cm box 6 cm long where the default's right toe swings at 10.47 s,
    about 6 cm above the ground (only heel and toe points meet the ground, Appendix B). Without a pulse the
    right toe reaches it first and the body falls; with the step-over preset from 10 s (Section 3.2.2)
    the right foot passes over it without touching, and the walk goes on and comes back to its cycle.
    On flat ground the run without a pulse walks on."""
    from scbw_bringup.headless import Simulation
    from scbw_bringup.run import add_preset_pulse
    box = load_scenario("step_over")
    out = {}
    for name, params, pulse in (("flat", normal_walking, False), ("trip", box, False), ("step", box, True)):
        sim = Simulation(params, keep_muscles=False)
        sim.run(10.0)
        if pulse:
            add_preset_pulse(sim, "step_over")
        sim.run(10.0)
        a = sim.rec.arrays()
        out[name] = (sim.fall_time, a)
        sim.close()
    assert out["flat"][0] is None
    fall, a = out["trip"]
    assert fall is not None and 10.5 < fall < 14.0
    first = box_contacts(box, a["q"], a["grf_y"], 9.0)
    assert min(first, key=first.get) == 1 and 10.4 < first[1] < 10.55, first    # the right toe, in swing
    fall, a = out["step"]
    assert fall is None
    first = box_contacts(box, a["q"], a["grf_y"], 9.0)
    assert 0 not in first and 1 not in first, first                            # the right foot clears it
    from scbw_bringup.run import run_summary
    s = run_summary("step", box.simulation.dt, a["q"], a["grf_y"], False, None, False, 1.0)
    assert s["limit_cycle_rms_deg"] < 2.0
