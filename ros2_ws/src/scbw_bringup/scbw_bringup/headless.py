"""The headless runner: the body, spinal and supraspinal objects composed in one process,
exchanging windows of samples exactly as the ROS nodes do.

Window protocol (also the graph's): windows of N steps, N = the shortest transmission
delay in steps. For window w (steps wN .. wN + N - 1):
  1. the supraspinal system computes u_desc of window w from body samples of windows < w
     (its inputs are delayed by >= N steps),
  2. the spinal cord computes u_alpha of window w from body samples and u_desc of windows < w,
  3. the body integrates window w and returns its samples, which both receive.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from scbw_body.body_model import BodyModel, BodySamples
from scbw_core.delay_line import window_steps
from scbw_core.params import ParamError
from scbw_spinal.spinal_cord import SpinalCord
from scbw_supraspinal.supraspinal import Supraspinal


# Parameter sections that Simulation.changed refuses: the body (its segments, initial state and
# step) and the delay lines are built from them when the run starts.
CHANGE_FROZEN_SECTIONS = ("anthropometry", "delays", "initial_state", "simulation")
# and, of the other sections, the values that only set where a run starts (the run's state carries them on)
CHANGE_FROZEN_KEYS = ("pattern_generator.leading_leg_phase",)        # C12: the pattern generator's phase at t = 0


def frozen_during_a_run(key: str) -> bool:
    """Whether Simulation.changed refuses `key` ("section.key" or "section.key[i]"): a value of
    CHANGE_FROZEN_SECTIONS, which build the body, its state and the delay lines, or of CHANGE_FROZEN_KEYS."""
    return key.split(".", 1)[0] in CHANGE_FROZEN_SECTIONS or key.split("[", 1)[0] in CHANGE_FROZEN_KEYS


def frozen_keys(keys) -> list[str]:
    """The keys of `keys` (distinct "section.key..." strings) that cannot change during a run
    (frozen_during_a_run), sorted: what check_changeable refuses and sweep --at leaves out."""
    return sorted(k for k in keys if frozen_during_a_run(k))


def check_changeable(keys, origin: str, advice: str = "change it in the scenario file instead") -> None:
    """A ParamError naming `origin` and the keys ("section.key...") that Simulation.changed refuses,
    ending with `advice`: what to do instead."""
    frozen = frozen_keys(keys)
    if frozen:
        raise ParamError(f"{origin}: {', '.join(frozen)}: cannot change during a run (the body, its state and the "
                         f"delay lines are built from {', '.join(CHANGE_FROZEN_SECTIONS)}, and "
                         f"{', '.join(CHANGE_FROZEN_KEYS)} sets where the run starts); {advice}")


SAMPLE_FIELDS = ("q", "qd", "grf_x", "grf_y", "act", "force", "u_alpha", "u_desc")   # Recording's per-window lists


@dataclass
class Recording:
    """Everything a headless run produced, sample by sample (step k at t = k dt)."""

    dt: float
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    grf_x: list = field(default_factory=list)
    grf_y: list = field(default_factory=list)
    act: list = field(default_factory=list)
    force: list = field(default_factory=list)
    u_alpha: list = field(default_factory=list)
    u_desc: list = field(default_factory=list)
    keep_muscles: bool = True

    def add(self, s: BodySamples, u_alpha: np.ndarray, u_desc: np.ndarray) -> None:
        self.q.append(s.q)
        self.qd.append(s.qd)
        self.grf_x.append(s.grf_x)
        self.grf_y.append(s.grf_y)
        if self.keep_muscles:
            self.act.append(s.act)
            self.force.append(s.force)
            self.u_alpha.append(u_alpha)
            self.u_desc.append(u_desc)

    def copy(self) -> "Recording":
        """A recording with the same samples that grows on its own (the samples are not changed once
        recorded, so they are shared)."""
        return replace(self, **{k: list(getattr(self, k)) for k in SAMPLE_FIELDS})

    def arrays(self) -> dict:
        cat = lambda xs: np.concatenate(xs) if xs else np.zeros((0,))
        return {k: cat(getattr(self, k)) for k in SAMPLE_FIELDS}


class Simulation:
    """One SCBW run: body + spinal cord + supraspinal system, advanced window by window."""

    def __init__(self, params, keep_muscles: bool = True, recorder=None):
        """recorder: an optional scbw_core.recording.McapRecorder that receives every window's
        messages, byte for byte those the ROS graph publishes."""
        self.params = params
        self.dt = params.simulation.dt
        self.N = window_steps(params)
        self.body = BodyModel(params)
        s0 = self.body.initial_samples()
        self.spinal = SpinalCord(params, s0.theta[0], s0.R_t[0])
        self.supra = Supraspinal(params, s0.theta[0], s0.theta_dot[0], s0.theta_tr[0], s0.theta_tr_dot[0], s0.R_t[0])
        self.window = 0
        self.total_steps = 0          # set by run(): where this call of run() stops
        self.final_step = None        # where the whole run ends, if it goes on past total_steps (changed())
        self.fell = False
        self.diverged = False
        self.fall_time: float | None = None
        self.rec = Recording(self.dt, keep_muscles=keep_muscles)
        self.recorder = recorder
        self.window_recorder = None
        if recorder is not None:
            from .graph_io import WindowRecorder, open_channels, record_initial
            open_channels(recorder)
            record_initial(recorder, s0, self.dt)
            self.window_recorder = WindowRecorder(recorder)

    @property
    def t(self) -> float:
        return self.body.step * self.dt

    @property
    def weight(self) -> float:
        """Body weight m g (N): the unit (BW) of the ground reactions the gait features and the
        tuner's terms use."""
        return self.body.anth.total_mass * self.params.simulation.gravity

    def step_window(self, n: int | None = None) -> BodySamples:
        """One window of n <= N steps (shorter only where a run ends)."""
        n = self.N if n is None else n
        k0 = self.body.step
        u_desc, _ = self.supra.descending(k0, n)
        self.spinal.push_descending(k0, u_desc)
        u_alpha = self.spinal.alpha_command(k0, n)
        s = self.body.advance(u_alpha)
        self.spinal.push_body(k0, s.theta, s.R_t)
        self.supra.push_body(k0, s.theta, s.theta_dot, s.theta_tr, s.theta_tr_dot, s.R_t)
        self.rec.add(s, u_alpha, u_desc)
        self.window += 1
        fall, diverged = self.body.fall_in(s)
        if fall is not None:
            self.fell, self.diverged = True, diverged
            self.fall_time = (k0 + fall) * self.dt
        if self.window_recorder is not None:
            last = self.fell or self.body.step >= (self.total_steps if self.final_step is None else self.final_step)
            self.window_recorder.window(k0, self.dt, s, u_alpha, u_desc, self.spinal.last_u_PG, self.spinal.last_u_p,
                                        last)
        return s

    def run(self, duration: float, progress=None, progress_every: float = 5.0) -> None:
        total = self.total_steps = self.body.step + int(round(duration / self.dt))
        t_wall0 = time.perf_counter()
        next_report = progress_every
        while self.body.step < total and not self.fell:
            self.step_window(min(self.N, total - self.body.step))
            if progress is not None and self.t >= next_report:
                progress(self.t, time.perf_counter() - t_wall0, self)
                next_report += progress_every
        self.wall_time = time.perf_counter() - t_wall0

    def coarsened(self, r: int, keep_muscles: bool = False) -> "Simulation":
        """A new run that goes on from this one's present state with r times its step (r = 1: a
        copy): the body's q, qdot, EC(s) and ground states as they are, every delay line holding
        this run's values at every r-th step, the cerebellar integrators and gates as they are.
        It starts where this run is, with an empty recording; from the same state, the two then
        differ only by the step (scbw_bringup.convergence.local_step_error). This run's present
        step must be a multiple of r, and no voluntary pulse may be on its way (it would have
        to be re-scheduled; SpinalCord.take_state refuses it)."""
        if self.body.step % r:
            raise ValueError(f"step {self.body.step} is not a whole number of steps of {r} times the step")
        params = self.params.with_values({"simulation.dt": r * self.dt}, origin="coarsened: the step times r")
        new = Simulation(params, keep_muscles=keep_muscles)
        try:
            new.take_state(self, r)
        except Exception:
            new.close()
            raise
        return new

    def changed(self, values: dict, origin: str = "a change during the run") -> "Simulation":
        """The run going on from its present state with some parameter values changed ("section.key"
        or "section.key[i]" -> value, e.g. a gain or a synergy weight at t = 5 s): a Simulation of
        the changed parameters that takes over this one's state (take_state), its recording and its
        MCAP recorder; this one is closed. Values that shape the body or the delay lines already
        built (CHANGE_FROZEN_SECTIONS), and those that only set the start (CHANGE_FROZEN_KEYS), cannot
        change mid-run: a ParamError says so. A new f_PG goes on from the pattern generator's present
        phase (PatternGenerator.take_state)."""
        new = self._going_on_with(values, origin)
        new.rec = self.rec
        new.recorder, new.window_recorder = self.recorder, self.window_recorder
        self.recorder = self.window_recorder = None
        self.close()
        return new

    def forked(self, values: dict, origin: str = "a change during the run") -> "Simulation":
        """As changed(), but this run stays as it is, open, and can be forked again: the new one
        takes over its state and a copy of its recording, and no MCAP recorder. Several changes
        can so go on from one formed gait (sweep --at), each exactly as if its own run had been
        changed there."""
        new = self._going_on_with(values, origin)
        new.rec = self.rec.copy()
        return new

    def _going_on_with(self, values: dict, origin: str) -> "Simulation":
        """A Simulation of this run's parameters with `values` changed that has taken over this
        run's state and its step counts (changed(), forked())."""
        check_changeable(values, origin)
        params = self.params.with_values(values, origin=origin)
        new = Simulation(params, keep_muscles=self.rec.keep_muscles)
        try:
            new.take_state(self, 1)
        except Exception:
            new.close()
            raise
        new.total_steps, new.final_step = self.total_steps, self.final_step
        return new

    def take_state(self, other: "Simulation", r: int) -> None:
        """Go on from `other`'s present state, other's step being 1/r of this run's: each object
        takes over its counterpart's state (BodyModel, SpinalCord, Supraspinal.take_state; docs/MODEL.md,
        "How a run is composed"), and the run's fall status."""
        self.body.take_state(other.body, r)
        self.spinal.take_state(other.spinal, r, other.t)
        self.supra.take_state(other.supra, r)
        self.window = self.body.step // self.N
        self.fell, self.diverged, self.fall_time = other.fell, other.diverged, other.fall_time

    def close(self) -> None:
        self.body.close()
