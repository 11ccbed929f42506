"""The body as the neural controllers see it: PyBullet dynamics (Eq. 4) driven by the 18
muscles (Eqs. 2-11), the knee lock (Eq. 1) and the ground (Eqs. 29-31, R_t of Eq. 12).

`BodyModel.advance(u_alpha)` integrates one window of steps for the alpha-motor commands
u_alpha (n, 2, 9) and returns the body's samples over that window.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from scbw_core.delay_line import window_steps
from scbw_core.jit import njit
from .activation import ExcitationContraction, ec_step
from .anthropometry import Anthropometry, from_params
from .ball import Ball
from .ground import Ground, contact_signal, foot_contact, ground_height, ground_reaction
from .kinematics import LEG_JOINTS_IN_Q, N_Q, PITCH, PlanarKinematics, add_point_forces, contact_points, leg_angles, \
    q_from_leg_angles
from .knee_lock import knee_lock_torque
from .muscles import MuscleModel, activation_terms, muscle_step
from .planar_body import PlanarBody


@dataclass
class BodySamples:
    """Body samples at steps step0 .. step0 + n - 1 (state at the start of each step and the
    forces that act during it). Legs [right, left]; joints [ankle, knee, hip]; contact points
    [R heel, R toe, L heel, L toe]. The derived signals (theta, theta_dot, R_t), which the
    spinal cord, the supraspinal system and the recording all read, are those the body's step
    computed (BodyModel.advance) or, when not given, computed once from q, qd and grf_y when
    first read."""

    step0: int
    q: np.ndarray          # (n, 9) generalised coordinates (m, rad)
    qd: np.ndarray         # (n, 9) their rates
    grf_x: np.ndarray      # (n, 4) horizontal ground reaction, N
    grf_y: np.ndarray      # (n, 4) vertical ground reaction, N
    act: np.ndarray        # (n, 2, 9) muscle activations
    force: np.ndarray      # (n, 2, 9) muscle forces, N
    _theta: np.ndarray | None = field(default=None, repr=False)
    _theta_dot: np.ndarray | None = field(default=None, repr=False)
    _R_t: np.ndarray | None = field(default=None, repr=False)

    @property
    def n(self) -> int:
        return self.q.shape[0]

    @property
    def theta(self) -> np.ndarray:
        """(n, 2, 3) joint angles [ankle, knee, hip] of [right, left], rad."""
        if self._theta is None:
            self._theta = leg_angles(self.q)
        return self._theta

    @property
    def theta_dot(self) -> np.ndarray:
        if self._theta_dot is None:
            self._theta_dot = leg_angles(self.qd)
        return self._theta_dot

    @property
    def theta_tr(self) -> np.ndarray:
        return self.q[:, PITCH]

    @property
    def theta_tr_dot(self) -> np.ndarray:
        return self.qd[:, PITCH]

    @property
    def R_t(self) -> np.ndarray:
        """(n, 2) contact signal of Eq. 12 for [right, left]."""
        if self._R_t is None:
            fy = self.grf_y
            self._R_t = contact_signal(fy[:, 0::2], fy[:, 1::2])
        return self._R_t


def initial_state(params, kin: PlanarKinematics):
    """q, qdot at t = 0 from Appendix C: joint angles and rates of both legs; the stance
    leg's foot rests flat and still on the ground (choice C16), which fixes the hip
    position, the trunk pitch and their rates."""
    s = params.initial_state
    w = (params.pattern_generator.f_PG + 1.0) / 2.0       # paper: (f_PG + 1)/2 rad/s
    theta = np.array([s.theta_right, s.theta_left])
    theta_dot = w * np.array([s.theta_dot_right_sign, s.theta_dot_left_sign])
    stance = 0 if s.stance_leg == "right" else 1
    a, k, h = theta[stance]
    ad, kd, hd = theta_dot[stance]
    phi_sh, phi_th = a, a + k               # foot flat: shank pitch = theta_a (Eq. 18)
    phi_tr = a + k + h
    L_sh, L_th = kin.L_sh, kin.L_th
    sole = -kin.anth.foot.heel[1]
    z_hip = sole + L_sh * math.cos(phi_sh) + L_th * math.cos(phi_th)
    w_sh, w_th = ad, ad + kd
    xd = L_sh * math.cos(phi_sh) * w_sh + L_th * math.cos(phi_th) * w_th
    zd = -L_sh * math.sin(phi_sh) * w_sh - L_th * math.sin(phi_th) * w_th
    q = q_from_leg_angles(0.0, z_hip, phi_tr, theta)
    qd = q_from_leg_angles(xd, zd, ad + kd + hd, theta_dot)
    return q, qd


def obstacle_boxes(params) -> np.ndarray:
    """Ground obstacles as rows [x_start, x_end, height] (m) of f_gy(x) (Eq. 29, choice C28): none
    on the flat ground of ground.profile = "flat", ground.obstacle's box with "obstacle"."""
    g = params.ground
    if g.profile == "obstacle":
        return np.array([g.obstacle], dtype=float)
    return np.zeros((0, 3))


# rows of BodyModel.mus (muscle constants, 9 columns)
A_ANKLE, A_KNEE, A_HIP, KP, BP, KACT, BACT, ACT_LEN, THETA_EQ, ABG = range(10)
# layout of BodyModel.coeffs
K_K, B_K, TH_MIN, TH_MAX, K_GY, B_GY, K_GX, B_GX, MU_K, MU_S, ANK_ON, ANK_MIN, ANK_MAX, ANK_K, ANK_B, SLACK_VISC = range(16)


@njit
def body_step(i, y, u_alpha, ec_x, ec_mat, geom, mus, coeffs, boxes, gstate, ext_f, Q, rec_act, rec_f, rec_F,
              rec_theta, rec_theta_dot, rec_R):
    """Generalised forces Q (9,) of step i of a window from the state y = [q, qdot] (18,): the
    right-hand side of Eq. 4 but for H, C and G, which PyBullet applies.

    EC(s) of u_alpha[i] (Eqs. 2-3, state ec_x), activation terms (Eqs. 8-9), ground (Eqs.
    29-31) at heel and toe, muscles (Eqs. 5-11), knee lock (Eq. 1) and external point forces
    ext_f[i] (4, 2), mapped to the joints by J^T. Records the activations rec_act[i] (2, 9),
    the ground reaction rec_f[i] (4, 2), the muscle forces rec_F[i] (2, 9), the joint angles
    rec_theta[i] (2, 3) [ankle, knee, hip], their rates rec_theta_dot[i] and R_t (Eq. 12)
    rec_R[i] (2,).
    geom: [[L_thigh, L_shank], heel (x, z), toe (x, z)]; ec_mat: [Phi (2 rows), Gamma];
    mus: rows A_ANKLE..ABG above; coeffs: K_K..MU_S above.
    """
    q = y[:9]
    qd = y[9:]
    act = rec_act[i]
    ec_step(ec_x, u_alpha[i].ravel(), ec_mat[0:2], ec_mat[2], act.ravel())
    K_A = np.empty((2, 9))
    B_A = np.empty((2, 9))
    dl_act = np.empty((2, 9))
    for leg in range(2):
        activation_terms(act[leg], mus[KACT], mus[BACT], mus[ABG, 0], mus[ABG, 1], mus[ABG, 2], mus[ACT_LEN],
                         K_A[leg], B_A[leg], dl_act[leg])
    pos = np.empty((4, 2))
    vel = np.empty((4, 2))
    lev = np.empty((4, 6))
    contact_points(q, qd, geom[0, 0], geom[0, 1], geom[1:3], pos, vel, lev)
    f = rec_f[i]
    ground_reaction(pos, vel, boxes, coeffs[K_GY], coeffs[B_GY], coeffs[K_GX], coeffs[B_GX],
                    coeffs[MU_K], coeffs[MU_S], gstate, f)
    theta = rec_theta[i]
    theta_dot = rec_theta_dot[i]
    for leg in range(2):
        for j in range(3):                      # [ankle, knee, hip], as kinematics.leg_angles
            k = LEG_JOINTS_IN_Q[3 * leg + j]
            theta[leg, j] = q[k]
            theta_dot[leg, j] = qd[k]
        rec_R[i, leg] = foot_contact(f[2 * leg, 1], f[2 * leg + 1, 1])
    tau = np.empty((2, 3))
    muscle_step(theta, theta_dot, mus[THETA_EQ, :3], mus[A_ANKLE:A_HIP + 1], mus[KP], mus[BP],
                K_A, B_A, dl_act, coeffs[SLACK_VISC] != 0.0, rec_F[i], tau)
    Q[0] = 0.0
    Q[1] = 0.0
    Q[2] = 0.0
    for leg in range(2):
        b = 3 + 3 * leg
        Q[b] = tau[leg, 2]
        Q[b + 1] = tau[leg, 1] + knee_lock_torque(theta[leg, 1], theta_dot[leg, 1], coeffs[K_K], coeffs[B_K],
                                                  coeffs[TH_MIN], coeffs[TH_MAX])
        Q[b + 2] = tau[leg, 0]
        if coeffs[ANK_ON] != 0.0:   # addition A1 (switchable): ankle range limit of the form of Eq. 1
            Q[b + 2] += knee_lock_torque(theta[leg, 0], theta_dot[leg, 0], coeffs[ANK_K], coeffs[ANK_B],
                                         coeffs[ANK_MIN], coeffs[ANK_MAX])
    add_point_forces(lev, f, Q)
    add_point_forces(lev, ext_f[i], Q)


# Sizes of the packed arguments of body_step_packed (numba's cost of a call grows with the
# number of its array arguments, and body_step is called at every step): the state and
# constants of BodyModel.model, then the boxes; and per step of a window in BodyModel's window
# array: ext_f (4, 2), rec_act (2, 9), rec_f (4, 2), rec_F (2, 9), rec_theta (2, 3),
# rec_theta_dot (2, 3), rec_R (2,), after Q (9,).
MODEL_SHAPES = ((2, 18), (4, 4), (3, 2), (3, 2), (10, 9), (16,))   # ec_x, gstate, ec_mat, geom, mus, coeffs
WINDOW_SHAPES = ((4, 2), (2, 9), (4, 2), (2, 9), (2, 3), (2, 3), (2,))
PER_STEP = sum(math.prod(sh) for sh in WINDOW_SHAPES)


def packed_part(flat, o, shape):
    """The view of shape `shape` of the packed array flat at offset o, and the offset after it:
    the one layout code of BodyModel.model and of a window, run by Python (BodyModel's views,
    plain numpy views) and compiled for body_step_packed (_packed_part)."""
    size = 1
    for extent in shape:
        size *= extent
    return flat[o:o + size].reshape(shape), o + size


_packed_part = njit(packed_part)


@njit
def body_step_packed(i, y, u_alpha, model, window):
    """body_step with its state, constants and records packed into two arrays: model (the
    layout MODEL_SHAPES, then boxes as rows of 3) and window (Q, then WINDOW_SHAPES for each
    of the n = len(u_alpha) steps)."""
    ec_x, o = _packed_part(model, 0, MODEL_SHAPES[0])
    gstate, o = _packed_part(model, o, MODEL_SHAPES[1])
    ec_mat, o = _packed_part(model, o, MODEL_SHAPES[2])
    geom, o = _packed_part(model, o, MODEL_SHAPES[3])
    mus, o = _packed_part(model, o, MODEL_SHAPES[4])
    coeffs, o = _packed_part(model, o, MODEL_SHAPES[5])
    boxes = model[o:].reshape(-1, 3)
    n = u_alpha.shape[0]
    Q = window[0:N_Q]
    ext_f, o = _packed_part(window, N_Q, (n,) + WINDOW_SHAPES[0])
    rec_act, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[1])
    rec_f, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[2])
    rec_F, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[3])
    rec_theta, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[4])
    rec_theta_dot, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[5])
    rec_R, o = _packed_part(window, o, (n,) + WINDOW_SHAPES[6])
    body_step(i, y, u_alpha, ec_x, ec_mat, geom, mus, coeffs, boxes, gstate, ext_f, Q, rec_act, rec_f, rec_F,
              rec_theta, rec_theta_dot, rec_R)


@njit
def step_forces(rec_y, u_alpha, model, window):
    """The steps of a window as a generator: the k-th next() computes step k's forces Q (the
    head of window) with body_step_packed from the state that the caller has just written to
    rec_y[k] (numba resumes a generator at a fraction of the cost of a call with arguments).
    The caller must run it to its end (StopIteration): numba never frees the arrays an
    unfinished generator holds (20 kB per window, 1.3 MB per simulated second, were leaked so)."""
    for i in range(u_alpha.shape[0]):
        body_step_packed(i, rec_y[i], u_alpha, model, window)
        yield i


# A run whose generalised velocities exceed this (rad/s or m/s) has left physics behind
# (e.g. an unstable parameter set): it ends like a fall and is flagged "diverged".
DIVERGED_RATE = 100.0


@njit
def first_fall(q, qd, r, fall_height, rate):
    """(first sample k of q, qd (n, 9) with the trunk COM, q[k, 1] + r cos(q[k, 2]), below
    fall_height or not a number, or any |qd[k]| beyond rate or not a number; whether it is the
    latter) or (-1, False). A divergence counts first where both happen at one sample."""
    for k in range(q.shape[0]):
        for j in range(qd.shape[1]):
            if not abs(qd[k, j]) <= rate:
                return k, True
        if not q[k, 1] + r * math.cos(q[k, 2]) >= fall_height:
            return k, False
    return -1, False


def fall_index(q: np.ndarray, qd: np.ndarray, params, limits: tuple[float, float] | None = None
               ) -> tuple[int | None, bool]:
    """(first sample where the body has fallen, diverged?) or (None, False), for samples q, qd (n, 9).

    A fall: the trunk COM below simulation.fall_height (choice C18); a divergence: any
    generalised velocity beyond DIVERGED_RATE, or a non-finite state. `limits` (the trunk's
    COM distance from the hip, the fall height) spares looking them up at every window."""
    r, fall_height = limits or fall_limits(params)
    k, diverged = first_fall(np.asarray(q, dtype=float), np.asarray(qd, dtype=float), float(r), float(fall_height),
                             DIVERGED_RATE)     # no copy: the window's q and qd are views of one array
    return (None, False) if k < 0 else (int(k), bool(diverged))


def end_message(fall_time: float | None, diverged: bool, t_end: float) -> str:
    """The body's last status text: how and when the run ended (body node and headless alike)."""
    if fall_time is not None:
        return f"the body {'diverged (numerically)' if diverged else 'fell'} at t = {fall_time:.4f} s"
    return f"t = {t_end:.3f} s"


def fall_limits(params) -> tuple[float, float]:
    return (params.anthropometry.com_from_lower_end_fraction[0] * params.anthropometry.h_t,
            params.simulation.fall_height)


class BodyModel:
    """PyBullet body + muscles + EC(s) + knee lock + ground, stepped window by window."""

    def __init__(self, params, boxes=None):
        self.params = params
        self.dt = params.simulation.dt
        self.anth: Anthropometry = from_params(params)
        self.kin = PlanarKinematics(self.anth)
        self.body = PlanarBody(self.anth, self.dt, params.simulation.gravity)
        self.muscles = m = MuscleModel(params)
        self.ec = ExcitationContraction(params.muscles.rho, self.dt, 18)
        ec_mat = np.vstack([self.ec.Phi, self.ec.Gamma])
        self.ground = Ground(params, obstacle_boxes(params) if boxes is None else boxes)
        k = params.knee_lock
        geom = np.array([[self.kin.L_th, self.kin.L_sh], self.anth.foot.heel, self.anth.foot.toe])
        pad = np.zeros(6)
        mus = np.vstack([m.A_T, m.K_p, m.B_p, m.K_ACT, m.B_ACT, m.act_length, np.r_[m.Theta_eq, pad],
                         np.r_[m.alpha, m.beta, m.gamma, pad]])
        al = params.ankle_limit
        coeffs = np.array([k.K_k, k.B_k, k.theta_min, k.theta_max, *self.ground.coeffs,
                           1.0 if al.enabled else 0.0, al.theta_min, al.theta_max, al.K, al.B,
                           1.0 if m.slack_viscosity else 0.0])
        # body_step's state and constants in one array (body_step_packed); the EC(s) and ground
        # states become views of it, changed in place. The ground's obstacles are fixed here.
        parts = [self.ec.x, self.ground.state, ec_mat, geom, mus, coeffs, self.ground.boxes]
        shapes = MODEL_SHAPES + (self.ground.boxes.shape,)
        assert tuple(a.shape for a in parts) == shapes, [a.shape for a in parts]
        self.model = np.concatenate([np.ravel(a) for a in parts])
        views, o = [], 0
        for shape in shapes:
            view, o = packed_part(self.model, o, shape)
            views.append(view)
        self.ec.x, self.ground.state, self.ec_mat, self.geom, self.mus, self.coeffs, self.ground.boxes = views
        self._fall_limits = fall_limits(params)
        self.q0, self.qd0 = initial_state(params, self.kin)
        self.body.reset(self.q0, self.qd0)
        self.step = 0
        self.ball = Ball(params, self.kin, self.q0)     # Section 3.2.1's ball (off unless ball.enabled)
        # optional callable(step0, n) -> (n, 4, 2) external point forces (F_x, F_z) at
        # [R heel, R toe, L heel, L toe], or None
        self.external = None

    def initial_samples(self) -> BodySamples:
        """The body sample of step 0 (before any step is taken), for the delay lines' history."""
        q, qd = self.body.read()
        pos, vel, _ = self.kin.contact_points(q, qd)
        f = Ground(self.params, self.ground.boxes).reaction(pos, vel)
        z = np.zeros((1, 2, 9))
        return BodySamples(self.step, np.array([q]), np.array([qd]), f[None, :, 0].copy(), f[None, :, 1].copy(),
                           z, z.copy())

    def advance(self, u_alpha: np.ndarray) -> BodySamples:
        """Integrate len(u_alpha) steps; u_alpha (n, 2, 9) alpha-motor commands (Eq. 26)."""
        n = u_alpha.shape[0]
        u_alpha = np.ascontiguousarray(u_alpha, dtype=float)
        window = np.empty(N_Q + PER_STEP * n)
        Q, ext_f, rec_act, rec_f, rec_F, theta, theta_dot, R_t = self._window_views(window, n)
        ext = self.external(self.step, n) if self.external is not None else None
        ext_f[:] = 0.0 if ext is None else ext
        ball = self.ball
        kick = ball.forces(self.step, n)             # a kick already under way (None without one)
        if kick is not None:
            ext_f += kick
        rec_y = np.empty((n, 18))
        steps = step_forces(rec_y, u_alpha, self.model, window)
        forces = steps.__next__
        read, apply_and_step = self.body.read_flat, self.body.apply_and_step
        waiting = ball.waiting                   # a local flag: the loop below is the hot path
        for i in range(n):
            rec_y[i] = read()
            if waiting and ball.reached(self.step + i, rec_y[i, :9], self._ground_height):
                ext_f[i:] += ball.forces(self.step, n)[i:]            # the kick from this step on
                waiting = False
            forces()
            apply_and_step(Q.tolist())
        for _ in steps:     # run the generator to its end: numba keeps the arrays of an unfinished one alive
            pass
        self.step += n
        return BodySamples(self.step - n, rec_y[:, :9], rec_y[:, 9:], rec_f[:, :, 0], rec_f[:, :, 1], rec_act, rec_F,
                           theta, theta_dot, R_t)

    def _ground_height(self, x: float) -> float:
        return float(ground_height(x, self.ground.boxes))

    @staticmethod
    def _window_views(window: np.ndarray, n: int) -> list[np.ndarray]:
        """Q and the WINDOW_SHAPES arrays (n, ...) of a window array (body_step_packed's layout)."""
        views, o = [window[:N_Q]], N_Q
        for shape in WINDOW_SHAPES:
            view, o = packed_part(window, o, (n,) + shape)
            views.append(view)
        return views

    def take_state(self, other: "BodyModel", r: int) -> None:
        """Go on from `other`'s present state, other's step being 1/r of this body's
        (Simulation.coarsened): q, qdot, the EC(s) states (the filters' continuous states, the
        same at any step) and the ground contacts' stick/slip states, at step other.step / r."""
        q, qd = other.body.read()
        self.body.reset(q, qd)
        self.step = other.step // r
        self.ec.x[:] = other.ec.x                  # views into the packed model array: copied in place
        self.ground.state[:] = other.ground.state
        if other.ball.kick_step is not None:       # a kicked ball stays kicked
            self.ball.kick_step = other.ball.kick_step // r
        self.ball._toe_x = other.ball._toe_x

    def fall_in(self, s: BodySamples) -> tuple[int | None, bool]:
        """(index of the first sample of s where the body has fallen, diverged?) or (None, False)."""
        return fall_index(s.q, s.qd, self.params, self._fall_limits)

    def close(self) -> None:
        self.body.close()


def warm_up(params) -> None:
    """numba compiles the per-step functions at their first call (or loads them from its cache,
    scbw_core.jit). One window of a throwaway body makes that happen now: a node that does it
    in its first window of a run, with a cold cache (a fresh machine, an edited source file),
    is silent for seconds and its peers would declare it gone."""
    model = BodyModel(params)
    try:
        model.initial_samples()
        model.advance(np.zeros((window_steps(params), 2, 9)))
    finally:
        model.close()
